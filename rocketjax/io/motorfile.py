"""Motor files: RASP ``.eng`` thrust curves and plain CSV (time s, thrust N).

**RASP** (the format of thrustcurve.org and RocketPy's motor files): ``;`` comment lines; one
header line ``name diameter_mm length_mm delays propellant_kg total_kg manufacturer``; then data
lines ``time_s thrust_N``. The curve is taken to start at (0 s, 0 N) if its first point is later;
it must end at 0 N (the burnout).

**CSV**: lines ``time_s,thrust_N`` (a header line of non-numbers and ``#`` comments allowed);
the propellant mass is then given separately (the rocket file's ``propellant_mass_kg``).

``read_motor_file`` returns a ``ThrustCurve`` (numpy, no JAX) with the total impulse (exact
integral of the piecewise-linear curve), the burn time (the last point), the average thrust and,
given the propellant mass, the mean specific impulse.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..constants import STANDARD_GRAVITY


class MotorFileError(ValueError):
    """A motor file that cannot be read; the message names the file, the line and why."""


@dataclass(frozen=True)
class ThrustCurve:
    """A thrust curve: ``time`` (s from ignition, from 0), ``thrust`` (N); RASP header fields
    when read from ``.eng`` (``propellant_mass`` and ``total_mass`` kg, ``diameter``/``length``
    m, ``designation``, ``manufacturer``), else None."""

    time: np.ndarray
    thrust: np.ndarray
    source: str
    designation: str | None = None
    manufacturer: str | None = None
    diameter: float | None = None
    length: float | None = None
    propellant_mass: float | None = None
    total_mass: float | None = None

    @property
    def total_impulse(self) -> float:
        """N s (trapezoidal: exact for the piecewise-linear curve)."""
        return float(np.sum(0.5 * (self.thrust[1:] + self.thrust[:-1]) * np.diff(self.time)))

    @property
    def burn_time(self) -> float:
        """s (the last point of the curve)."""
        return float(self.time[-1])

    @property
    def average_thrust(self) -> float:
        """N (total impulse over burn time)."""
        return self.total_impulse / self.burn_time

    def specific_impulse(self, propellant_mass=None) -> float:
        """Mean specific impulse I / (m_p g0), s."""
        mass = self.propellant_mass if propellant_mass is None else propellant_mass
        if mass is None or not mass > 0:
            raise ValueError("specific_impulse needs a propellant mass > 0 kg")
        return self.total_impulse / (mass * STANDARD_GRAVITY)


def _error(path, line, why):
    return MotorFileError(f"{path}, line {line}: {why}")


def _finish(path, rows, **header) -> ThrustCurve:
    if len(rows) < 2:
        raise MotorFileError(f"{path}: {len(rows)} data points; allowed: at least 2")
    data = np.asarray([r[1:] for r in rows], dtype=float)
    time, thrust = data[:, 0], data[:, 1]
    for (line, t, _), previous in zip(rows[1:], time[:-1], strict=True):
        if not t > previous:
            raise _error(path, line, f"time {t:g} s does not increase (previous {previous:g} s)")
    for line, t, f in rows:
        if not (math.isfinite(t) and math.isfinite(f)) or t < 0 or f < 0:
            raise _error(path, line, f"({t:g} s, {f:g} N): allowed: finite, t >= 0, F >= 0")
    if thrust[-1] != 0.0:
        raise _error(path, rows[-1][0], f"the curve ends at {thrust[-1]:g} N; allowed: 0 N")
    if time[0] > 0.0:
        time, thrust = np.concatenate([[0.0], time]), np.concatenate([[0.0], thrust])
    if thrust.max() <= 0:
        raise MotorFileError(f"{path}: the thrust is 0 everywhere")
    return ThrustCurve(time=time, thrust=thrust, source=str(path), **header)


def read_eng(path) -> ThrustCurve:
    """Read a RASP ``.eng`` file."""
    path = Path(path)
    header, rows = None, []
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        fields = line.split()
        if header is None:
            if len(fields) < 7:
                raise _error(
                    path,
                    number,
                    "the header needs 7 fields: name diameter_mm length_mm delays propellant_kg "
                    f"total_kg manufacturer; got {len(fields)}",
                )
            try:
                diameter, length = float(fields[1]) / 1e3, float(fields[2]) / 1e3
                propellant, total = float(fields[4]), float(fields[5])
            except ValueError:
                raise _error(path, number, f"header numbers unreadable: {line!r}") from None
            if not 0 < propellant < total:
                raise _error(
                    path,
                    number,
                    f"propellant mass {propellant:g} kg and total mass {total:g} kg: allowed "
                    "0 < propellant < total",
                )
            header = dict(
                designation=fields[0],
                manufacturer=" ".join(fields[6:]),
                diameter=diameter,
                length=length,
                propellant_mass=propellant,
                total_mass=total,
            )
            continue
        if len(fields) != 2:
            raise _error(path, number, f"expected 'time thrust', got {line!r}")
        try:
            rows.append((number, float(fields[0]), float(fields[1])))
        except ValueError:
            raise _error(path, number, f"numbers unreadable: {line!r}") from None
    if header is None:
        raise MotorFileError(f"{path}: no header line")
    return _finish(path, rows, **header)


def read_csv(path) -> ThrustCurve:
    """Read a CSV thrust curve (time s, thrust N)."""
    path = Path(path)
    rows = []
    for number, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        fields = [f.strip() for f in line.split(",")]
        try:
            values = [float(f) for f in fields]
        except ValueError:
            if not rows:
                continue  # a header line
            raise _error(path, number, f"numbers unreadable: {line!r}") from None
        if len(values) != 2:
            raise _error(path, number, f"expected 'time,thrust', got {line!r}")
        rows.append((number, *values))
    return _finish(path, rows)


def read_motor_file(path) -> ThrustCurve:
    """``.eng`` or ``.csv`` by the file's suffix."""
    suffix = Path(path).suffix.lower()
    if suffix == ".eng":
        return read_eng(path)
    if suffix == ".csv":
        return read_csv(path)
    raise MotorFileError(f"{path}: unknown motor file type {suffix!r}; allowed: .eng, .csv")
