"""Gravity: inverse-square law over a flat, non-rotating Earth.

Ground frame G (the paper's): origin at the launch point, x_G downrange, z_G down, y_G completing
a right-handed triad. Gravity points along +z_G with magnitude g0 (R/(R+h))^2, h = -z_G.
"""

import jax.numpy as jnp

from .constants import EARTH_RADIUS, STANDARD_GRAVITY


def gravity_acceleration(altitude):
    """Magnitude of gravity (m/s^2) at geometric altitude ``altitude`` (m)."""
    return STANDARD_GRAVITY * (EARTH_RADIUS / (EARTH_RADIUS + altitude)) ** 2


def gravity_vector_ground(altitude):
    """Gravity acceleration vector in the ground frame G (m/s^2), shape (3,)."""
    g = gravity_acceleration(altitude)
    zero = jnp.zeros_like(g)
    return jnp.stack([zero, zero, g])
