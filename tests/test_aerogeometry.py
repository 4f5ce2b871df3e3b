"""The rocket definition and the panel method see the same geometry."""

from rocketjax.aerogeometry import panel_configuration
from rocketjax.studies.paper import rocket as paper


def test_panel_configuration_holds_the_rocket_geometry_objects():
    # one geometry: the panel method gets the rocket's own section and fin objects, no copy
    rocket = paper.paper_rocket()
    full, stage2 = (panel_configuration(rocket, k) for k in (0, 1))
    assert full.sections == rocket.body_sections(0)
    assert all(a is b for a, b in zip(full.sections, rocket.body_sections(0), strict=True))
    assert full.fin_sets == rocket.fin_sets
    assert stage2.fin_sets == (None, rocket.fin_sets[1])  # separated stage-1 column kept
    assert full.length == 4.0 and stage2.length == 3.0


def test_fin_size_variants_scale_about_the_trailing_edge():
    for scale in (0.75, 1.25):
        fin = paper.paper_rocket(stage1_fin_scale=scale).fin_sets[0]
        assert fin.span == 0.22 * scale and fin.trailing_edge_station_root == 4.0


def test_configuration_describe_is_plain_json():
    import json

    described = panel_configuration(paper.paper_rocket(), 0).describe()
    assert json.loads(json.dumps(described)) == described
    assert described["fin_sets"][0]["type"] == "FinSet" and "cant" not in described["fin_sets"][0]


def test_table_interface_matches():
    """The panel package's table fields and rocketjax's AeroTable fields are the same set (the
    two packages are separate on purpose: the panel method never imports JAX)."""
    import dataclasses

    from rocketjax_panel.tables import _ARRAYS, _SCALARS

    from rocketjax.aero import AeroTable

    assert set(_ARRAYS + _SCALARS) == {f.name for f in dataclasses.fields(AeroTable)}
