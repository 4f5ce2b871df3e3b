"""US76 atmosphere against the ambiance oracle and the standard's own base-pressure table."""

import jax
import numpy as np
import pytest
from ambiance import Atmosphere

from rocketjax.atmosphere import LAYER_BASE_PRESSURE, US76_TOP_GEOMETRIC, standard_atmosphere
from rocketjax.gravity import gravity_acceleration

ALTITUDES = np.linspace(0.0, 81_000.0, 241)  # >= 200 altitudes, 0-81 km (ambiance's range)


@pytest.fixture(scope="module")
def ours_and_oracle():
    ours = jax.jit(standard_atmosphere)(ALTITUDES)
    return ours, Atmosphere(ALTITUDES)


@pytest.mark.parametrize(
    "name, oracle_name",
    [
        ("temperature", "temperature"),
        ("speed_of_sound", "speed_of_sound"),
        ("dynamic_viscosity", "dynamic_viscosity"),
    ],
)
def test_state_matches_ambiance_to_1e6(ours_and_oracle, name, oracle_name):
    ours, oracle = ours_and_oracle
    error = np.max(np.abs(np.asarray(getattr(ours, name)) / getattr(oracle, oracle_name) - 1))
    print(f"{name}: max relative difference from ambiance {error:.2e}")
    # T and mu share formulas with the ICAO/US76 standard; a differs only through R
    # (287.05287 in ambiance vs 8.31432/0.0289644 = 287.05312 here: 4.4e-7 in a).
    assert error < 1e-6, error


@pytest.mark.parametrize("name", ["pressure", "density"])
def test_pressure_density_match_ambiance(ours_and_oracle, name):
    ours, oracle = ours_and_oracle
    error = np.max(np.abs(np.asarray(getattr(ours, name)) / getattr(oracle, name) - 1))
    print(f"{name}: max relative difference from ambiance {error:.2e}")
    # Not 1e-6: ambiance uses the ICAO layer-base pressures rounded to 6 significant figures
    # (e.g. 3.95639 Pa at 71 km vs US76's 3.956420: 7.6e-6), so the oracle itself is only good
    # to ~1e-5. The base pressures are checked against the US76 table to 1e-6 below.
    assert error < 1.2e-5, error


def test_layer_base_pressures_match_us76_table():
    # U.S. Standard Atmosphere 1976, Table 4 (P_b at H_b = 0, 11, 20, 32, 47, 51, 71, 84.852 km).
    us76_table = np.array(
        [101325.0, 22632.06, 5474.889, 868.0187, 110.9063, 66.93887, 3.956420, 0.3733836]
    )
    # The table is printed to 7 significant figures: 1e-6 is its precision.
    np.testing.assert_allclose(LAYER_BASE_PRESSURE, us76_table, rtol=1e-6)


def test_sea_level_values():
    sea = standard_atmosphere(0.0)
    np.testing.assert_allclose(
        [sea.temperature, sea.pressure, sea.density, sea.speed_of_sound],
        [288.15, 101325.0, 1.225, 340.294],
        rtol=2e-6,  # US76 prints rho0, a0 to 4-6 figures
    )


def test_continuous_above_86_km():
    eps = 1e-3
    below = standard_atmosphere(US76_TOP_GEOMETRIC - eps)
    above = standard_atmosphere(US76_TOP_GEOMETRIC + eps)
    for name in ("temperature", "pressure", "density", "speed_of_sound"):
        a, b = float(getattr(below, name)), float(getattr(above, name))
        assert abs(b / a - 1) < 1e-6, name  # a 2 mm step changes p by ~4e-7 (scale height 5 km)
    high = standard_atmosphere(np.array([100e3, 150e3]))
    assert np.all(np.isfinite(np.asarray(high.density)))
    assert np.all(np.diff(np.asarray(high.density)) < 0)


def test_gradients_finite_at_layer_boundaries():
    grad = jax.grad(lambda h: standard_atmosphere(h).density)
    for h in (0.0, 11_019.0, 20_063.0, 47_350.0, 86_000.0):
        assert np.isfinite(float(grad(h)))


def test_gravity_inverse_square_against_ambiance():
    np.testing.assert_allclose(
        np.asarray(gravity_acceleration(ALTITUDES)), Atmosphere(ALTITUDES).grav_accel, rtol=1e-12
    )
