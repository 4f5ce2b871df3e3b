"""Mass build-up helpers: the mass properties of simple components on the rocket axis.

Every helper returns a ``MassProperties``: ``mass`` (kg), ``centre_of_mass`` (station, m aft of
the nose tip) and ``inertia`` (3x3, kg m^2, about the component's own centre of mass, body axes:
x along the rocket axis, y and z transverse). Every component is axisymmetric about the rocket
axis (or, for a fin set, symmetric on average over the roll positions of its fins), so the
inertia is diag(I_xx, I_yy, I_yy). Combine components with :func:`combine` (parallel-axis
theorem about the combined centre of mass). Inputs may be floats or JAX scalars (the helpers are
differentiable).
"""

import jax.numpy as jnp

from .mass import MassProperties, combine

__all__ = ["combine", "fins", "given", "point_mass", "solid_cylinder", "tube"]


def _diag(axial, transverse):
    return jnp.diag(jnp.array([axial, transverse, transverse]))


def solid_cylinder(mass, fore, aft, radius) -> MassProperties:
    r"""Uniform solid cylinder of ``mass`` (kg) between stations ``fore`` < ``aft`` (m) with
    ``radius`` (m): :math:`I_{xx} = m r^2/2`, :math:`I_{yy} = m (3 r^2 + L^2)/12`."""
    length = aft - fore
    axial = 0.5 * mass * radius**2
    transverse = mass * (3 * radius**2 + length**2) / 12
    return MassProperties(
        jnp.asarray(mass), jnp.asarray(0.5 * (fore + aft)), _diag(axial, transverse)
    )


def tube(mass, fore, aft, radius) -> MassProperties:
    r"""Thin-walled tube of ``mass`` (kg) between stations ``fore`` < ``aft`` (m) with mean
    wall ``radius`` (m): :math:`I_{xx} = m r^2`, :math:`I_{yy} = m (6 r^2 + L^2)/12`."""
    length = aft - fore
    axial = mass * radius**2
    transverse = mass * (6 * radius**2 + length**2) / 12
    return MassProperties(
        jnp.asarray(mass), jnp.asarray(0.5 * (fore + aft)), _diag(axial, transverse)
    )


#: Length (m) of the short solid cylinder that models a point mass.
POINT_MASS_LENGTH = 0.04


def point_mass(mass, station, radius=0.0) -> MassProperties:
    """A compact part (closure, nozzle, avionics puck) of ``mass`` (kg) centred at ``station``
    (m), modelled as a solid cylinder of ``radius`` (m, default 0: a point on the axis) and
    length ``POINT_MASS_LENGTH`` (0.04 m)."""
    half = 0.5 * POINT_MASS_LENGTH
    return solid_cylinder(mass, station - half, station + half, radius)


def fins(mass, count, centroid_station, root_radius, span) -> MassProperties:
    r"""``count`` flat fins of total ``mass`` (kg), each lumped at its centroid: station
    ``centroid_station`` (m), radial arm ``root_radius + span/2`` (m). :math:`I_{xx} = m a^2`;
    the transverse inertia averaged over the roll positions of a symmetric set (``count`` >= 3)
    is :math:`I_{yy} = m a^2/2` (``count`` only selects the symmetric-set model)."""
    if int(count) < 3:
        raise ValueError(f"fins.count = {count}; allowed: an integer >= 3 (a symmetric set)")
    arm = root_radius + 0.5 * span
    axial = mass * arm**2
    return MassProperties(
        jnp.asarray(mass), jnp.asarray(centroid_station), _diag(axial, 0.5 * axial)
    )


def given(mass, centre_of_mass, inertia) -> MassProperties:
    """A component with known ``mass`` (kg), ``centre_of_mass`` (station, m) and ``inertia``
    about its own centre (kg m^2: (I_xx, I_yy) axisymmetric, (I_xx, I_yy, I_zz) or 3x3)."""
    inertia = jnp.asarray(inertia, float)
    if inertia.shape == (2,):
        inertia = jnp.diag(jnp.stack([inertia[0], inertia[1], inertia[1]]))
    elif inertia.shape == (3,):
        inertia = jnp.diag(inertia)
    elif inertia.shape != (3, 3):
        raise ValueError(f"given.inertia has shape {inertia.shape}; allowed: (2,), (3,) or (3, 3)")
    return MassProperties(jnp.asarray(mass, float), jnp.asarray(centre_of_mass, float), inertia)
