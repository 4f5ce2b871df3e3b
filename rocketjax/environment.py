"""The flight environment: atmosphere, wind, gravity and the launch site, passed to the
right-hand side in the ``Mission``.

**Frames.** The ground frame G is local North-East-Down at the launch point: x_G north, y_G east,
z_G down (a flat, non-rotating Earth). ``Launch.azimuth`` (from +x_G toward +y_G) is therefore the
compass heading of the launch. Altitudes h here are above the launch point (h = -z_G); the
atmosphere is evaluated at ``site.altitude + h`` above mean sea level.

**Wind** is the velocity of the air in G (m/s), a function of the height above the launch point.
Directions follow the meteorological convention: ``direction_from`` is the compass bearing the
wind blows *from* (rad; 0 = from the north, π/2 = from the east), so a wind from the north moves
the air toward -x_G. The aerodynamics see the air-relative velocity.

**Gravity**: inverse square, g0 (R/(R+h_msl))² along +z_G (R the US76 effective radius).

Every class is an ``equinox.Module`` whose numbers are array leaves: an uncertainty can be put on
any of them (e.g. ``environment.wind.speed``, ``environment.wind.direction_from``).
"""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from ._validate import check_positive, check_range
from .atmosphere import AtmosphereState, standard_atmosphere
from .constants import (
    AIR_MOLAR_MASS,
    EARTH_RADIUS,
    GAS_CONSTANT_US76,
    HEAT_CAPACITY_RATIO,
    STANDARD_GRAVITY,
    SUTHERLAND_BETA,
    SUTHERLAND_S,
)
from .gravity import gravity_vector_ground

_SPECIFIC_GAS_CONSTANT = GAS_CONSTANT_US76 / AIR_MOLAR_MASS  # J/(kg K)


def _array(value):
    return jnp.asarray(value, dtype=float)


def _vector(value):
    return jnp.atleast_1d(jnp.asarray(value, dtype=float))


class AbstractAtmosphere(eqx.Module):
    def __call__(self, altitude_msl) -> AtmosphereState:
        raise NotImplementedError


class StandardAtmosphere(AbstractAtmosphere):
    """The U.S. Standard Atmosphere 1976 (``atmosphere.standard_atmosphere``)."""

    def __call__(self, altitude_msl):
        return standard_atmosphere(altitude_msl)


def _state_from(temperature, pressure):
    density = pressure / (_SPECIFIC_GAS_CONSTANT * temperature)
    speed_of_sound = jnp.sqrt(HEAT_CAPACITY_RATIO * _SPECIFIC_GAS_CONSTANT * temperature)
    viscosity = SUTHERLAND_BETA * temperature**1.5 / (temperature + SUTHERLAND_S)
    return AtmosphereState(temperature, pressure, density, speed_of_sound, viscosity)


