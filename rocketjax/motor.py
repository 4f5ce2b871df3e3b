"""Solid rocket motor: constant thrust, radially burning tubular grain, misaligned nozzle.

Model (the paper's Sect. 2.3): thrust F_T = |ṁ| u is constant over the burn and independent of the
flight conditions, so the mass flow |ṁ| = propellant_mass / burn_time is constant. The grain is a
hollow cylinder (outer radius R, length L, initial bore radius r0) that burns radially outward
("radial burn" of Eke): its centre of mass stays at ``grain_station`` and its density stays
constant, so with the bore radius r(t) its axial and transverse inertias about its own centre are
I_xx = m (R^2 + r^2) / 2 and I_yy = m (3 (R^2 + r^2) + L^2) / 12, with
r^2 = R^2 - (R^2 - r0^2) m/m0 (quadratic in the propellant mass m, hence in time).

Thrust misalignment (the paper's Fig. 12): the thrust direction in body axes is
d = [cos phi, sin phi sin theta, sin phi cos theta], so theta = 0 puts the lateral component along
z_b, which lies in the x_G-z_G (pitch) plane at launch with zero roll. phi is signed; (phi, theta)
and (-phi, theta + 180 deg) are the same direction. The thrust acts at the nozzle exit.

The stated specific impulse must agree with thrust * burn_time / (propellant_mass * g0) to 2 %
(the paper's stage 2: 189.86 s vs 190 s); the dynamics use the exhaust velocity u = thrust / |ṁ|,
so the propellant is exactly used up at burnout.
"""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._validate import _concrete, check_less, check_nonnegative, check_positive, check_range
from .constants import STANDARD_GRAVITY

_ISP_TOLERANCE = 0.02
#: Largest allowed thrust misalignment angle, rad (10°).
MAX_MISALIGNMENT = math.radians(10.0)


class SolidMotor(eqx.Module):
    """A solid motor. All fields SI (N, s, kg, m, rad); stations in m aft of the nose tip."""

    thrust: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    burn_time: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    specific_impulse: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    propellant_mass: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    grain_station: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    grain_length: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    grain_outer_radius: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    grain_inner_radius: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    nozzle_exit_station: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    nozzle_exit_diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)
    thrust_misalignment: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)
    thrust_misalignment_azimuth: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)

    def __check_init__(self):
        name = "SolidMotor"
        check_positive(name, "thrust", self.thrust, "N")
        check_positive(name, "burn_time", self.burn_time, "s")
        check_positive(name, "specific_impulse", self.specific_impulse, "s")
        check_positive(name, "propellant_mass", self.propellant_mass, "kg")
        check_nonnegative(name, "grain_station", self.grain_station, "m")
        check_positive(name, "grain_length", self.grain_length, "m")
        check_positive(name, "grain_outer_radius", self.grain_outer_radius, "m")
        check_nonnegative(name, "grain_inner_radius", self.grain_inner_radius, "m")
        check_less(
            name,
            "grain_inner_radius",
            self.grain_inner_radius,
            "grain_outer_radius",
            self.grain_outer_radius,
            "m",
        )
        grain, exit_ = _concrete(self.grain_station), _concrete(self.nozzle_exit_station)
        if grain is not None and exit_ is not None and exit_ < grain:
            raise ValueError(
                f"SolidMotor.nozzle_exit_station = {float(exit_)} m must be >= grain_station = "
                f"{float(grain)} m (the nozzle exit is aft of the grain centre)"
            )
        check_nonnegative(name, "nozzle_exit_diameter", self.nozzle_exit_diameter, "m")
        check_range(
            name,
            "thrust_misalignment",
            self.thrust_misalignment,
            -MAX_MISALIGNMENT,
            MAX_MISALIGNMENT,
            unit="rad",
        )
        check_range(name, "thrust_misalignment_azimuth", self.thrust_misalignment_azimuth)
        values = [_concrete(v) for v in (self.thrust, self.burn_time, self.propellant_mass)]
        isp = _concrete(self.specific_impulse)
        if isp is not None and all(v is not None for v in values):
            implied = values[0] * values[1] / (values[2] * STANDARD_GRAVITY)
            low, high = isp * (1 - _ISP_TOLERANCE), isp * (1 + _ISP_TOLERANCE)
            if not low <= implied <= high:
                raise ValueError(
                    f"SolidMotor.specific_impulse = {isp} s is inconsistent with thrust * "
                    f"burn_time / (propellant_mass * g0) = {implied:.3f} s; allowed range "
                    f"[{low:.3f}, {high:.3f}] s (2 %)"
                )

    @property
    def mass_flow_rate(self):
        """|ṁ|, kg/s (positive)."""
        return self.propellant_mass / self.burn_time

    @property
    def exhaust_velocity(self):
        """Effective exhaust velocity u = thrust / |ṁ|, m/s."""
        return self.thrust / self.mass_flow_rate

    def propellant_mass_at(self, time_since_ignition):
        """Remaining propellant (kg) a time (s) after ignition (full before, 0 after burnout)."""
        burnt = jnp.clip(time_since_ignition, 0.0, self.burn_time) * self.mass_flow_rate
        return self.propellant_mass - burnt

    def grain_inertia(self, grain_mass):
        """(I_xx, I_yy) of a grain of mass ``grain_mass`` about its own centre, kg m^2."""
        outer2 = self.grain_outer_radius**2
        inner2 = outer2 - (outer2 - self.grain_inner_radius**2) * grain_mass / self.propellant_mass
        axial = 0.5 * grain_mass * (outer2 + inner2)
        transverse = grain_mass * (3.0 * (outer2 + inner2) + self.grain_length**2) / 12.0
        return axial, transverse

    def thrust_direction(self):
        """Unit thrust direction in body axes, shape (3,)."""
        phi, theta = self.thrust_misalignment, self.thrust_misalignment_azimuth
        return jnp.stack(
            [jnp.cos(phi), jnp.sin(phi) * jnp.sin(theta), jnp.sin(phi) * jnp.cos(theta)]
        )
