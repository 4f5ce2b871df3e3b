"""The launch site's local North-East-Down frame on the WGS84 ellipsoid, and ellipse outlines.

The ground frame G of the dynamics is local North-East-Down (NED) at the launch site: ``x_G``
north, ``y_G`` east, ``z_G`` down, in metres, on a flat Earth. To place a point of G on a map, it
is taken as a point of the tangent plane at the site, converted exactly to Earth-centred
Earth-fixed (ECEF) coordinates, and from there to WGS84 geodetic latitude, longitude and height.
Numpy only (no JAX).
"""

import math
from collections.abc import Mapping

import numpy as np

#: WGS84 semi-major axis (m) and flattening (NIMA TR8350.2, 3rd ed., Table 3.1).
WGS84_A = 6378137.0
WGS84_F = 1.0 / 298.257223563
#: First eccentricity squared, e² = f (2 - f).
WGS84_E2 = WGS84_F * (2.0 - WGS84_F)

#: Allowed site altitude (m above the ellipsoid): from the Dead Sea shore to balloon altitudes.
SITE_ALTITUDE_RANGE_M = (-1.0e4, 1.0e5)
#: Allowed |offset| from the site along each NED axis (m): the tangent plane stays well away
#: from the Earth's centre (a flat-Earth trajectory is meaningless long before this).
OFFSET_LIMIT_M = 5.0e6
#: Fewest points on an ellipse ring (before it is closed).
MIN_RING_POINTS = 8


def check_range(name: str, value, low: float, high: float, unit: str = "") -> np.ndarray:
    """``value`` as a float array; ``ValueError`` naming ``name``, the value (for an array, its
    first bad element and index) and the closed range ``[low, high]`` unless every element is
    finite and inside it."""
    arr = np.asarray(value, dtype=float)
    bad = ~(np.isfinite(arr) & (arr >= low) & (arr <= high))
    if np.any(bad):
        unit_text = f" {unit}" if unit else ""
        if arr.ndim == 0 or arr.size <= 3:
            where = f"{name} = {arr.tolist()}{unit_text}"
        else:
            index = tuple(int(k) for k in np.argwhere(bad)[0])
            where = f"{name}[{', '.join(map(str, index))}] = {arr[index]}{unit_text}"
            where += f" (1st of {int(bad.sum())} bad values)"
        raise ValueError(f"{where} is outside the allowed range [{low}, {high}]{unit_text}")
    return arr


def _radius_prime_vertical(sin_lat):
    """N(φ) = a / sqrt(1 - e² sin²φ) (m), the prime-vertical radius of curvature."""
    return WGS84_A / np.sqrt(1.0 - WGS84_E2 * sin_lat**2)


def geodetic_to_ecef(lat_deg, lon_deg, alt_m):
    """WGS84 geodetic latitude, longitude (deg) and height (m) -> ECEF ``(x, y, z)`` (m)."""
    lat, lon = np.radians(lat_deg), np.radians(lon_deg)
    n = _radius_prime_vertical(np.sin(lat))
    x = (n + alt_m) * np.cos(lat) * np.cos(lon)
    y = (n + alt_m) * np.cos(lat) * np.sin(lon)
    z = (n * (1.0 - WGS84_E2) + alt_m) * np.sin(lat)
    return x, y, z


def ecef_to_geodetic(x, y, z, tolerance_rad=1e-15, max_iterations=20):
    """ECEF ``(x, y, z)`` (m) -> WGS84 latitude, longitude (deg) and height (m).

    Fixed-point iteration φ ← atan2(z + e² N(φ) sin φ, p), p = sqrt(x² + y²), which contracts
    by about e² ≈ 0.0067 per step (7 steps reach 1e-15 rad near the surface), then the height
    h = p cos φ + z sin φ - a² / N(φ), which holds at every latitude, the poles included."""
    x, y, z = (np.asarray(c, dtype=float) for c in (x, y, z))
    p = np.hypot(x, y)
    lat = np.arctan2(z, p * (1.0 - WGS84_E2))
    for _ in range(max_iterations):
        n = _radius_prime_vertical(np.sin(lat))
        new = np.arctan2(z + WGS84_E2 * n * np.sin(lat), p)
        converged = np.all(np.abs(new - lat) <= tolerance_rad)
        lat = new
        if converged:
            break
    n = _radius_prime_vertical(np.sin(lat))
    alt = p * np.cos(lat) + z * np.sin(lat) - WGS84_A**2 / n
    return np.degrees(lat), np.degrees(np.arctan2(y, x)), alt


