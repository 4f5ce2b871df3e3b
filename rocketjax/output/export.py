"""Range-safety exports: per-draw CSV, GeoJSON, KML and a PNG of impact points and ellipses.

Positions come in the ground frame G (local North-East-Down at the launch site, m); the map
formats carry WGS84 longitude/latitude from ``ned_to_geodetic``. Ground features (impact and
release points projected on the ground, ellipses) are placed at z_G = 0 and written as 2-D
positions (KML: ``clampToGround``), since the height of the tangent plane above the ellipsoid
(≈ d²/2R, 0.8 km at 100 km) is an artefact of the flat-Earth dynamics, not a ground height.

Every writer is atomic (a temporary file in the target's folder, then ``os.replace``) and embeds
the caller's ``provenance`` (a JSON-serialisable mapping). Numpy, matplotlib and simplekml; no
JAX.
"""

import csv
import html
import json
import os
import tempfile
from collections.abc import Callable, Mapping

import numpy as np
import simplekml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .geodesy import (
    OFFSET_LIMIT_M,
    check_ellipse,
    check_range,
    check_site,
    ellipse_ring_geodetic,
    ellipse_ring_ned,
    ned_to_geodetic,
)

__all__ = [
    "ellipse_ring_geodetic",
    "ellipse_ring_ned",
    "ned_to_geodetic",
    "plot_impacts",
    "write_csv",
    "write_geojson",
    "write_kml",
]

FRAME = (
    "points and ellipses: local North-East-Down at the launch site (x north, y east, z down, m; "
    "flat Earth), mapped through the tangent plane to WGS84 longitude/latitude (deg)"
)
#: Colours (RGB hex) of the bodies, in order, shared by the KML styles and the plot.
BODY_COLOURS = ("1f77b4", "d62728", "2ca02c", "ff7f0e", "9467bd", "8c564b", "e377c2", "17becf")
_BODY_KEYS = ("points_m", "ellipses")


# --- atomic writes -------------------------------------------------------------------------------
def _new_file_mode(path) -> int:
    """Permission bits for the written file: the old file's, else 0o666 less the umask."""
    try:
        return os.stat(path).st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def atomic_write(path, write: Callable, binary: bool = False) -> str:
    """Call ``write(file)`` on a temporary file in ``path``'s folder, then ``os.replace`` it onto
    ``path``. If ``write`` raises, the temporary file is removed and ``path`` is left as it was
    (absent or the old file). Text files are UTF-8 with ``\\n`` line ends. Returns ``path``."""
    path = os.fspath(path)
    folder = os.path.dirname(os.path.abspath(path))
    mode = _new_file_mode(path)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{os.path.basename(path)}.", suffix=".tmp")
    try:
        kwargs = {} if binary else {"encoding": "utf-8", "newline": ""}
        with os.fdopen(fd, "wb" if binary else "w", **kwargs) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


# --- input checks --------------------------------------------------------------------------------
def check_provenance(provenance) -> dict:
    """``provenance`` as a dict of str keys to strict-JSON values (no NaN/inf)."""
    if not isinstance(provenance, Mapping):
        raise ValueError(f"provenance must be a mapping, got {type(provenance).__name__}")
    out = {}
    for key, value in provenance.items():
        if not isinstance(key, str) or not key or "\n" in key or "\r" in key:
            raise ValueError(f"provenance key {key!r} must be a non-empty one-line string")
        try:
            json.dumps(value, allow_nan=False)
        except (TypeError, ValueError) as error:
            raise ValueError(
                f"provenance[{key!r}] = {value!r} is not strict JSON: {error}"
            ) from None
        out[key] = value
    return out


def _check_name(kind: str, name) -> str:
    if not isinstance(name, str) or not name.strip() or any(c in name for c in "\r\n"):
        raise ValueError(f"{kind} {name!r} must be a non-empty one-line string")
    return name


