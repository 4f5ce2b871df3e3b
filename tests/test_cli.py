"""The command-line interface, run as a user would (a subprocess)."""

import json
import subprocess
import sys

import numpy as np


def test_validate_json():
    out = subprocess.run(
        [sys.executable, "-m", "rocketjax", "validate", "--json"],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    data = json.loads(out.stdout)
    t = np.asarray(data["t"])
    assert t.size == 201 and t[0] == 0.0 and abs(t[-1] - 2.0) < 1e-12
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)
    assert np.asarray(data["position_G"]).shape == (201, 3)
    assert np.asarray(data["velocity_G"]).shape == (201, 3)
    assert np.asarray(data["omega_b"]).shape == (201, 3)
    mass = np.asarray(data["mass"])
    np.testing.assert_allclose(mass[[0, -1]], [70.0, 50.0])
    assert np.all(np.diff(mass) < 0)
    speed = np.linalg.norm(np.asarray(data["velocity_G"])[-1])
    # rocket equation: 2000 ln(1.4) - 9.8 * 2 ≈ 653.3 m/s (the lateral load changes it little)
    assert abs(speed - 653.3) < 1.0
    assert data["solver"]["status"] == "success"
