"""The U.S. Standard Atmosphere 1976 (0-86 km geometric), in JAX, with an extension above.

Below 86 km geometric altitude (84.852 km geopotential) this is the standard's seven-layer model:
geopotential altitude H = r0 h / (r0 + h) with r0 = 6,356,766 m; molecular-scale temperature
linear in H within each layer; pressure from the hydrostatic equation with constant g0; density
p M0 / (R* T_M); speed of sound sqrt(gamma R* T_M / M0); viscosity by Sutherland's law. Base
pressures are computed from these constants (not rounded table values).

The temperature returned is the molecular-scale temperature T_M. It equals the kinetic
temperature below 80 km; between 80 and 86 km US76's kinetic temperature is T_M M/M0, lower by at
most 0.04 % — pressure, density and speed of sound are defined with T_M and are unaffected.

Extension above 84.852 km geopotential (documented, continuous): an isothermal layer at the
top temperature T_M = 186.946 K with the same hydrostatic law, so p and rho decay exponentially
with scale height R T / g0 ~ 5.5 km and T, p, rho, a, mu are all continuous at 86 km. (The real
thermosphere warms above ~90 km; at those densities aerodynamic loads on this rocket are < 1e-3 of
their sea-level values, so the choice does not matter for the flights studied here.)

Below 0 km the troposphere's law continues (down to the -5 km that US76 also tabulates).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .constants import (
    AIR_MOLAR_MASS,
    EARTH_RADIUS,
    GAS_CONSTANT_US76,
    HEAT_CAPACITY_RATIO,
    STANDARD_GRAVITY,
    SUTHERLAND_BETA,
    SUTHERLAND_S,
)

#: Layer base geopotential altitudes (m) and lapse rates (K/m) of US76; the last is the extension.
LAYER_BASE_GEOPOTENTIAL = np.array(
    [0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0, 84_852.0]
)
LAYER_LAPSE_RATE = np.array([-6.5e-3, 0.0, 1.0e-3, 2.8e-3, 0.0, -2.8e-3, -2.0e-3, 0.0])
SEA_LEVEL_TEMPERATURE = 288.15
SEA_LEVEL_PRESSURE = 101_325.0
#: Geometric altitude where the US76 model proper ends, m.
US76_TOP_GEOMETRIC = 86_000.0

_GMR = STANDARD_GRAVITY * AIR_MOLAR_MASS / GAS_CONSTANT_US76  # g0 M0 / R*, K/m


def _layer_bases():
    temps = [SEA_LEVEL_TEMPERATURE]
    press = [SEA_LEVEL_PRESSURE]
    for i in range(len(LAYER_BASE_GEOPOTENTIAL) - 1):
        dh = LAYER_BASE_GEOPOTENTIAL[i + 1] - LAYER_BASE_GEOPOTENTIAL[i]
        lapse = LAYER_LAPSE_RATE[i]
        t_top = temps[-1] + lapse * dh
        if lapse == 0.0:
            p_top = press[-1] * np.exp(-_GMR * dh / temps[-1])
        else:
            p_top = press[-1] * (temps[-1] / t_top) ** (_GMR / lapse)
        temps.append(t_top)
        press.append(p_top)
    return np.array(temps), np.array(press)


LAYER_BASE_TEMPERATURE, LAYER_BASE_PRESSURE = _layer_bases()
# One row per layer (base altitude, lapse rate, base temperature, base pressure): one gather.
_LAYER_TABLE = np.stack(
    [LAYER_BASE_GEOPOTENTIAL, LAYER_LAPSE_RATE, LAYER_BASE_TEMPERATURE, LAYER_BASE_PRESSURE], -1
)


class AtmosphereState(eqx.Module):
    """Air properties at one or more altitudes (SI units)."""

    temperature: Float[Array, "..."]  # K (molecular-scale temperature)
    pressure: Float[Array, "..."]  # Pa
    density: Float[Array, "..."]  # kg/m^3
    speed_of_sound: Float[Array, "..."]  # m/s
    dynamic_viscosity: Float[Array, "..."]  # Pa s


def geopotential_altitude(altitude):
    """Geopotential altitude (m) of geometric altitude ``altitude`` (m)."""
    return EARTH_RADIUS * altitude / (EARTH_RADIUS + altitude)


def standard_atmosphere(altitude) -> AtmosphereState:
    """US76 air properties at geometric altitude ``altitude`` (m, any shape)."""
    altitude = jnp.asarray(altitude)
    h_geo = geopotential_altitude(altitude)
    bases = jnp.asarray(LAYER_BASE_GEOPOTENTIAL)
    layer = jnp.clip(
        jnp.searchsorted(bases, h_geo, side="right", method="compare_all") - 1, 0, len(bases) - 1
    )
    h_base, lapse, t_base, p_base = jnp.moveaxis(jnp.asarray(_LAYER_TABLE)[layer], -1, 0)
    dh = h_geo - h_base
    temperature = t_base + lapse * dh
    isothermal = lapse == 0.0
    # Double-where keeps both branches finite (and their gradients NaN-free).
    safe_lapse = jnp.where(isothermal, 1.0, lapse)
    safe_ratio = jnp.where(isothermal, 1.0, t_base / temperature)
    # p = p_base (T_base / T)^(g0 M0 / (R* L)), or p_base exp(-g0 M0 dh / (R* T_base)) where
    # isothermal: one exp of either exponent (on CPU a float power costs about twice an exp and a
    # log, benchmarks/bench_elementwise.py)
    exponent = jnp.where(
        isothermal, -_GMR * dh / t_base, (_GMR / safe_lapse) * jnp.log(safe_ratio)
    )
    pressure = p_base * jnp.exp(exponent)
    density = pressure * AIR_MOLAR_MASS / (GAS_CONSTANT_US76 * temperature)
    speed_of_sound = jnp.sqrt(
        HEAT_CAPACITY_RATIO * GAS_CONSTANT_US76 * temperature / AIR_MOLAR_MASS
    )
    viscosity = SUTHERLAND_BETA * temperature**1.5 / (temperature + SUTHERLAND_S)
    return AtmosphereState(temperature, pressure, density, speed_of_sound, viscosity)