class TableAtmosphere(AbstractAtmosphere):
    """A sounding: ``altitude`` (m above mean sea level, increasing), ``temperature`` (K) and
    ``pressure`` (Pa) at those altitudes (a file with density instead gives pressure by the ideal
    gas law, ``from_density``). Temperature is interpolated linearly and ln p linearly between
    levels; outside the table the end level's temperature is held and the pressure follows the
    hydrostatic law of that isothermal layer (continuous at the ends). Density, speed of sound
    and viscosity follow from T and p (ideal gas, R = 287.05 J/(kg K), γ = 1.4, Sutherland)."""

    altitude: Float[Array, " n"] = eqx.field(converter=_vector)
    temperature: Float[Array, " n"] = eqx.field(converter=_vector)
    pressure: Float[Array, " n"] = eqx.field(converter=_vector)

    def __check_init__(self):
        n = self.altitude.shape[0]
        for name in ("temperature", "pressure"):
            if getattr(self, name).shape != (n,):
                raise ValueError(
                    f"TableAtmosphere.{name} has shape {getattr(self, name).shape}; expected "
                    f"({n},), one value per altitude"
                )
        if n < 2:
            raise ValueError(f"TableAtmosphere.altitude has {n} levels; allowed: >= 2")
        altitude = np.asarray(self.altitude)
        if not np.all(np.diff(altitude) > 0):
            raise ValueError(
                f"TableAtmosphere.altitude = {altitude.tolist()} m must increase strictly"
            )
        check_range("TableAtmosphere", "altitude", self.altitude, -1_000.0, 200_000.0, unit="m")
        check_range("TableAtmosphere", "temperature", self.temperature, 100.0, 400.0, unit="K")
        check_positive("TableAtmosphere", "pressure", self.pressure, "Pa")

    @classmethod
    def from_density(cls, altitude, temperature, density):
        """A table given density (kg/m³) instead of pressure."""
        temperature, density = _vector(temperature), _vector(density)
        return cls(altitude, temperature, density * _SPECIFIC_GAS_CONSTANT * temperature)

    def __call__(self, altitude_msl):
        h = jnp.asarray(altitude_msl)
        z, t, log_p = self.altitude, self.temperature, jnp.log(self.pressure)
        inside = jnp.clip(h, z[0], z[-1])
        temperature = jnp.interp(inside, z, t)
        log_pressure = jnp.interp(inside, z, log_p)
        # isothermal hydrostatic continuation beyond either end (gravity at that end)
        g_end = STANDARD_GRAVITY * (EARTH_RADIUS / (EARTH_RADIUS + inside)) ** 2
        log_pressure = log_pressure - g_end * (h - inside) / (_SPECIFIC_GAS_CONSTANT * temperature)
        return _state_from(temperature, jnp.exp(log_pressure))


class AbstractWind(eqx.Module):
    def __call__(self, height):
        """Air velocity in G (m/s, shape (3,)) at ``height`` (m above the launch point)."""
        raise NotImplementedError


def _blowing(speed, direction_from):
    """Air velocity (3,) of a horizontal wind of ``speed`` from the bearing ``direction_from``."""
    return jnp.stack(
        [-speed * jnp.cos(direction_from), -speed * jnp.sin(direction_from), jnp.zeros_like(speed)]
    )


class NoWind(AbstractWind):
    """Still air."""

    def __call__(self, height):
        return jnp.zeros(3)


class ConstantWind(AbstractWind):
    """The same horizontal wind at every height: ``speed`` (m/s), ``direction_from`` (rad)."""

    speed: Float[Array, ""] = eqx.field(converter=_array)
    direction_from: Float[Array, ""] = eqx.field(converter=_array)

    def __check_init__(self):
        check_range("ConstantWind", "speed", self.speed, 0.0, 200.0, unit="m/s")
        check_range("ConstantWind", "direction_from", self.direction_from, unit="rad")

    def __call__(self, height):
        return _blowing(self.speed, self.direction_from)


class PowerLawWind(AbstractWind):
    """The boundary-layer power law: speed = ``reference_speed`` (h / ``reference_height``)^α
    for h > 0 (0 at and below the ground), from ``direction_from`` (rad); α = ``exponent``
    (≈ 1/7 over open terrain)."""

    reference_speed: Float[Array, ""] = eqx.field(converter=_array)
    direction_from: Float[Array, ""] = eqx.field(converter=_array)
    reference_height: Float[Array, ""] = eqx.field(converter=_array, default=10.0)
    exponent: Float[Array, ""] = eqx.field(converter=_array, default=1.0 / 7.0)

    def __check_init__(self):
        check_range(
            "PowerLawWind", "reference_speed", self.reference_speed, 0.0, 200.0, unit="m/s"
        )
        check_range("PowerLawWind", "direction_from", self.direction_from, unit="rad")
        check_positive("PowerLawWind", "reference_height", self.reference_height, "m")
        check_range("PowerLawWind", "exponent", self.exponent, 0.0, 1.0)

    def __call__(self, height):
        ratio = jnp.maximum(height, 0.0) / self.reference_height
        # ratio**α with a safe zero (the derivative of x**α is infinite at 0)
        safe = jnp.where(ratio > 0, ratio, 1.0)
        speed = jnp.where(ratio > 0, self.reference_speed * safe**self.exponent, 0.0)
        return _blowing(speed, self.direction_from)


