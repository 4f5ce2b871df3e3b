"""Range-safety exports: coordinates against independent oracles, ellipse rings, and the CSV,
GeoJSON, KML and PNG files read back."""

import ast
import csv
import json
import math
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import PIL.Image
import pymap3d
import pytest
from matplotlib.path import Path as MplPath

from rocketjax.output import export
from rocketjax.output.geodesy import WGS84_A, WGS84_E2, ellipse_ring_geodetic, ellipse_ring_ned

KML = {"k": "http://www.opengis.net/kml/2.2"}
NS = "{http://www.opengis.net/kml/2.2}"
SITE = {"latitude_deg": 67.8932, "longitude_deg": 21.1069, "altitude_m": 328.0}
PROVENANCE = {
    "rocketjax_version": "0.1.0",
    "seed": 20260101,
    "n_draws": 6,
    "rocket_file": 'examples/a&b <"two stage">.toml',
    "sources": ["thrust", "wind"],
}


def ellipse(center, axes, angle, probability=0.95):
    return {
        "center_m": list(center),
        "semi_axes_m": list(axes),
        "angle_deg": angle,
        "probability": probability,
    }


def make_bodies():
    rng = np.random.default_rng(3)
    stage1 = rng.normal([30e3, -4e3], [2e3, 1e3], (6, 2))
    stage1[2] = np.nan  # a failed draw: skipped on the map
    release = rng.normal([150e3, 20e3], [5e3, 3e3], (6, 2))
    return {
        "payload release": {"points_m": release, "ellipses": {}},
        "stage 1 impact": {
            "points_m": stage1,
            "ellipses": {
                "95%": ellipse([30e3, -4e3], [5e3, 2e3], 30.0),
                "3sigma": ellipse([30e3, -4e3], [6e3, 2.5e3], 30.0, 1 - math.exp(-4.5)),
            },
        },
        "stage 2 impact": {
            "points_m": rng.normal([190e3, 30e3], [8e3, 4e3], (6, 2)),
            "ellipses": {"1sigma": ellipse([190e3, 30e3], [8e3, 4e3], -75.0, 1 - math.exp(-0.5))},
        },
    }


def wrap_deg(x):
    """Longitude difference wrapped into [-180, 180)."""
    return (np.asarray(x) + 180.0) % 360.0 - 180.0


# --- coordinates ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "site",
    [(67.8932, 21.1069, 328.0), (0.0, 0.0, 0.0), (-33.9, 151.2, 50.0), (28.5, 179.9, 5.0),
     (89.5, -45.0, 2800.0), (-70.0, -179.95, 0.0)],
)  # fmt: skip
def test_ned_to_geodetic_matches_pymap3d(site):
    """pymap3d (an independent implementation, You's ECEF -> geodetic) on offsets up to 200 km
    horizontally and -150 km .. +10 km down. Both conversions are exact; they differ by float64
    rounding of ECEF coordinates of ~6.4e6 m (ulp 1e-9 m) and pymap3d's stopping rule (seen:
    1e-11 deg, 3e-9 m). 1e-9 deg (0.1 mm on the ground) and 1e-6 m sit far above that and far
    below any error a wrong axis, sign or radius would make (metres to kilometres)."""
    rng = np.random.default_rng(0)
    north, east = rng.uniform(-200e3, 200e3, (2, 400))
    down = rng.uniform(-150e3, 10e3, 400)
    lat, lon, alt = export.ned_to_geodetic(north, east, down, *site)
    ref_lat, ref_lon, ref_alt = pymap3d.ned2geodetic(north, east, down, *site)
    np.testing.assert_allclose(lat, ref_lat, rtol=0, atol=1e-9)  # deg, see docstring
    np.testing.assert_allclose(wrap_deg(lon - ref_lon), 0.0, rtol=0, atol=1e-9)  # deg
    np.testing.assert_allclose(alt, ref_alt, rtol=0, atol=1e-6)  # m
    assert np.all((lon > -180.0) & (lon <= 180.0))


