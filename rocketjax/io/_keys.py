"""Checked reading of one TOML table: every key typed and range-checked, unknown keys refused.

Every problem raises one :class:`RocketFileError` naming the file, the key path (e.g.
``stage[1].motor.thrust_n``), the value and what is allowed.
"""

from __future__ import annotations

import math
from pathlib import Path

__all__ = ["RocketFileError", "Table"]


class RocketFileError(ValueError):
    """A rocket (or uncertainty) file is invalid; the message names the file, the key path, its
    value and the allowed range."""


def _fmt(value) -> str:
    return repr(value)


class Table:
    """A TOML table being read at key path ``path`` of ``file``.

    Call the typed getters for every allowed key, then :meth:`done` (which refuses the keys not
    asked for)."""

    def __init__(self, data, path: str, file: Path | str):
        self.file = str(file)
        self.path = path
        if not isinstance(data, dict):
            raise self.error_at(path, data, "is not a table", "a TOML table")
        self.data = data
        self.seen: set[str] = set()

    # --- errors ---------------------------------------------------------------------------
    def key(self, name: str) -> str:
        return f"{self.path}.{name}" if self.path else name

    def error_at(self, key: str, value, problem: str, allowed: str) -> RocketFileError:
        return RocketFileError(
            f"{self.file}: {key} = {_fmt(value)} {problem} (allowed: {allowed})"
        )

    def out_of_range(self, key: str, value, allowed: str) -> RocketFileError:
        return RocketFileError(
            f"{self.file}: {key} = {_fmt(value)} is outside the allowed range {allowed}"
        )

    def error(self, name: str, problem: str, allowed: str) -> RocketFileError:
        return self.error_at(self.key(name), self.data.get(name), problem, allowed)

    def missing(self, name: str, allowed: str) -> RocketFileError:
        return RocketFileError(f"{self.file}: {self.key(name)} is missing (required: {allowed})")

    # --- getters --------------------------------------------------------------------------
    def has(self, name: str) -> bool:
        return name in self.data

    def _get(self, name, default, required, allowed):
        self.seen.add(name)
        if name in self.data:
            return self.data[name], True
        if required:
            raise self.missing(name, allowed)
        return default, False

    def number(
        self,
        name: str,
        default=None,
        *,
        low: float = -math.inf,
        high: float = math.inf,
        low_open: bool = False,
        high_open: bool = False,
        unit: str = "",
        required: bool | None = None,
    ) -> float:
        """A float (TOML integers accepted) in the range; ``required`` defaults to
        ``default is None``."""
        required = default is None if required is None else required
        allowed = _range(low, high, low_open, high_open, unit)
        value, present = self._get(name, default, required, f"a number in {allowed}")
        if not present:
            return value
        return self._check_number(self.key(name), value, low, high, low_open, high_open, allowed)

    def _check_number(self, key, value, low, high, low_open, high_open, allowed):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error_at(key, value, "is not a number", f"a number in {allowed}")
        v = float(value)
        bad_low = v <= low if low_open else v < low
        bad_high = v >= high if high_open else v > high
        if not math.isfinite(v) or bad_low or bad_high:
            raise self.out_of_range(key, value, allowed)
        return v

    def numbers(
        self,
        name: str,
        default=None,
        *,
        length=None,
        low: float = -math.inf,
        high: float = math.inf,
        low_open: bool = False,
        high_open: bool = False,
        unit: str = "",
        required: bool | None = None,
    ) -> list[float]:
        """A list of floats, each in the range; ``length`` an int or a tuple of allowed ints."""
        required = default is None if required is None else required
        allowed = _range(low, high, low_open, high_open, unit)
        lengths = (length,) if isinstance(length, int) else length
        shape = "a list" if lengths is None else f"a list of {' or '.join(map(str, lengths))}"
        value, present = self._get(name, default, required, f"{shape} numbers in {allowed}")
        if not present:
            return value
        if not isinstance(value, list):
            raise self.error(name, "is not a list", f"{shape} numbers in {allowed}")
        if lengths is not None and len(value) not in lengths:
            raise self.error(name, f"has {len(value)} entries", f"{shape} numbers")
        return [
            self._check_number(
                f"{self.key(name)}[{i}]", v, low, high, low_open, high_open, allowed
            )
            for i, v in enumerate(value)
        ]

    def integer(self, name: str, default=None, *, low=-math.inf, high=math.inf) -> int:
        allowed = f"an integer in [{low}, {high}]"
        value, present = self._get(name, default, default is None, allowed)
        if not present:
            return value
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, "is not an integer", allowed)
        if not low <= value <= high:
            raise self.out_of_range(self.key(name), value, f"[{low}, {high}]")
        return value

    def string(self, name: str, default=None, *, choices=None) -> str:
        allowed = "a string" if choices is None else " | ".join(repr(c) for c in choices)
        value, present = self._get(name, default, default is None, allowed)
        if not present:
            return value
        if not isinstance(value, str):
            raise self.error(name, "is not a string", allowed)
        if choices is not None and value not in choices:
            raise self.error(name, "is not one of the allowed values", allowed)
        return value

    def boolean(self, name: str, default=None) -> bool:
        value, present = self._get(name, default, default is None, "true or false")
        if present and not isinstance(value, bool):
            raise self.error(name, "is not a boolean", "true or false")
        return value

    def strings(self, name: str, default=None) -> list[str]:
        value, present = self._get(name, default, default is None, "a list of strings")
        if not present:
            return value
        if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
            raise self.error(name, "is not a list of strings", "a list of strings")
        return value

    def table(self, name: str, *, required: bool = True) -> Table | None:
        value, present = self._get(name, None, required, "a table")
        if not present:
            return None
        return Table(value, self.key(name), self.file)

    def tables(self, name: str, *, required: bool = True, min_count: int = 0) -> list[Table]:
        """An array of tables (``[[name]]``); entries are keyed ``name[i]``."""
        allowed = f"an array of tables ([[{name}]]), at least {min_count}"
        value, present = self._get(name, [], required, allowed)
        if not present:
            return []
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.error(name, "is not an array of tables", allowed)
        if len(value) < min_count:
            raise self.error(name, f"has {len(value)} entries", allowed)
        prefix = f"{self.path}." if self.path else ""
        return [Table(v, f"{prefix}{name}[{i}]", self.file) for i, v in enumerate(value)]

    def done(self) -> None:
        """Refuse every key that no getter asked for."""
        unknown = sorted(set(self.data) - self.seen)
        if unknown:
            name = unknown[0]
            known = ", ".join(sorted(self.seen)) or "none"
            raise self.error(name, "is an unknown key", f"the keys {known}")


def _range(low, high, low_open, high_open, unit) -> str:
    lo, hi = ("(" if low_open else "["), (")" if high_open else "]")
    unit_text = f" {unit}" if unit else ""
    return f"{lo}{_num(low)}, {_num(high)}{hi}{unit_text}"


def _num(x) -> str:
    if x == math.inf:
        return "inf"
    if x == -math.inf:
        return "-inf"
    return f"{x:g}"
