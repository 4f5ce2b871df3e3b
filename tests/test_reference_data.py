"""The package against the repository's reference data and its own promises: float64 on
import, the Hoerner base-pressure table and the Basic Finner geometry as transcribed in
``tests/data``."""

import csv
import math
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np
import rocketjax_panel as rp
from conftest import DATA_DIR, reference_file
from rocketjax_panel import drag


def _csv_rows(name):
    with open(reference_file(name)) as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def test_importing_rocketjax_enables_x64():
    """The library, not the suite, switches JAX to float64: checked in a fresh interpreter where
    nothing else has touched the flag."""
    env = {k: v for k, v in os.environ.items() if k != "JAX_ENABLE_X64"}
    code = (
        "import jax\n"
        "assert not jax.config.jax_enable_x64, 'x64 on before rocketjax was imported'\n"
        "import rocketjax\n"
        "import jax.numpy as jnp\n"
        "assert jax.config.jax_enable_x64\n"
        "assert jnp.zeros(1).dtype == jnp.float64\n"
    )
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=120)
    # and in this process (conftest imports rocketjax and sets nothing)
    assert jax.config.jax_enable_x64
    assert jnp.asarray(1.0).dtype == jnp.float64


def test_missing_reference_file_is_an_error_naming_it():
    name = "no_such_reference.csv"
    assert not (DATA_DIR / name).exists()
    try:
        reference_file(name)
    except FileNotFoundError as e:
        assert name in str(e)
    else:
        raise AssertionError("a missing reference file must raise")


def test_hoerner_base_pressure_table_matches_the_transcription():
    rows = [r for r in _csv_rows("base_drag_power_off.csv") if r["source"].startswith("Hoerner")]
    mach = np.array([float(r["mach"]) for r in rows])
    k = np.array([float(r["value"]) for r in rows])
    # exact: the package's table is a copy of these rows (no arithmetic on them)
    np.testing.assert_array_equal(drag.HOERNER_BASE_MACH, mach)
    np.testing.assert_array_equal(drag.HOERNER_BASE_K, k)
    np.testing.assert_allclose(drag.base_pressure_coefficient(mach), k, rtol=0, atol=1e-15)


def test_basic_finner_geometry_matches_the_transcription():
    g = {r["parameter"]: r["value"] for r in _csv_rows("anf_geometry.csv")}
    d = 0.030
    cfg = rp.basic_finner(d)
    nose, body = cfg.sections
    (fins,) = cfg.fin_sets
    assert g["nose_shape"] == nose.shape == "cone"
    # 1e-12 relative: both sides are the same closed forms in float64
    assert math.isclose((nose.length + body.length) / d, float(g["total_length"]), rel_tol=1e-12)
    half_angle = math.degrees(math.atan(0.5 * d / nose.length))
    assert math.isclose(half_angle, float(g["nose_half_angle"]), rel_tol=1e-12)
    # the CSV rounds the derived nose length to 3 decimals
    assert abs(nose.length / d - float(g["nose_length"])) < 5e-4
    assert body.diameter == nose.base_diameter == d
    assert fins.count == int(g["fin_count"])
    for ours, key in [
        (fins.root_chord, "fin_root_chord"),
        (fins.tip_chord, "fin_tip_chord"),
        (fins.span, "fin_exposed_span"),
        (fins.thickness, "fin_thickness"),
    ]:
        assert math.isclose(ours / d, float(g[key]), rel_tol=1e-12), key
    assert fins.leading_edge_sweep == math.radians(float(g["fin_le_sweep"]))
    te = fins.leading_edge_station + fins.root_chord
    assert math.isclose(te / d, float(g["fin_te_station"]), rel_tol=1e-12)
