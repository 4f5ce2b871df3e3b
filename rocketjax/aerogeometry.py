"""From a ``Rocket`` to the numpy panel method's geometry, and tables built from it.

``panel_configuration(rocket, k)`` gives flight configuration ``k`` as a
``rocketjax_panel.Configuration`` holding the rocket's own geometry objects (the geometry is
defined once, in ``rocketjax_panel.shapes``); every configuration lists all of the rocket's fin
sets in ``Rocket.fin_sets`` order (stage 1 first), with ``None`` for the fin sets of stages that
have separated, so every table has the same per-fin-set columns.
"""

import dataclasses

import numpy as np

from .aero import AeroTable
from .rocket import Rocket


def panel_configuration(rocket: Rocket, configuration: int, name=None):
    """Flight configuration ``configuration`` of ``rocket`` as a panel ``Configuration``."""
    import rocketjax_panel as rp

    fin_sets = tuple(
        None if stage < configuration else fin
        for fin, stage in zip(rocket.fin_sets, rocket.fin_set_stage(), strict=True)
    )
    return rp.Configuration(
        sections=rocket.body_sections(configuration),
        fin_sets=fin_sets,
        name=name or f"configuration {configuration}",
    )


def check_panel_support(rocket: Rocket) -> None:
    """Raise ``ValueError`` (before any panel work) if any configuration of ``rocket`` holds
    geometry the panel method cannot solve (see ``rocketjax_panel.check_panel_support``)."""
    import rocketjax_panel as rp

    for k in range(rocket.num_stages):
        rp.check_panel_support(panel_configuration(rocket, k))


def reference_geometry(rocket: Rocket):
    """Reference area (m^2) and length (m) of the tables: the top stage's cross-section and
    radius (the paper's Sect. 2.2 convention)."""
    top_diameter = float(rocket.stages[-1].sections[0].base_diameter)
    return np.pi * top_diameter**2 / 4, top_diameter / 2


def to_aero_table(data) -> AeroTable:
    """``rocketjax_panel.AeroTableData`` -> ``AeroTable``."""
    import jax.numpy as jnp

    names = [field.name for field in dataclasses.fields(AeroTable)]
    return AeroTable(**{n: jnp.asarray(np.asarray(getattr(data, n), dtype=float)) for n in names})


def build_table_data(
    rocket: Rocket,
    configuration: int,
    reference_station,
    mach=None,
    panel_density=2.0,
    progress=True,
    name=None,
):
    """Panel-method table (``rocketjax_panel.AeroTableData``) of one configuration of
    ``rocket``, on the reference area and length of :func:`reference_geometry`."""
    import rocketjax_panel as rp

    area, length = reference_geometry(rocket)
    return rp.build_table(
        panel_configuration(rocket, configuration, name=name),
        rp.DEFAULT_MACH if mach is None else mach,
        reference_area=area,
        reference_length=length,
        reference_station=reference_station,
        panel_density=panel_density,
        progress=progress,
    )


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

    data = build_table_data(
        rocket, configuration, reference_station, mach, panel_density, progress
    )
    if save_to is not None:
        rp.save_table(save_to, data)
    return to_aero_table(data)


def build_aero_tables(rocket: Rocket, reference_stations, **kwargs):
    """Panel-method tables of every configuration of ``rocket`` (tuple of ``AeroTable``)."""
    check_panel_support(rocket)
    return tuple(
        build_aero_table(rocket, k, station, **kwargs)
        for k, station in zip(range(rocket.num_stages), reference_stations, strict=True)
    )
