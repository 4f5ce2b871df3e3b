"""Provenance of a result, strict JSON and atomic files.

:func:`provenance` builds the ``provenance`` object that every JSON output of the CLI, every
results store (``rocketjax.io.store``) and the ``reproduce`` report carry, with exactly these
keys:

- ``rocketjax_version``; ``git_commit`` (the checkout's ``HEAD``, with ``+dirty`` when the tree
  has uncommitted changes; ``None`` for an installed package outside a git checkout);
- ``python``, ``jax``, ``jaxlib``, ``diffrax``, ``equinox``, ``numpy``: versions;
- ``solver``: name, ``rtol``, ``atol``, ``max_steps`` (per phase), ``fixed_step_s``, ``frame``
  (the state formulation), ``pcoeff``/``icoeff`` (the step-size controller's coefficients),
  ``coast_solver`` (the method of the motor-off phases; ``None``: ``name``);
- ``block_size`` (draws integrated together with one step size), ``devices`` (``count`` and
  ``kind``, e.g. ``cpu``);
- ``seed``, ``draws``;
- ``rocket_sha256``: SHA-256 of the rocket file's bytes (or of the definition's canonical
  text for a built-in rocket);
- ``aero_tables``: one entry per table file, ``{"file", "sha256", "provenance"}`` (the table's
  own provenance: generator, geometry, panel density, ...);
- ``wall_time_s`` (s); ``timestamp`` (UTC, ISO 8601).

A value that does not apply to a command (e.g. ``draws`` of ``fly``) is ``None``.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import math
import os
import platform
import subprocess
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import numpy as np

#: The keys of every ``provenance`` object, in order.
KEYS = (
    "rocketjax_version",
    "git_commit",
    "python",
    "jax",
    "jaxlib",
    "diffrax",
    "equinox",
    "numpy",
    "solver",
    "block_size",
    "devices",
    "seed",
    "draws",
    "rocket_sha256",
    "aero_tables",
    "wall_time_s",
    "timestamp",
)


def _version(name: str):
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


@lru_cache(maxsize=1)
def git_commit():
    """``HEAD`` of the git checkout holding this package (``+dirty`` with uncommitted changes),
    or ``None`` (no checkout, or no git)."""
    folder = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(folder), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
        if head.returncode:
            return None
        status = subprocess.run(
            ["git", "-C", str(folder), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if status.stdout.strip() else "")


@lru_cache(maxsize=1)
def versions() -> dict:
    """Versions of rocketjax, Python and the numerical stack."""
    return {
        "rocketjax_version": _version("rocketjax"),
        "git_commit": git_commit(),
        "python": platform.python_version(),
        **{name: _version(name) for name in ("jax", "jaxlib", "diffrax", "equinox", "numpy")},
    }


def sha256_file(path) -> str:
    """Hex SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()


def aero_table_entries(paths) -> list[dict]:
    """``[{"file", "sha256", "provenance"}]`` of aerodynamic table files (``.npz``)."""
    from ..aero import table_provenance

    entries = []
    for path in paths:
        path = Path(os.fspath(path))
        entries.append(
            {
                "file": path.name,
                "sha256": sha256_file(path),
                "provenance": table_provenance(path),
            }
        )
    return entries


def solver_entry(solver) -> dict | None:
    """JSON form of a ``SolverOptions``."""
    if solver is None:
        return None
    return {
        "name": solver.solver,
        "rtol": solver.rtol,
        "atol": solver.atol,
        "max_steps": solver.max_steps,
        "fixed_step_s": solver.fixed_step,
        "frame": solver.frame,
        "pcoeff": solver.pcoeff,
        "icoeff": solver.icoeff,
        "coast_solver": solver.coast_solver,
    }


def devices_entry(count: int | None = None) -> dict:
    """``{"count", "kind"}`` of the devices used (default: all local devices)."""
    import jax

    devices = jax.local_devices()
    kinds = sorted({d.platform for d in devices})
    return {"count": len(devices) if count is None else count, "kind": ",".join(kinds)}


def provenance(
    *,
    solver=None,
    block_size=None,
    devices=None,
    seed=None,
    draws=None,
    rocket_sha256=None,
    aero_tables=(),
    wall_time_s=None,
) -> dict:
    """The ``provenance`` object (module docstring): ``solver`` a ``SolverOptions`` (or an
    already-JSON dict), ``devices`` a device count (``None``: all local devices),
    ``aero_tables`` table file paths (or already-built entries), ``wall_time_s`` in s."""
    tables = [t if isinstance(t, dict) else aero_table_entries([t])[0] for t in aero_tables]
    out = {
        **versions(),
        "solver": solver if isinstance(solver, dict) or solver is None else solver_entry(solver),
        "block_size": block_size,
        "devices": devices_entry(devices),
        "seed": seed,
        "draws": draws,
        "rocket_sha256": rocket_sha256,
        "aero_tables": tables,
        "wall_time_s": wall_time_s,
        "timestamp": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
    assert tuple(out) == KEYS
    return out


# --- strict JSON and atomic files ----------------------------------------------------------------
def json_safe(value):
    """``value`` as strict-JSON-ready Python: non-finite floats become ``None``, numpy scalars and
    arrays become Python numbers and lists, ``-0.0`` becomes ``0.0``, paths become strings."""
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, float | np.floating):
        return float(value) + 0.0 if math.isfinite(value) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return value


def dumps(obj, indent=None) -> str:
    """Strict JSON text of ``obj`` (``allow_nan=False`` after :func:`json_safe`)."""
    return json.dumps(json_safe(obj), allow_nan=False, indent=indent)


def write_text(path, text: str) -> str:
    """Write ``text`` atomically (temporary file in the same folder, then rename)."""
    from ..output.export import atomic_write

    return atomic_write(path, lambda f: f.write(text))


def write_json(path, obj, indent=1) -> str:
    """Write ``obj`` as strict JSON, atomically."""
    return write_text(path, dumps(obj, indent=indent) + "\n")


def savefig(fig, path, **kwargs) -> str:
    """``fig.savefig`` atomically (PNG unless ``format`` is given)."""
    from ..output.export import atomic_write

    kwargs.setdefault("format", "png")
    return atomic_write(path, lambda f: fig.savefig(f, **kwargs), binary=True)
