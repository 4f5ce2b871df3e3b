"""From a ``Rocket`` to the numpy panel method's geometry, and tables built from it.

``panel_configuration(rocket, k)`` gives flight configuration ``k`` as a
``rocketjax_panel.Configuration`` (plain floats); every configuration lists all of the rocket's
fin sets in ``Rocket.fin_sets`` order (stage 1 first), with ``None`` for the fin sets of stages
that have separated, so every table has the same per-fin-set columns.
"""

import dataclasses

import numpy as np

from .aero import AeroTable
from .geometry import Cylinder, NoseCone, Transition
from .rocket import Rocket


def panel_configuration(rocket: Rocket, configuration: int, name=None):
    import rocketjax_panel as rp

    sections = []
    for section in rocket.body_sections(configuration):
        if isinstance(section, NoseCone):
            sections.append(
                rp.NoseCone(float(section.length), float(section.base_diameter), section.shape)
            )
        elif isinstance(section, Cylinder):
            sections.append(rp.Cylinder(float(section.length), float(section.diameter)))
        elif isinstance(section, Transition):
            sections.append(
                rp.Transition(
                    float(section.length),
                    float(section.fore_diameter),
                    float(section.aft_diameter),
                )
            )
    fin_sets = []
    for fin, stage in zip(rocket.fin_sets, rocket.fin_set_stage(), strict=True):
        if stage < configuration:
            fin_sets.append(None)
            continue
        fin_sets.append(
            rp.FinSet(
                fin.count,
                float(fin.span),
                float(fin.root_chord),
                float(fin.tip_chord),
                float(fin.leading_edge_sweep),
                float(fin.leading_edge_station),
                float(fin.thickness),
            )
        )
    return rp.Configuration(
        sections=tuple(sections),
        fin_sets=tuple(fin_sets),
        name=name or f"configuration {configuration}",
    )


def to_aero_table(data) -> AeroTable:
    """``rocketjax_panel.AeroTableData`` -> ``AeroTable``."""
    import jax.numpy as jnp

    names = [field.name for field in dataclasses.fields(AeroTable)]
    return AeroTable(**{n: jnp.asarray(np.asarray(getattr(data, n), dtype=float)) for n in names})


def build_aero_table(
    rocket: Rocket,
    configuration: int,
    reference_station,
    mach=None,
    panel_density=2.0,
    progress=True,
    save_to=None,
) -> AeroTable:
    """Panel-method table of one configuration of ``rocket`` (reference area and length of the
    paper: the top stage's cross-section and radius); optionally saved as ``.npz``."""
    import rocketjax_panel as rp
    from rocketjax_panel.__main__ import DEFAULT_MACH

    top_diameter = float(rocket.stages[-1].sections[0].base_diameter)
    mach = DEFAULT_MACH if mach is None else mach
    data = rp.build_table(
        panel_configuration(rocket, configuration),
        mach,
        reference_area=np.pi * top_diameter**2 / 4,
        reference_length=top_diameter / 2,
        reference_station=reference_station,
        panel_density=panel_density,
        progress=progress,
    )
    if save_to is not None:
        rp.save_table(save_to, data)
    return to_aero_table(data)


def build_aero_tables(rocket: Rocket, reference_stations, **kwargs):
    """Panel-method tables of every configuration of ``rocket`` (tuple of ``AeroTable``)."""
    return tuple(
        build_aero_table(rocket, k, station, **kwargs)
        for k, station in zip(range(rocket.num_stages), reference_stations, strict=True)
    )