def check_points(points_m, owner="points_m") -> tuple[np.ndarray, np.ndarray]:
    """``points_m`` (n, 2) (north, east in G, m) -> (finite rows (m, 2), their draw indices (m,)).
    Rows holding a NaN (failed draws) are skipped; an infinite value is an error."""
    pts = np.asarray(points_m, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{owner} must have shape (n, 2) (north, east), got {pts.shape}")
    if np.any(np.isinf(pts)):
        row = int(np.argwhere(np.isinf(pts))[0, 0])
        raise ValueError(f"{owner}[{row}] = {pts[row].tolist()} m is not finite (NaN skips a row)")
    keep = ~np.any(np.isnan(pts), axis=1)
    check_range(f"{owner} (finite rows)", pts[keep], -OFFSET_LIMIT_M, OFFSET_LIMIT_M, "m")
    return pts[keep], np.flatnonzero(keep)


def check_bodies(bodies) -> dict:
    """``bodies = {name: {"points_m": (n, 2), "ellipses": {label: ellipse}}}`` -> the same with
    ``points_m`` as its finite rows, ``draws`` (their indices) and validated ellipses."""
    if not isinstance(bodies, Mapping):
        raise ValueError(f"bodies must be a mapping, got {type(bodies).__name__}")
    out = {}
    for name, body in bodies.items():
        _check_name("body name", name)
        if not isinstance(body, Mapping):
            raise ValueError(f"bodies[{name!r}] must be a mapping, got {type(body).__name__}")
        unknown = sorted(set(body) - set(_BODY_KEYS))
        if unknown or "points_m" not in body:
            raise ValueError(f"bodies[{name!r}] has keys {sorted(body)}; allowed {_BODY_KEYS}")
        points, draws = check_points(body["points_m"], f"bodies[{name!r}].points_m")
        if not isinstance(body.get("ellipses", {}), Mapping):
            raise ValueError(f"bodies[{name!r}].ellipses must be a mapping of label -> ellipse")
        ellipses = {}
        for label, ellipse in body.get("ellipses", {}).items():
            _check_name(f"bodies[{name!r}] ellipse label", label)
            ellipses[label] = check_ellipse(ellipse, f"bodies[{name!r}].ellipses[{label!r}]")
        out[name] = {"points_m": points, "draws": draws, "ellipses": ellipses}
    return out


def _ellipse_properties(ellipse: dict) -> dict:
    return {
        "probability": ellipse["probability"],
        "center_m": ellipse["center_m"].tolist(),
        "semi_axes_m": ellipse["semi_axes_m"].tolist(),
        "angle_deg": ellipse["angle_deg"],
    }


# --- CSV -----------------------------------------------------------------------------------------
def _csv_columns(columns) -> tuple[list[str], list[np.ndarray]]:
    """Expand ``columns`` into header names and 1-D value arrays of one length."""
    if not isinstance(columns, Mapping) or not columns:
        raise ValueError("columns must be a non-empty mapping of name -> array (n) or (n, k)")
    names, values, n = [], [], None
    for name, value in columns.items():
        _check_name("column name", name)
        if any(c in name for c in ',"#'):
            raise ValueError(f"column name {name!r} must not contain ',', '\"' or '#'")
        arr = np.asarray(value)
        if arr.dtype.kind not in "biuf":
            raise ValueError(f"column {name!r} has dtype {arr.dtype}; allowed: bool, int, float")
        if arr.ndim not in (1, 2):
            raise ValueError(f"column {name!r} has shape {arr.shape}; allowed (n,) or (n, k)")
        if n is not None and arr.shape[0] != n:
            raise ValueError(f"column {name!r} has {arr.shape[0]} rows; the others have {n}")
        n = arr.shape[0]
        if arr.ndim == 1:
            names.append(name)
            values.append(arr)
        else:
            names += [f"{name}_{j}" for j in range(arr.shape[1])]
            values += [arr[:, j] for j in range(arr.shape[1])]
    duplicates = sorted({x for x in names if names.count(x) > 1})
    if duplicates:
        raise ValueError(f"expanded column names {duplicates} occur more than once")
    return names, values


def format_number(value, column: str, row: int) -> str:
    """A CSV field: an integer as is, a bool as 1/0, a float as its shortest exact repr, NaN as
    the empty field; ±inf is an error naming the column and row."""
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    x = float(value)
    if np.isnan(x):
        return ""
    if np.isinf(x):
        raise ValueError(f"column {column!r} row {row} = {x} is not finite (allowed: finite, NaN)")
    return repr(x)


def write_csv(path, columns: Mapping, provenance: Mapping) -> str:
    """Per-draw results as CSV, one row per draw.

    **Arguments:**

    - ``path``: the file to write (atomically).
    - ``columns``: ``{name: array (n,) or (n, k)}`` of bool, int or float; an (n, k) column
      becomes ``name_0 … name_{k-1}`` (e.g. ``release_position_m_0``). Units belong in the name.
    - ``provenance``: strict-JSON mapping, written first as ``# key: <json>`` lines.

    The header line follows the comment lines. Floats are written exactly (shortest repr); NaN
    (no value, e.g. a failed draw) is the empty field; ±inf is refused. Returns ``path``."""
    provenance = check_provenance(provenance)
    names, values = _csv_columns(columns)
    rows = [
        [format_number(col[i], names[j], i) for j, col in enumerate(values)]
        for i in range(values[0].shape[0])
    ]

    def write(f):
        f.write("# rocketjax per-draw results: one row per draw; an empty field is NaN\n")
        for key, value in provenance.items():
            f.write(f"# {key}: {json.dumps(value, allow_nan=False)}\n")
        writer = csv.writer(f, lineterminator="\n")
        writer.writerow(names)
        writer.writerows(rows)

    return atomic_write(path, write)


# --- GeoJSON -------------------------------------------------------------------------------------
def _lonlat(points_m: np.ndarray, site) -> list[list[float]]:
    lat, lon, _ = ned_to_geodetic(points_m[:, 0], points_m[:, 1], 0.0, *site)
    return [[float(x), float(y)] for x, y in zip(lon, lat, strict=True)]


def geojson_document(site: Mapping, bodies: Mapping, provenance: Mapping, n_points=72) -> dict:
    """The GeoJSON (RFC 7946) FeatureCollection that ``write_geojson`` writes, as a dict."""
    lat0, lon0, alt0 = check_site(site)
    bodies = check_bodies(bodies)
    features = [_feature("Point", [lon0, lat0, alt0], {"kind": "launch site"})]
    for name, body in bodies.items():
        coords = _lonlat(body["points_m"], (lat0, lon0, alt0))
        for draw, point in zip(body["draws"].tolist(), coords, strict=True):
            features.append(
                _feature("Point", point, {"kind": "point", "body": name, "draw": draw})
            )
        for label, ellipse in body["ellipses"].items():
            lat, lon = ellipse_ring_geodetic(ellipse, site, n_points)
            ring = [[float(x), float(y)] for x, y in zip(lon, lat, strict=True)]
            props = {"kind": "ellipse", "body": name, "label": label}
            features.append(_feature("Polygon", [ring], props | _ellipse_properties(ellipse)))
    return {
        "type": "FeatureCollection",
        "properties": {
            "provenance": check_provenance(provenance),
            "frame": FRAME,
            "site": {"latitude_deg": lat0, "longitude_deg": lon0, "altitude_m": alt0},
        },
        "features": features,
    }


def _feature(kind: str, coordinates, properties: dict) -> dict:
    geometry = {"type": kind, "coordinates": coordinates}
    return {"type": "Feature", "geometry": geometry, "properties": properties}


def write_geojson(path, site: Mapping, bodies: Mapping, provenance: Mapping, n_points=72) -> str:
    """Launch site, points and ellipses as a GeoJSON FeatureCollection (RFC 7946).

    **Arguments:**

    - ``site``: ``{"latitude_deg", "longitude_deg", "altitude_m"}`` (WGS84; deg, deg, m).
    - ``bodies``: ``{name: {"points_m": (n, 2) north/east in G (m), NaN rows skipped,
      "ellipses": {label: ellipse dict}}}`` (ellipses as ``ellipse_summary`` reports them).
    - ``provenance``: strict-JSON mapping, in the top-level ``"properties"`` (a foreign member).
    - ``n_points``: points on each ellipse ring before closing it.

    Features: the site (Point ``[lon, lat, alt_m]``, ``kind: "launch site"``); each draw's point
    (Point ``[lon, lat]``, ``kind: "point"``, ``body``, ``draw`` = row of ``points_m``); each
    ellipse (Polygon with one closed counter-clockwise ring, ``kind: "ellipse"``, ``body``,
    ``label``, ``probability``, ``center_m``, ``semi_axes_m``, ``angle_deg``). Returns ``path``."""
    document = geojson_document(site, bodies, provenance, n_points)
    text = json.dumps(document, allow_nan=False, indent=1)
    return atomic_write(path, lambda f: f.write(text + "\n"))


# --- KML -----------------------------------------------------------------------------------------
def _kml_colour(rgb_hex: str, alpha: str = "ff") -> str:
    """KML colour ``aabbggrr`` from ``rrggbb``."""
    return alpha + rgb_hex[4:6] + rgb_hex[2:4] + rgb_hex[0:2]


def _kml_style(rgb_hex: str) -> simplekml.Style:
    style = simplekml.Style()
    style.iconstyle.color = _kml_colour(rgb_hex)
    style.iconstyle.scale = 0.6
    style.iconstyle.icon.href = "https://maps.google.com/mapfiles/kml/shapes/placemark_circle.png"
    style.labelstyle.scale = 0.0
    style.linestyle.color = _kml_colour(rgb_hex)
    style.linestyle.width = 2
    style.polystyle.fill = 0
    style.polystyle.outline = 1
    return style


def _add_data(feature, values: Mapping) -> None:
    """ExtendedData ``<Data name=key><value>json</value>``; simplekml leaves values unescaped."""
    for key, value in values.items():
        text = value if isinstance(value, str) else json.dumps(value, allow_nan=False)
        feature.extendeddata.newdata(name=key, value=html.escape(text, quote=False))


def kml_document(site: Mapping, bodies: Mapping, provenance: Mapping, n_points=72) -> str:
    """The KML text that ``write_kml`` writes."""
    lat0, lon0, alt0 = check_site(site)
    bodies = check_bodies(bodies)
    provenance = check_provenance(provenance)
    kml = simplekml.Kml(name="rocketjax range-safety export")
    kml.document.description = FRAME
    _add_data(kml.document, provenance)
    launch = kml.newpoint(name="launch site", coords=[(lon0, lat0, alt0)])
    launch.altitudemode = simplekml.AltitudeMode.clamptoground
    for index, (name, body) in enumerate(bodies.items()):
        style = _kml_style(BODY_COLOURS[index % len(BODY_COLOURS)])
        folder = kml.newfolder(name=name)
        coords = _lonlat(body["points_m"], (lat0, lon0, alt0))
        for draw, point in zip(body["draws"].tolist(), coords, strict=True):
            placemark = folder.newpoint(name=f"{name} draw {draw}", coords=[tuple(point)])
            placemark.altitudemode = simplekml.AltitudeMode.clamptoground
            placemark.style = style
            _add_data(placemark, {"body": name, "draw": draw})
        for label, ellipse in body["ellipses"].items():
            lat, lon = ellipse_ring_geodetic(ellipse, site, n_points)
            ring = [(float(x), float(y)) for x, y in zip(lon, lat, strict=True)]
            polygon = folder.newpolygon(name=f"{name} {label}", outerboundaryis=ring)
            polygon.description = f"{name}: {label} ellipse, probability {ellipse['probability']}"
            polygon.altitudemode = simplekml.AltitudeMode.clamptoground
            polygon.tessellate = 1
            polygon.style = style
            _add_data(polygon, {"body": name, "label": label} | _ellipse_properties(ellipse))
    return kml.kml()


def write_kml(path, site: Mapping, bodies: Mapping, provenance: Mapping, n_points=72) -> str:
    """Launch site, points and ellipses as KML 2.2, to open in Google Earth.

    Arguments as ``write_geojson``. The Document holds the provenance as ExtendedData (each
    value JSON-encoded unless a string) and the frame as its description; the site is a Point
    Placemark "launch site"; each body is a Folder with its own style (colour) holding a Point
    Placemark per draw ("<body> draw <i>") and a Polygon Placemark per ellipse ("<body>
    <label>", its LinearRing closed, ExtendedData ``probability``, ``center_m``, ``semi_axes_m``,
    ``angle_deg``). Everything is ``clampToGround``. Returns ``path``."""
    text = kml_document(site, bodies, provenance, n_points)
    return atomic_write(path, lambda f: f.write(text))


# --- plot ----------------------------------------------------------------------------------------
_ELLIPSE_LINES = ("-", "--", ":", "-.")


def plot_impacts(
    path, bodies: Mapping, provenance=None, title="impact points and ellipses", n_points=180
) -> str:
    """PNG of each body's points and ellipses in km east (x) / north (y) of the launch site
    (equal axes, legend); ``bodies`` as in ``write_geojson``. A ``provenance`` mapping, if given,
    goes into the PNG's text metadata (key ``provenance``, as JSON). Written atomically; returns
    ``path``."""
    metadata = {"Software": "rocketjax"}
    if provenance is not None:
        metadata["provenance"] = json.dumps(check_provenance(provenance), allow_nan=False)
    bodies = check_bodies(bodies)
    fig = Figure(figsize=(7.5, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.plot([0.0], [0.0], "k^", label="launch site")
    for index, (name, body) in enumerate(bodies.items()):
        colour = "#" + BODY_COLOURS[index % len(BODY_COLOURS)]
        km = body["points_m"] / 1e3
        ax.scatter(km[:, 1], km[:, 0], s=8, color=colour, alpha=0.6, label=f"{name} points")
        for k, (label, ellipse) in enumerate(body["ellipses"].items()):
            ring = ellipse_ring_ned(ellipse, n_points) / 1e3
            line = _ELLIPSE_LINES[k % len(_ELLIPSE_LINES)]
            ax.plot(ring[:, 1], ring[:, 0], line, color=colour, label=f"{name} {label}")
    ax.set(xlabel="east of the launch site (km)", ylabel="north of the launch site (km)")
    ax.set_title(title)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    return atomic_write(
        path, lambda f: fig.savefig(f, format="png", dpi=110, metadata=metadata), binary=True
    )