def check_site_coordinates(site_lat_deg, site_lon_deg, site_alt_m, owner="site"):
    """Validate a launch site: latitude in [-90, 90] deg, longitude in [-180, 180] deg, altitude
    in ``SITE_ALTITUDE_RANGE_M``; returns the three as floats."""
    lat = check_range(f"{owner}.latitude_deg", site_lat_deg, -90.0, 90.0, "deg")
    lon = check_range(f"{owner}.longitude_deg", site_lon_deg, -180.0, 180.0, "deg")
    alt = check_range(f"{owner}.altitude_m", site_alt_m, *SITE_ALTITUDE_RANGE_M, "m")
    if lat.ndim or lon.ndim or alt.ndim:
        raise ValueError(f"{owner}: latitude, longitude and altitude must be scalars")
    return float(lat), float(lon), float(alt)


def ned_to_geodetic(north_m, east_m, down_m, site_lat_deg, site_lon_deg, site_alt_m):
    """Points of the site's local NED frame -> WGS84 geodetic coordinates.

    **Arguments:**

    - ``north_m``, ``east_m``, ``down_m``: offsets from the site along local north, east and down
      (the ground frame G: ``x_G``, ``y_G``, ``z_G``), in m; arrays of any one broadcastable shape,
      each component within ±``OFFSET_LIMIT_M``.
    - ``site_lat_deg``, ``site_lon_deg``: the site's geodetic latitude in [-90, 90] deg and
      longitude in [-180, 180] deg; ``site_alt_m``: its height above the WGS84 ellipsoid (m).

    **Returns:** ``(lat_deg, lon_deg, alt_m)``, arrays of the broadcast shape: geodetic latitude
    (deg), longitude in (-180, 180] (deg), height above the ellipsoid (m).

    The offset is a point of the tangent plane at the site, so it is exact (no small-offset
    approximation): r_ECEF = r_site + n·û_north + e·û_east + d·û_down."""
    lat0, lon0, alt0 = check_site_coordinates(site_lat_deg, site_lon_deg, site_alt_m)
    limit = OFFSET_LIMIT_M
    n = check_range("north_m", north_m, -limit, limit, "m")
    e = check_range("east_m", east_m, -limit, limit, "m")
    d = check_range("down_m", down_m, -limit, limit, "m")
    x0, y0, z0 = geodetic_to_ecef(lat0, lon0, alt0)
    sin_lat, cos_lat = math.sin(math.radians(lat0)), math.cos(math.radians(lat0))
    sin_lon, cos_lon = math.sin(math.radians(lon0)), math.cos(math.radians(lon0))
    x = x0 - sin_lat * cos_lon * n - sin_lon * e - cos_lat * cos_lon * d
    y = y0 - sin_lat * sin_lon * n + cos_lon * e - cos_lat * sin_lon * d
    z = z0 + cos_lat * n - sin_lat * d
    return ecef_to_geodetic(x, y, z)


def check_site(site: Mapping) -> tuple[float, float, float]:
    """A ``site`` mapping ``{"latitude_deg", "longitude_deg", "altitude_m"}`` -> the three floats
    (validated as in ``check_site_coordinates``)."""
    if not isinstance(site, Mapping):
        raise ValueError(f"site must be a mapping, got {type(site).__name__}")
    keys = ("latitude_deg", "longitude_deg", "altitude_m")
    missing = [k for k in keys if k not in site]
    if missing:
        raise ValueError(f"site is missing {missing}; it needs {list(keys)}")
    return check_site_coordinates(*(site[k] for k in keys))