class TableWind(AbstractWind):
    """A wind profile: ``height`` (m above the launch point, increasing), ``speed`` (m/s) and
    ``direction_from`` (rad) at those heights. The north and east components are interpolated
    linearly (no wrap-around of the direction); the end values hold beyond the table."""

    height: Float[Array, " n"] = eqx.field(converter=_vector)
    speed: Float[Array, " n"] = eqx.field(converter=_vector)
    direction_from: Float[Array, " n"] = eqx.field(converter=_vector)

    def __check_init__(self):
        n = self.height.shape[0]
        for name in ("speed", "direction_from"):
            if getattr(self, name).shape != (n,):
                raise ValueError(
                    f"TableWind.{name} has shape {getattr(self, name).shape}; expected ({n},)"
                )
        if n < 1:
            raise ValueError("TableWind.height is empty; allowed: >= 1 level")
        if not np.all(np.diff(np.asarray(self.height)) > 0):
            raise ValueError(
                f"TableWind.height = {np.asarray(self.height).tolist()} m must increase strictly"
            )
        check_range("TableWind", "speed", self.speed, 0.0, 200.0, unit="m/s")
        check_range("TableWind", "direction_from", self.direction_from, unit="rad")

    def __call__(self, height):
        north = -self.speed * jnp.cos(self.direction_from)
        east = -self.speed * jnp.sin(self.direction_from)
        h = jnp.asarray(height)
        return jnp.stack(
            [
                jnp.interp(h, self.height, north),
                jnp.interp(h, self.height, east),
                jnp.zeros_like(h),
            ]
        )


class Site(eqx.Module):
    """The launch site: ``latitude``/``longitude`` (rad, WGS84; used for exports only, the Earth
    is flat here) and ``altitude`` (m above mean sea level: the ground level)."""

    latitude: Float[Array, ""] = eqx.field(converter=_array, default=0.0)
    longitude: Float[Array, ""] = eqx.field(converter=_array, default=0.0)
    altitude: Float[Array, ""] = eqx.field(converter=_array, default=0.0)

    def __check_init__(self):
        check_range("Site", "latitude", self.latitude, -math.pi / 2, math.pi / 2, unit="rad")
        check_range("Site", "longitude", self.longitude, -2 * math.pi, 2 * math.pi, unit="rad")
        check_range("Site", "altitude", self.altitude, -500.0, 9_000.0, unit="m")


class Environment(eqx.Module):
    """Atmosphere, wind and launch site of a mission (defaults: US76, still air, sea level)."""

    atmosphere: AbstractAtmosphere = eqx.field(default_factory=StandardAtmosphere)
    wind: AbstractWind = eqx.field(default_factory=NoWind)
    site: Site = eqx.field(default_factory=Site)

    def __check_init__(self):
        if not isinstance(self.atmosphere, AbstractAtmosphere):
            raise ValueError(f"Environment.atmosphere = {self.atmosphere!r} is not an atmosphere")
        if not isinstance(self.wind, AbstractWind):
            raise ValueError(f"Environment.wind = {self.wind!r} is not a wind")
        if not isinstance(self.site, Site):
            raise ValueError(f"Environment.site = {self.site!r} is not a Site")

    def air(self, height) -> AtmosphereState:
        """Air properties at ``height`` (m above the launch point)."""
        return self.atmosphere(self.site.altitude + height)

    def gravity(self, height):
        """Gravity in G (m/s², shape (3,)) at ``height`` above the launch point."""
        return gravity_vector_ground(self.site.altitude + height)
