"""Example geometry of the panel package's own tests (stations in m aft of the nose tip).

* :func:`basic_finner`: the Army-Navy Basic Finner (``tests/data/anf_geometry.csv``):
  10 cal long, 10-degree half-angle cone
  nose (0.5/tan 10 deg = 2.836 cal), cylinder, 4 rectangular 1 x 1 cal fins flush with the base,
  0.08 cal thick.

Rocket geometries (the paper rocket, the examples) are defined once, in rocketjax
(``rocketjax.studies.paper.rocket`` and the rocket files of ``examples/``), and handed to the
panel method as :class:`.geometry.Configuration` objects by
``rocketjax.aerogeometry.panel_configuration``.
"""

from __future__ import annotations

import math

from .geometry import Configuration
from .shapes import Cylinder, FinSet, NoseCone

__all__ = ["basic_finner"]


def basic_finner(d: float = 0.03) -> Configuration:
    """Army-Navy Basic Finner of diameter ``d`` (m; DREV range model: 0.030 m)."""
    ln = 0.5 / math.tan(math.radians(10.0)) * d
    return Configuration(
        sections=(NoseCone(ln, d, "cone"), Cylinder(10.0 * d - ln, d)),
        fin_sets=(FinSet(4, d, d, d, 0.0, 9.0 * d, 0.08 * d),),
        name="army_navy_basic_finner",
    )
