"""Panel-method tables of a rocket, cached on disk by a hash of the geometry and build settings.

The key of one table is the SHA-256 of a canonical JSON document holding the configuration's
geometry (``rocketjax_panel.Configuration.describe()``, name excluded), the reference area,
length and station, the Mach grid, the panel density and the panel package's version: the same
geometry and settings give the same key whatever the rocket file is called. Entries are
``<cache>/aero/<key>.npz`` in the folder ``$ROCKETJAX_CACHE`` (default ``~/.cache/rocketjax``),
written atomically (a temporary file in the same folder, then ``os.replace``), so an interrupted
build never leaves a partial table behind.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

#: Bump to invalidate every cached table when the key document changes meaning.
CACHE_FORMAT = 1

__all__ = ["cache_folder", "cached_tables", "table_key"]


def cache_folder(cache_dir=None) -> Path:
    """The table cache: ``cache_dir``, else ``$ROCKETJAX_CACHE``, else ``~/.cache/rocketjax``;
    tables live in its ``aero`` subfolder."""
    if cache_dir is None:
        cache_dir = os.environ.get("ROCKETJAX_CACHE") or Path.home() / ".cache" / "rocketjax"
    return Path(cache_dir) / "aero"


def table_key(config, reference_area, reference_length, reference_station, mach, panel_density):
    """Hex SHA-256 key of one table (see the module docstring)."""
    import rocketjax_panel as rp

    geometry = dict(config.describe())
    geometry.pop("name", None)
    document = {
        "cache_format": CACHE_FORMAT,
        "panel_version": rp.__version__,
        "geometry": geometry,
        "reference_area_m2": float(reference_area),
        "reference_length_m": float(reference_length),
        "reference_station_m": float(reference_station),
        "mach": [float(m) for m in np.asarray(mach, float)],
        "panel_density": float(panel_density),
    }
    text = json.dumps(document, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _save_atomic(path: Path, data) -> None:
    import rocketjax_panel as rp

    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.stem, suffix=".tmp.npz")
    os.close(fd)
    try:
        rp.save_table(tmp, data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cached_tables(
    rocket,
    reference_stations,
    *,
    mach=None,
    panel_density=2.0,
    cache_dir=None,
    progress=True,
):
    """One ``AeroTable`` per flight configuration of ``rocket``, from the cache or built with
    the panel method (and then cached).

    **Arguments:** ``rocket``; ``reference_stations`` (m, one per configuration); ``mach``
    (default ``rocketjax_panel.DEFAULT_MACH``); ``panel_density``; ``cache_dir`` (see
    :func:`cache_folder`); ``progress`` (a bar over the configurations, and the panel
    package's bar over the Mach numbers while one builds).

    **Returns:** ``(tables, paths)``: a tuple of ``AeroTable`` and the cache files (str).
    Unsupported geometry raises ``ValueError`` before any panel work.
    """
    import rocketjax_panel as rp

    from ..aero import load_aero_table
    from ..aerogeometry import (
        build_table_data,
        check_panel_support,
        panel_configuration,
        reference_geometry,
    )

    check_panel_support(rocket)
    mach = rp.DEFAULT_MACH if mach is None else np.asarray(mach, float)
    area, length = reference_geometry(rocket)
    folder = cache_folder(cache_dir)
    configurations = range(rocket.num_stages)
    if progress:
        from tqdm import tqdm

        configurations = tqdm(configurations, desc="aero tables", unit="configuration")
    tables, paths = [], []
    for k in configurations:
        station = float(reference_stations[k])
        key = table_key(panel_configuration(rocket, k), area, length, station, mach, panel_density)
        path = folder / f"{key}.npz"
        if not path.is_file():
            data = build_table_data(
                rocket, k, station, mach=mach, panel_density=panel_density, progress=progress
            )
            data.provenance["cache_key"] = key
            _save_atomic(path, data)
        tables.append(load_aero_table(path))
        paths.append(str(path))
    return tuple(tables), tuple(paths)
