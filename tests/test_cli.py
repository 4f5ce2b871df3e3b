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


def _json_command(*args):
    out = subprocess.run(
        [sys.executable, "-m", "rocketjax", *args],
        capture_output=True,
        text=True,
        check=True,
        timeout=900,
    )
    return json.loads(out.stdout)


def test_fly_json_has_the_documented_keys():
    data = _json_command("fly", "--cant1", "0.5", "--cant2", "0.1", "--json")
    assert set(data["release"]) == {"t_s", "x_m", "y_m", "altitude_m"}
    assert set(data["max_spin_rad_s"]) == {"burn1", "burn2"}
    names = [e["name"] for e in data["events"]]
    assert names[0] == "stage 1 ignition" and names[-1] == "release"
    for event in data["events"]:
        assert set(event) == {"name", "t_s", "speed_m_s", "mach", "altitude_m"}
    assert data["solver"]["status"] == "success"
    assert 20.0 < data["max_spin_rad_s"]["burn1"] < 30.0  # Table 2: 25.86 rad/s


def test_dispersion_json_has_the_documented_keys():
    data = _json_command("dispersion", "--draws", "4", "--cant1", "0.2", "--json")
    assert {"n", "failed", "ellipse", "release_mean_altitude_m", "max_spin_rad_s"} <= set(data)
    assert set(data["ellipse"]) == {"area_km2", "center_m", "semi_axes_m", "angle_deg"}
    assert data["n"] == 4 and data["failed"] == 0