def test_east_offset_at_the_equator_is_closed_form():
    """At (0°, λ0, h0) a point e east is ECEF (a + h0, e, 0) rotated by λ0: exactly latitude 0,
    longitude λ0 + atan(e / (a + h0)), height sqrt((a + h0)² + e²) - a."""
    east = np.array([1.0, 1e3, 5e4, 2e5, -2e5])
    h0 = 120.0
    lat, lon, alt = export.ned_to_geodetic(0.0 * east, east, 0.0, 0.0, 40.0, h0)
    # 1e-12 deg / 1e-7 m: float64 rounding of the ECEF sums (1e-9 m on 6.4e6 m) only.
    np.testing.assert_allclose(lat, 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(
        lon, 40.0 + np.degrees(np.arctan(east / (WGS84_A + h0))), atol=1e-12
    )
    np.testing.assert_allclose(alt, np.hypot(WGS84_A + h0, east) - WGS84_A, rtol=0, atol=1e-7)


def test_down_offset_moves_along_the_normal():
    """Down is minus the ellipsoid normal: latitude and longitude stay, height drops by d."""
    down = np.array([-100e3, -1e3, 0.0, 500.0])
    lat, lon, alt = export.ned_to_geodetic(0.0, 0.0, down, -41.3, 174.8, 20.0)
    # rounding only (1e-9 m of ECEF on 6.4e6 m is 1e-14 rad)
    np.testing.assert_allclose(lat, -41.3, rtol=0, atol=1e-11)
    np.testing.assert_allclose(lon, 174.8, rtol=0, atol=1e-11)
    np.testing.assert_allclose(alt, 20.0 - down, rtol=0, atol=1e-7)


@pytest.mark.parametrize("lat0", [0.0, 30.0, 45.0, 60.0, -70.0])
def test_north_offset_follows_the_meridian_series(lat0):
    """Along the meridian, with x = n / M(φ0) (M the meridian radius of curvature), the foot of
    the normal through the tangent-plane point n north satisfies n cos δ = ∫0^δ M cos(δ - u) du,
    so Δφ = x - (3/2) e² sinφ cosφ / (1 - e² sin²φ) · x² - x³/3 + O(e² x³) and the height is
    h = n² / (2M) · (1 + O(x²) + O(e² x))."""
    s, c = math.sin(math.radians(lat0)), math.cos(math.radians(lat0))
    w2 = 1.0 - WGS84_E2 * s * s
    m = WGS84_A * (1.0 - WGS84_E2) / w2**1.5
    north = np.array([1e3, 1e4, 5e4, 1e5, 2e5, -2e5])
    lat, lon, alt = export.ned_to_geodetic(north, 0.0, 0.0, lat0, 10.0, 0.0)
    x = north / m
    series = x - 1.5 * WGS84_E2 * s * c / w2 * x**2 - x**3 / 3.0
    # Tolerance: the first neglected term e² |x|³ (its coefficient is seen <= 0.5; at 200 km
    # 2e-7 rad = 1.3 m, while dropping the x² term errs by up to 5e-6 rad), plus 1e-13 rad for
    # rounding.
    tolerance = WGS84_E2 * np.abs(x) ** 3 + 1e-13
    assert np.all(np.abs(np.radians(lat - lat0) - series) <= tolerance)
    np.testing.assert_allclose(lon, 10.0, rtol=0, atol=1e-12)  # stays on the meridian
    # relative x² + e²|x| (the neglected orders; 1.2e-3 at 200 km, seen 3.5e-4)
    assert np.all(np.abs(alt / (north**2 / (2 * m)) - 1.0) <= x**2 + WGS84_E2 * np.abs(x))


@pytest.mark.parametrize(
    ("args", "words"),
    [
        ((0.0, 0.0, 0.0, 91.0, 0.0, 0.0), ["latitude_deg", "91.0", "[-90.0, 90.0]"]),
        ((0.0, 0.0, 0.0, 10.0, -181.0, 0.0), ["longitude_deg", "-181.0", "[-180.0, 180.0]"]),
        ((0.0, 0.0, 0.0, 10.0, 0.0, 2e5), ["altitude_m", "200000.0", "m"]),
        ((np.nan, 0.0, 0.0, 10.0, 0.0, 0.0), ["north_m", "nan"]),
        ((0.0, 6e6, 0.0, 10.0, 0.0, 0.0), ["east_m", "6000000.0", "5000000.0"]),
    ],
)
def test_bad_coordinates_name_field_value_and_range(args, words):
    with pytest.raises(ValueError) as info:
        export.ned_to_geodetic(*args)
    for word in words:
        assert word in str(info.value)


# --- ellipse rings -------------------------------------------------------------------------------
def test_ellipse_ring_shape_orientation_and_area():
    e = ellipse([1000.0, -500.0], [3000.0, 1200.0], 35.0)
    n = 64
    ring = ellipse_ring_ned(e, n)
    assert ring.shape == (n + 1, 2)
    np.testing.assert_array_equal(ring[0], ring[-1])  # closed exactly
    theta = math.radians(35.0)
    major = np.array([math.cos(theta), math.sin(theta)])  # from north toward east
    # the first point is the end of the major axis (rounding: 1e-9 m on 3 km)
    np.testing.assert_allclose(ring[0], e["center_m"] + 3000.0 * major, atol=1e-9)
    # every point is on the ellipse: (d·û / a)² + (d·v̂ / b)² = 1 (rounding, 1e-12)
    d = ring - e["center_m"]
    minor = np.array([-math.sin(theta), math.cos(theta)])
    np.testing.assert_allclose(
        (d @ major / 3000.0) ** 2 + (d @ minor / 1200.0) ** 2, 1.0, atol=1e-12
    )
    # signed shoelace area in map axes (east, north) > 0: counter-clockwise; equals the inscribed
    # polygon's a b (n/2) sin(2π/n) exactly but for rounding (1e-12 relative)
    east, north = ring[:, 1], ring[:, 0]
    area = 0.5 * np.sum(east[:-1] * north[1:] - east[1:] * north[:-1])
    np.testing.assert_allclose(
        area, 3000.0 * 1200.0 * n / 2 * math.sin(2 * math.pi / n), rtol=1e-12
    )


def test_engine_ellipse_holds_its_probability():
    """The engine's ellipse (``ellipse_summary``) drawn as a ring holds 95 % of a correlated
    normal sample: a wrong angle convention (from east, or clockwise) would hold far fewer."""
    from rocketjax.montecarlo.dispersion import ellipse_summary

    rng = np.random.default_rng(1)
    theta = math.radians(25.0)
    rotation = np.array([[math.cos(theta), -math.sin(theta)], [math.sin(theta), math.cos(theta)]])
    points = rng.normal(size=(4000, 2)) * [4000.0, 800.0] @ rotation.T + [2e4, 5e3]
    summary = ellipse_summary(points, np.ones(len(points), bool))
    ring = ellipse_ring_ned(summary, 360)
    inside = MplPath(ring).contains_points(points).mean()
    # binomial std of the fraction: sqrt(0.95 * 0.05 / 4000) = 0.0034; ±0.015 is 4.4 std
    assert abs(inside - 0.95) < 0.015
    # read with the angle from east, or turning toward west, the ring holds far less
    for wrong in (90.0 - summary["angle_deg"], -summary["angle_deg"]):
        ring = ellipse_ring_ned(summary | {"angle_deg": wrong}, 360)
        assert MplPath(ring).contains_points(points).mean() < 0.6


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"semi_axes_m": [-1.0, 2.0]}, ["semi_axes_m", "-1.0"]),
        ({"probability": 1.0}, ["probability", "(0, 1)"]),
        ({"center_m": [1.0, np.nan]}, ["center_m", "nan"]),
        ({"center_m": [1.0, 2.0, 3.0]}, ["center_m", "2 components"]),
    ],
)
def test_bad_ellipse_names_the_field(change, words):
    with pytest.raises(ValueError) as info:
        ellipse_ring_ned(ellipse([0.0, 0.0], [2.0, 1.0], 0.0) | change)
    for word in words:
        assert word in str(info.value)


