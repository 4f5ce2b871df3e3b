"""External geometry of the rocket: body sections and fin sets.

Stations are measured in metres aft from the nose tip of the complete vehicle (the nose tip of
the top stage is the same point in every flight configuration). All lengths in m, angles in rad.
"""

import math

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ._validate import check_positive, check_range

#: Largest allowed |fin cant|, rad (10°).
MAX_CANT = math.radians(10.0)

NOSE_SHAPES = ("tangent_ogive", "cone")


class NoseCone(eqx.Module):
    """Nose of ``length`` (m) ending in ``base_diameter`` (m); ``shape`` is a static choice."""

    length: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    base_diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    shape: str = eqx.field(static=True, default="tangent_ogive")

    def __check_init__(self):
        check_positive("NoseCone", "length", self.length, "m")
        check_positive("NoseCone", "base_diameter", self.base_diameter, "m")
        if self.shape not in NOSE_SHAPES:
            raise ValueError(f"NoseCone.shape = {self.shape!r}; allowed: {NOSE_SHAPES}")

    @property
    def fore_diameter(self):
        return jnp.zeros_like(self.base_diameter)

    @property
    def aft_diameter(self):
        return self.base_diameter


class Cylinder(eqx.Module):
    """Cylindrical body section of ``length`` and ``diameter`` (m)."""

    length: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        check_positive("Cylinder", "length", self.length, "m")
        check_positive("Cylinder", "diameter", self.diameter, "m")

    @property
    def fore_diameter(self):
        return self.diameter

    @property
    def aft_diameter(self):
        return self.diameter


class Transition(eqx.Module):
    """Conical transition (flare or boat-tail) from ``fore_diameter`` to ``aft_diameter`` (m)."""

    length: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    fore_diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    aft_diameter: Float[Array, ""] = eqx.field(converter=jnp.asarray)

    def __check_init__(self):
        check_positive("Transition", "length", self.length, "m")
        check_positive("Transition", "fore_diameter", self.fore_diameter, "m")
        check_positive("Transition", "aft_diameter", self.aft_diameter, "m")


class FinSet(eqx.Module):
    """A set of ``count`` identical trapezoidal fins spaced evenly in roll.

    **Arguments:**
    - ``count``: number of fins (static, 3..8).
    - ``span``: exposed semispan from the body surface to the tip, m.
    - ``root_chord``, ``tip_chord``: m (tip chord may be 0 for a delta).
    - ``leading_edge_sweep``: sweep of the leading edge, rad, in [0, 80 deg).
    - ``leading_edge_station``: root leading edge, m aft of the nose tip.
    - ``thickness``: maximum fin thickness, m.
    - ``cant``: cant angle, rad, |cant| <= 10 deg. Positive cant is the sense that rolls the
      isolated fin set in the positive sense about +x_b (right-handed about the nose-pointing
      axis).
    """

    count: int = eqx.field(static=True)
    span: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    root_chord: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    tip_chord: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    leading_edge_sweep: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    leading_edge_station: Float[Array, ""] = eqx.field(converter=jnp.asarray)
    thickness: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.005)
    cant: Float[Array, ""] = eqx.field(converter=jnp.asarray, default=0.0)

    def __check_init__(self):
        if not (isinstance(self.count, int) and 3 <= self.count <= 8):
            raise ValueError(f"FinSet.count = {self.count!r}; allowed: an integer in [3, 8]")
        check_positive("FinSet", "span", self.span, "m")
        check_positive("FinSet", "root_chord", self.root_chord, "m")
        check_range("FinSet", "tip_chord", self.tip_chord, 0.0, unit="m")
        check_range(
            "FinSet",
            "leading_edge_sweep",
            self.leading_edge_sweep,
            0.0,
            math.radians(80.0),
            high_open=True,
            unit="rad",
        )
        check_range("FinSet", "leading_edge_station", self.leading_edge_station, 0.0, unit="m")
        check_positive("FinSet", "thickness", self.thickness, "m")
        check_range("FinSet", "cant", self.cant, -MAX_CANT, MAX_CANT, unit="rad")

    @property
    def trailing_edge_station(self):
        """Station of the aftmost point of the fin (root or tip trailing edge), m."""
        tip_te = (
            self.leading_edge_station
            + self.span * jnp.tan(self.leading_edge_sweep)
            + self.tip_chord
        )
        return jnp.maximum(self.leading_edge_station + self.root_chord, tip_te)

    @property
    def planform_area(self):
        """Exposed area of one fin, m^2."""
        return 0.5 * (self.root_chord + self.tip_chord) * self.span


def section_stations(sections, start_station=0.0):
    """Fore stations of consecutive ``sections`` starting at ``start_station`` (m)."""
    stations = []
    station = jnp.asarray(start_station)
    for section in sections:
        stations.append(station)
        station = station + section.length
    return stations, station
