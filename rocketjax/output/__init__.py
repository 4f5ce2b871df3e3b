"""Range-safety exports (numpy only, no JAX): WGS84 coordinates of points of the ground frame,
ellipse outlines, and CSV / GeoJSON / KML / PNG writers. See ``docs/exports.md``."""

from .export import (
    ellipse_ring_geodetic,
    ellipse_ring_ned,
    ned_to_geodetic,
    plot_impacts,
    write_csv,
    write_geojson,
    write_kml,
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