def test_missing_ellipse_key_and_short_ring_are_refused():
    with pytest.raises(ValueError, match="angle_deg"):
        ellipse_ring_ned({"center_m": [0, 0], "semi_axes_m": [2, 1], "probability": 0.5})
    with pytest.raises(ValueError, match="n_points"):
        ellipse_ring_ned(ellipse([0.0, 0.0], [2.0, 1.0], 0.0), 3)


# --- KML -----------------------------------------------------------------------------------------
def kml_coordinates(placemark):
    text = placemark.find(".//k:coordinates", KML).text
    return np.array([[float(v) for v in c.split(",")] for c in text.split()])


def test_kml_parsed_back(tmp_path):
    bodies = make_bodies()
    path = export.write_kml(tmp_path / "ranges.kml", SITE, bodies, PROVENANCE, n_points=48)
    root = ET.parse(path).getroot()
    assert root.tag == "{http://www.opengis.net/kml/2.2}kml"
    document = root.find("k:Document", KML)
    data = {
        d.get("name"): d.find("k:value", KML).text
        for d in document.iterfind("k:ExtendedData/k:Data", KML)
    }
    assert data["rocket_file"] == PROVENANCE["rocket_file"]  # escaped and back
    # strings as they are, other values JSON-encoded
    decoded = {k: v if isinstance(PROVENANCE[k], str) else json.loads(v) for k, v in data.items()}
    assert decoded == PROVENANCE

    placemarks = {p.find("k:name", KML).text: p for p in root.iter(NS + "Placemark")}
    expected = {"launch site"}
    for name, body in bodies.items():
        ok = np.flatnonzero(~np.isnan(body["points_m"]).any(axis=1))
        expected |= {f"{name} draw {i}" for i in ok} | {
            f"{name} {label}" for label in body["ellipses"]
        }
    assert set(placemarks) == expected
    assert "stage 1 impact draw 2" not in placemarks  # the NaN row is skipped

    site = kml_coordinates(placemarks["launch site"])
    # the site's numbers are written as given (repr round-trips float64 exactly)
    np.testing.assert_array_equal(
        site, [[SITE["longitude_deg"], SITE["latitude_deg"], SITE["altitude_m"]]]
    )

    for name, body in bodies.items():
        for label, e in body["ellipses"].items():
            placemark = placemarks[f"{name} {label}"]
            ring = placemark.find("k:Polygon/k:outerBoundaryIs/k:LinearRing", KML)
            assert ring is not None
            coords = kml_coordinates(placemark)
            lat, lon = ellipse_ring_geodetic(e, SITE, 48)
            assert coords.shape == (49, 3)
            # written with repr: equal to the computed ring to 1e-9 deg (exactly, in practice)
            np.testing.assert_allclose(coords[:, 0], lon, rtol=0, atol=1e-9)
            np.testing.assert_allclose(coords[:, 1], lat, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(coords[0], coords[-1])
            fields = {
                d.get("name"): d.find("k:value", KML).text
                for d in placemark.iterfind(".//k:Data", KML)
            }
            assert float(fields["probability"]) == e["probability"]
            assert fields["label"] == label

    point = placemarks["stage 2 impact draw 4"]
    lat, lon, _ = export.ned_to_geodetic(
        *bodies["stage 2 impact"]["points_m"][4], 0.0, *SITE.values()
    )
    np.testing.assert_allclose(kml_coordinates(point)[0, :2], [lon, lat], rtol=0, atol=1e-9)  # deg


def test_kml_has_a_style_per_body(tmp_path):
    path = export.write_kml(tmp_path / "ranges.kml", SITE, make_bodies(), PROVENANCE)
    root = ET.parse(path).getroot()
    colours = {}
    for folder in root.iter(NS + "Folder"):
        styles = {"#" + s.get("id"): s for s in folder.iterfind("k:Style", KML)}
        urls = {p.find("k:styleUrl", KML).text for p in folder.iterfind("k:Placemark", KML)}
        assert len(urls) == 1 and urls <= set(styles)  # one style, defined in the folder
        colour = styles[urls.pop()].find("k:LineStyle/k:color", KML).text
        colours[folder.find("k:name", KML).text] = colour
    assert set(colours) == set(make_bodies())
    assert len(set(colours.values())) == 3


# --- GeoJSON -------------------------------------------------------------------------------------
def reject_constant(name):
    raise AssertionError(f"non-strict JSON number {name}")


def test_geojson_parsed_back(tmp_path):
    bodies = make_bodies()
    path = export.write_geojson(tmp_path / "ranges.geojson", SITE, bodies, PROVENANCE, n_points=40)
    document = json.loads(Path(path).read_text(), parse_constant=reject_constant)
    assert document["type"] == "FeatureCollection"
    assert document["properties"]["provenance"] == PROVENANCE
    assert document["properties"]["site"] == SITE
    kinds = {}
    for feature in document["features"]:
        assert feature["type"] == "Feature"
        assert set(feature) == {"type", "geometry", "properties"}
        kinds.setdefault(feature["properties"]["kind"], []).append(feature)
    (site,) = kinds["launch site"]
    assert site["geometry"] == {
        "type": "Point",
        "coordinates": [SITE["longitude_deg"], SITE["latitude_deg"], SITE["altitude_m"]],
    }
    n_points = sum(int((~np.isnan(b["points_m"]).any(axis=1)).sum()) for b in bodies.values())
    assert len(kinds["point"]) == n_points == 17
    for feature in kinds["point"]:
        body = bodies[feature["properties"]["body"]]
        north, east = body["points_m"][feature["properties"]["draw"]]
        lat, lon, _ = export.ned_to_geodetic(north, east, 0.0, *SITE.values())
        # lon first, then lat (RFC 7946); rounding only
        np.testing.assert_allclose(
            feature["geometry"]["coordinates"], [lon, lat], rtol=0, atol=1e-9
        )
    assert len(kinds["ellipse"]) == 3
    for feature in kinds["ellipse"]:
        props = feature["properties"]
        assert feature["geometry"]["type"] == "Polygon"
        (ring,) = np.asarray(feature["geometry"]["coordinates"])
        assert ring.shape == (41, 2) and np.array_equal(ring[0], ring[-1])  # closed
        lat, lon = ellipse_ring_geodetic(
            bodies[props["body"]]["ellipses"][props["label"]], SITE, 40
        )
        np.testing.assert_allclose(ring, np.stack([lon, lat], -1), rtol=0, atol=1e-9)  # deg
        # lon/lat order: at 67.9° N, longitude is the larger spread of the two for a round-ish
        # ellipse; here just check the ranges are the site's
        assert np.all(np.abs(ring[:, 0] - SITE["longitude_deg"]) < 10)
        assert np.all(np.abs(ring[:, 1] - SITE["latitude_deg"]) < 3)
        x, y = ring[:, 0], ring[:, 1]
        assert 0.5 * np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0  # counter-clockwise
        assert 0 < props["probability"] < 1


def test_geojson_refuses_bad_bodies(tmp_path):
    bodies = make_bodies()
    bodies["stage 1 impact"]["points_m"][0, 0] = np.inf
    with pytest.raises(ValueError, match=r"stage 1 impact.*points_m\[0\]"):
        export.write_geojson(tmp_path / "x.geojson", SITE, bodies, PROVENANCE)
    with pytest.raises(ValueError, match="ellipse"):
        export.write_geojson(
            tmp_path / "x.geojson",
            SITE,
            {"b": {"points_m": np.zeros((1, 2)), "ellipse": {}}},
            PROVENANCE,
        )
    with pytest.raises(ValueError, match=r"latitude_deg = 95"):
        export.write_geojson(tmp_path / "x.geojson", SITE | {"latitude_deg": 95.0}, {}, PROVENANCE)
    far = {"b": {"points_m": [[0.0, 0.0], [np.nan, 1.0], [0.0, 0.0], [9e6, 0.0]]}}
    with pytest.raises(ValueError, match=r"points_m \(finite rows\)\[2, 0\] = 9000000.0 m"):
        export.write_geojson(tmp_path / "x.geojson", SITE, far, PROVENANCE)
    with pytest.raises(ValueError, match="provenance"):
        export.write_geojson(tmp_path / "x.geojson", SITE, {}, {"x": float("nan")})
    assert not list(tmp_path.iterdir())


# --- CSV -----------------------------------------------------------------------------------------
def csv_columns():
    rng = np.random.default_rng(5)
    release = rng.normal(size=(5, 3)) * 1e5
    release[1] = np.nan
    return {
        "release_position_m": release,
        "apogee_m": np.array([1.5e5, np.nan, 1e-300, -0.0, 123.456]),
        "success": np.array([True, False, True, True, True]),
        "draw": np.arange(5),
    }


def test_csv_read_back(tmp_path):
    columns = csv_columns()
    path = export.write_csv(tmp_path / "draws.csv", columns, PROVENANCE)
    lines = Path(path).read_text().splitlines()
    comments = [line for line in lines if line.startswith("#")]
    assert lines[: len(comments)] == comments  # all at the top
    provenance = dict(line[2:].split(": ", 1) for line in comments[1:])
    assert {k: json.loads(v) for k, v in provenance.items()} == PROVENANCE

    rows = list(csv.reader(lines[len(comments) :]))
    header = [
        "release_position_m_0",
        "release_position_m_1",
        "release_position_m_2",
        "apogee_m",
        "success",
        "draw",
    ]
    assert rows[0] == header
    assert len(rows) == 6 and all(len(r) == len(header) for r in rows)
    assert rows[2][:4] == ["", "", "", ""]  # NaN is the empty field
    assert rows[2][4:] == ["0", "1"]

    table = np.genfromtxt(path, delimiter=",", skip_header=len(comments), names=True)
    for j in range(3):  # exact: floats are written with repr
        np.testing.assert_array_equal(
            table[f"release_position_m_{j}"], columns["release_position_m"][:, j]
        )
    np.testing.assert_array_equal(table["apogee_m"], columns["apogee_m"])
    np.testing.assert_array_equal(table["success"], columns["success"].astype(float))
    np.testing.assert_array_equal(table["draw"], np.arange(5))


@pytest.mark.parametrize(
    ("columns", "words"),
    [
        ({"a": np.array([1.0, np.inf])}, ["'a'", "row 1", "inf"]),
        ({"a": np.zeros(3), "b": np.zeros(4)}, ["'b'", "4 rows"]),
        ({"a": np.zeros((2, 2, 2))}, ["'a'", "(2, 2, 2)"]),
        ({"a,b": np.zeros(2)}, ["'a,b'"]),
        ({"a": np.array(["x", "y"])}, ["'a'", "dtype"]),
        ({"a_0": np.zeros(2), "a": np.zeros((2, 1))}, ["a_0", "more than once"]),
    ],
)
def test_csv_refuses_bad_columns(tmp_path, columns, words):
    with pytest.raises(ValueError) as info:
        export.write_csv(tmp_path / "draws.csv", columns, PROVENANCE)
    for word in words:
        assert word in str(info.value)
    assert not list(tmp_path.iterdir())


# --- atomic writes -------------------------------------------------------------------------------
WRITERS = {
    "csv": lambda path: export.write_csv(path, csv_columns(), PROVENANCE),
    "geojson": lambda path: export.write_geojson(path, SITE, make_bodies(), PROVENANCE),
    "kml": lambda path: export.write_kml(path, SITE, make_bodies(), PROVENANCE),
    "png": lambda path: export.plot_impacts(path, make_bodies()),
}


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_failure_after_the_content_is_written_keeps_the_old_file(tmp_path, monkeypatch, kind):
    """fsync fails once the whole temporary file is written: the old file stays, the temporary
    one goes."""
    path = tmp_path / f"out.{kind}"
    path.write_text("old\n")

    def fail(fd):
        assert os.fstat(fd).st_size > 100  # the content reached the temporary file
        raise OSError("disk full")

    monkeypatch.setattr(export.os, "fsync", fail)
    with pytest.raises(OSError, match="disk full"):
        WRITERS[kind](path)
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


@pytest.mark.parametrize("kind", sorted(WRITERS))
def test_a_write_replaces_the_old_file_keeping_its_mode(tmp_path, kind):
    path = tmp_path / f"out.{kind}"
    path.write_text("old\n")
    path.chmod(0o640)
    WRITERS[kind](path)
    assert path.read_bytes() != b"old\n"
    assert path.stat().st_mode & 0o777 == 0o640
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


def test_serialisers_failing_midway_leave_no_file(tmp_path, monkeypatch):
    """The serialisers themselves fail part-way through the write (CSV rows, PNG bytes) or
    before it (KML text): no partial file is left, and an old file stays as it was."""

    class FailingWriter:
        def __init__(self, f, **kwargs):
            self.f = f

        def writerow(self, row):
            self.f.write(",".join(row) + "\n")

        def writerows(self, rows):
            self.f.write("1.0,2.0\n")
            raise RuntimeError("serialiser failed")

    monkeypatch.setattr(export.csv, "writer", FailingWriter)
    with pytest.raises(RuntimeError, match="serialiser failed"):
        WRITERS["csv"](tmp_path / "new.csv")

    def failing_savefig(self, f, **kwargs):
        f.write(b"\x89PNG partial")
        raise RuntimeError("serialiser failed")

    monkeypatch.setattr(export.Figure, "savefig", failing_savefig)
    with pytest.raises(RuntimeError, match="serialiser failed"):
        WRITERS["png"](tmp_path / "new.png")

    old = tmp_path / "old.kml"
    old.write_text("old kml\n")
    monkeypatch.setattr(export.simplekml.Kml, "kml", lambda self, *a, **k: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        WRITERS["kml"](old)
    assert old.read_text() == "old kml\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.kml"]


# --- plot ----------------------------------------------------------------------------------------
def pixels_of(image, rgb_hex):
    """Pixels of colour ``rgb_hex`` blended with white (any alpha >= 0.3; antialiasing, marker
    transparency): on the segment white -> colour within 0.03."""
    d = np.array([int(rgb_hex[i : i + 2], 16) / 255 for i in (0, 2, 4)]) - 1.0
    offset = image - 1.0
    t = offset @ d / (d @ d)
    off_line = np.linalg.norm(offset - t[..., None] * d, axis=-1)
    return int(np.sum((t > 0.3) & (off_line < 0.03)))


def test_plot_is_a_png_with_every_body(tmp_path):
    import matplotlib.image

    path = export.plot_impacts(tmp_path / "impacts.png", make_bodies(), PROVENANCE)
    assert Path(path).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(path)[..., :3]
    assert image.shape[0] > 400 and image.shape[1] > 400
    for rgb in export.BODY_COLOURS[:3]:  # each body's points are drawn in its colour
        assert pixels_of(image, rgb) > 50
    assert pixels_of(image, export.BODY_COLOURS[3]) == 0  # a fourth body's colour is not
    with PIL.Image.open(path) as png:
        assert json.loads(png.text["provenance"]) == PROVENANCE


def test_export_modules_do_not_import_jax():
    folder = Path(export.__file__).parent
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                names = [node.module or ""]
            assert not any(n.split(".")[0] in ("jax", "jaxlib", "equinox") for n in names), path


def test_the_docs_example_runs(tmp_path, monkeypatch):
    """The example of ``docs/exports.md`` runs and writes its four files."""
    text = (Path(__file__).resolve().parents[1] / "docs" / "exports.md").read_text()
    code = text.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "docs/exports.md", "exec"), {})
    names = ["draws.csv", "impacts.png", "ranges.geojson", "ranges.kml"]
    assert sorted(p.name for p in tmp_path.iterdir()) == names