def check_ellipse(ellipse: Mapping, owner="ellipse") -> dict:
    """Validate an ellipse as ``rocketjax.montecarlo.dispersion.ellipse_summary`` reports it;
    returns ``{"center_m": (2,), "semi_axes_m": (2,), "angle_deg", "probability"}`` as floats.

    ``center_m`` = (north, east) of the centre in G (m), ``semi_axes_m`` = (major, minor) >= 0
    (m), ``angle_deg`` = angle of the major axis from +x_G (north) toward +y_G (east), and
    ``probability`` in (0, 1)."""
    if not isinstance(ellipse, Mapping):
        raise ValueError(f"{owner} must be a mapping, got {type(ellipse).__name__}")
    missing = [
        k for k in ("center_m", "semi_axes_m", "angle_deg", "probability") if k not in ellipse
    ]
    if missing:
        raise ValueError(f"{owner} is missing {missing}")
    center = check_range(
        f"{owner}.center_m", ellipse["center_m"], -OFFSET_LIMIT_M, OFFSET_LIMIT_M, "m"
    )
    axes = check_range(f"{owner}.semi_axes_m", ellipse["semi_axes_m"], 0.0, OFFSET_LIMIT_M, "m")
    for name, arr in (("center_m", center), ("semi_axes_m", axes)):
        if arr.shape != (2,):
            raise ValueError(f"{owner}.{name} must have 2 components, got shape {arr.shape}")
    angle = check_range(f"{owner}.angle_deg", ellipse["angle_deg"], -360.0, 360.0, "deg")
    p = float(np.asarray(ellipse["probability"], dtype=float))
    if not 0.0 < p < 1.0:
        raise ValueError(f"{owner}.probability = {p} is outside the allowed range (0, 1)")
    return {"center_m": center, "semi_axes_m": axes, "angle_deg": float(angle), "probability": p}


def ellipse_ring_ned(ellipse: Mapping, n_points: int = 72, owner="ellipse") -> np.ndarray:
    """A closed ring of ``n_points + 1`` points ``(north_m, east_m)`` (m, in G) on the ellipse.

    Point k is c + a cos t_k û - b sin t_k v̂ with t_k = 2πk/n_points, û the major axis (at
    ``angle_deg`` from north toward east), v̂ = û turned 90° toward east, a, b the semi-axes; the
    last point repeats the first exactly. The minus sign makes the ring run counter-clockwise on
    a map (east right, north up), as RFC 7946 asks of a polygon's exterior ring."""
    if isinstance(n_points, bool) or not isinstance(n_points, int) or n_points < MIN_RING_POINTS:
        raise ValueError(f"n_points = {n_points!r} must be an integer >= {MIN_RING_POINTS}")
    e = check_ellipse(ellipse, owner)
    a, b = e["semi_axes_m"]
    theta = math.radians(e["angle_deg"])
    u = np.array([math.cos(theta), math.sin(theta)])
    v = np.array([-math.sin(theta), math.cos(theta)])
    t = 2.0 * np.pi * np.arange(n_points) / n_points
    ring = e["center_m"] + np.outer(a * np.cos(t), u) - np.outer(b * np.sin(t), v)
    return np.vstack([ring, ring[:1]])


def ellipse_ring_geodetic(ellipse: Mapping, site: Mapping, n_points: int = 72, owner="ellipse"):
    """``ellipse_ring_ned`` on the ground (z_G = 0) at ``site`` -> ``(lat_deg, lon_deg)``, each
    ``(n_points + 1,)``, WGS84 (deg); closed (the last point equals the first)."""
    ring = ellipse_ring_ned(ellipse, n_points, owner)
    lat, lon, _ = ned_to_geodetic(ring[:, 0], ring[:, 1], 0.0, *check_site(site))
    return lat, lon
