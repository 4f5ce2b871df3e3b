"""Mass properties: mass, centre-of-mass station and inertia tensor, and how they combine.

Every component lies on the rocket axis (axisymmetric layout), so a component at station s has
body coordinates (-s, 0, 0) relative to the nose tip, and the parallel-axis shift adds m d^2 to
the two transverse inertias only. Inertia tensors are in body axes (kg m^2).
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

_TRANSVERSE = np.diag([0.0, 1.0, 1.0])


class MassProperties(eqx.Module):
    """``mass`` (kg), ``centre_of_mass`` (station, m aft of the nose tip), ``inertia``
    (3x3 about the centre of mass, body axes, kg m^2)."""

    mass: Float[Array, ""]
    centre_of_mass: Float[Array, ""]
    inertia: Float[Array, "3 3"]

    def inertia_about(self, station):
        """Inertia tensor about the axis point at ``station`` (m), kg m^2."""
        d = self.centre_of_mass - station
        return self.inertia + self.mass * d**2 * _TRANSVERSE


def axisymmetric_inertia(axial, transverse):
    """diag(axial, transverse, transverse)."""
    return jnp.diag(jnp.stack([axial, transverse, transverse]))


def combine(parts) -> MassProperties:
    """Combine ``MassProperties`` of rigidly joined parts."""
    mass = sum(p.mass for p in parts)
    centre = sum(p.mass * p.centre_of_mass for p in parts) / mass
    inertia = sum(p.inertia_about(centre) for p in parts)
    return MassProperties(mass, centre, inertia)
