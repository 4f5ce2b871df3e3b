"""The rocket definition and the panel method see the same geometry."""

import rocketjax_panel as rp

from rocketjax.aerogeometry import panel_configuration
from rocketjax.studies.paper import rocket as paper


def _geometry(config):
    described = dict(config.describe())
    described.pop("name", None)
    return described


def test_paper_rocket_geometry_matches_panel_examples():
    rocket = paper.paper_rocket()
    assert _geometry(panel_configuration(rocket, 0)) == _geometry(rp.paper_full_stack())
    assert _geometry(panel_configuration(rocket, 1)) == _geometry(rp.paper_stage2())


def test_fin_size_variants_match():
    for scale in (0.75, 1.25):
        rocket = paper.paper_rocket(stage1_fin_scale=scale)
        assert _geometry(panel_configuration(rocket, 0)) == _geometry(
            rp.paper_full_stack(stage1_fin_scale=scale)
        )


def test_table_interface_matches():
    """The panel package's table fields and rocketjax's AeroTable fields are the same set (the
    two packages are separate on purpose: the panel method never imports JAX)."""
    import dataclasses

    from rocketjax_panel.tables import _ARRAYS, _SCALARS

    from rocketjax.aero import AeroTable

    assert set(_ARRAYS + _SCALARS) == {f.name for f in dataclasses.fields(AeroTable)}
