"""Example geometries (stations in m aft of the nose tip).

* :func:`paper_full_stack`, :func:`paper_stage2`: the two-stage sounding rocket of the paper
  (Table 1), with the layout shared with the rocketjax mass model: tangent-ogive nose 0-0.5 m
  (d 0.12 m); stage-2 cylinder 0.5-3.0 m; flare (part of stage 1) 3.0-3.2 m from d 0.12 to
  0.235 m; stage-1 cylinder 3.2-4.0 m. Fin-set order: index 0 = stage-1 fins, 1 = stage-2 fins
  (the stage-2 configuration keeps column 0 empty).
* :func:`basic_finner`: the Army-Navy Basic Finner (``tests/data/anf_geometry.csv``):
  10 cal long, 10-degree half-angle cone nose (0.5/tan 10 deg = 2.836 cal), cylinder, 4
  rectangular 1 x 1 cal fins flush with the base, 0.08 cal thick.
"""

from __future__ import annotations

import math

from .geometry import Configuration, Cylinder, FinSet, NoseCone, Transition

__all__ = [
    "paper_full_stack",
    "paper_stage2",
    "basic_finner",
    "PAPER_REFERENCE_AREA",
    "PAPER_REFERENCE_LENGTH",
]

PAPER_REFERENCE_AREA = math.pi * 0.12**2 / 4.0  #: m^2, stage-2 cross-section
PAPER_REFERENCE_LENGTH = 0.06  #: m, stage-2 RADIUS (paper Sect. 2.2)


def paper_stage1_fins(scale: float = 1.0) -> FinSet:
    """Stage-1 fins; ``scale`` multiplies span and chords about the fixed trailing edge
    (the paper's Sect. 3.2.4 fin-size study uses 0.75 and 1.25)."""
    span, cr, ct = 0.22 * scale, 0.25 * scale, 0.15 * scale
    sweep = math.radians(24.4)
    return FinSet(4, span, cr, ct, sweep, 4.0 - cr, 0.006)


def paper_stage2_fins() -> FinSet:
    return FinSet(4, 0.15, 0.15, 0.15, math.radians(45.0), 2.65, 0.004)


def paper_full_stack(stage1_fin_scale: float = 1.0) -> Configuration:
    """Full stack (configuration 0), 4.0 m long."""
    return Configuration(
        sections=(
            NoseCone(0.5, 0.12, "tangent_ogive"),
            Cylinder(2.5, 0.12),
            Transition(0.2, 0.12, 0.235),
            Cylinder(0.8, 0.235),
        ),
        fin_sets=(paper_stage1_fins(stage1_fin_scale), paper_stage2_fins()),
        name="paper_full_stack",
    )


def paper_stage2() -> Configuration:
    """Stage 2 alone (configuration 1), 3.0 m long."""
    return Configuration(
        sections=(NoseCone(0.5, 0.12, "tangent_ogive"), Cylinder(2.5, 0.12)),
        fin_sets=(None, paper_stage2_fins()),
        name="paper_stage2",
    )


def basic_finner(d: float = 0.03) -> Configuration:
    """Army-Navy Basic Finner of diameter ``d`` (m; DREV range model: 0.030 m)."""
    ln = 0.5 / math.tan(math.radians(10.0)) * d
    return Configuration(
        sections=(NoseCone(ln, d, "cone"), Cylinder(10.0 * d - ln, d)),
        fin_sets=(FinSet(4, d, d, d, 0.0, 9.0 * d, 0.08 * d),),
        name="army_navy_basic_finner",
    )
