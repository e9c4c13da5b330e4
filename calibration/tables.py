"""Reading calibration tables: CSV text or JSON rows, headers mapped to quantities and units.

A header names a quantity and its unit: ``pressure_psig``, ``Pressure (kPa)``,
``indentation_m``, ``force [N]``, ``diameter_mm``. Values are converted to the canonical
units of the models (psig, mm, N). A header whose quantity or unit is unknown, or that
gives no unit, is refused: guessing a unit would silently scale a calibration.
"""

from __future__ import annotations

import csv
import io
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from calibration.errors import DataError, UnmappedColumn

QUANTITIES: dict[str, tuple[str, ...]] = {
    "pressure": ("pressure", "p", "pressure_gauge"),
    "indentation": ("indentation", "depth", "displacement", "l", "indent"),
    "force": ("force", "load", "f"),
    "diameter": ("diameter", "d", "dia"),
    "repeat": ("repeat", "rep", "trial", "run"),
}
CANONICAL_UNIT = {
    "pressure": "psig",
    "indentation": "mm",
    "force": "N",
    "diameter": "mm",
    "repeat": "",
}
_LENGTH = {"mm": 1.0, "m": 1000.0, "cm": 10.0, "um": 1e-3, "in": 25.4}
UNITS: dict[str, dict[str, float]] = {
    "pressure": {
        "psig": 1.0,
        "psi": 1.0,
        "kpa": 0.1450377377,
        "pa": 1.450377377e-4,
        "bar": 14.50377377,
        "mbar": 0.01450377377,
    },
    "indentation": _LENGTH,
    "diameter": _LENGTH,
    "force": {"n": 1.0, "mn": 1e-3, "kn": 1e3, "lbf": 4.448221615, "gf": 9.80665e-3},
    "repeat": {"": 1.0},
}
_ALIAS = {alias: q for q, aliases in QUANTITIES.items() for alias in aliases}


@dataclass(frozen=True, slots=True)
class Column:
    """How one header was read: its quantity, its unit and the factor to canonical units."""

    header: str
    quantity: str
    unit: str
    factor: float

    def describe(self) -> dict[str, Any]:
        return {
            "header": self.header,
            "quantity": self.quantity,
            "unit": self.unit,
            "canonical_unit": CANONICAL_UNIT[self.quantity],
            "factor": self.factor,
        }


def map_header(header: str) -> Column:
    """The quantity and unit a header names; ``UnmappedColumn`` if either is unknown."""
    words = [w for w in re.split(r"[^a-z0-9]+", header.strip().lower()) if w]
    if not words:
        raise UnmappedColumn("an empty column header (headers name a quantity and a unit)")
    for cut in range(len(words), 0, -1):
        quantity = _ALIAS.get("_".join(words[:cut]))
        if quantity is None:
            continue
        unit = "".join(words[cut:])
        units = UNITS[quantity]
        if unit in units:
            return Column(header, quantity, unit, units[unit])
        known = ", ".join(u for u in units if u) or "none"
        if not unit:
            raise UnmappedColumn(
                f"column {header!r} gives no unit for {quantity}: name it like"
                f" {quantity}_{CANONICAL_UNIT[quantity].lower()} (known units: {known})"
            )
        raise UnmappedColumn(
            f"column {header!r}: unknown unit {unit!r} for {quantity} (known units: {known})"
        )
    raise UnmappedColumn(
        f"column {header!r} names no known quantity"
        f" (known: {', '.join(f'{q}_<unit>' for q in QUANTITIES)})"
    )


@dataclass(frozen=True, slots=True)
class Table:
    """Columns in canonical units, one array per quantity, rows in the file's order."""

    columns: tuple[Column, ...]
    values: Mapping[str, np.ndarray]

    @property
    def rows(self) -> int:
        return len(next(iter(self.values.values()))) if self.values else 0

    def column(self, quantity: str) -> Column:
        return next(c for c in self.columns if c.quantity == quantity)


def _number(raw: Any, header: str, row: int) -> float:
    if isinstance(raw, bool):
        raise DataError(f"row {row}: {header} is not a number ({raw!r})")
    try:
        value = float(raw)
    except (TypeError, ValueError):
        raise DataError(f"row {row}: {header} is not a number ({raw!r})") from None
    if not math.isfinite(value):
        raise DataError(f"row {row}: {header} is {raw!r}, not a finite number")
    return value


def read_rows(rows: Sequence[Mapping[str, Any]], required: Iterable[str]) -> Table:
    """Map the headers of ``rows`` and convert every value; rows are numbered from 1."""
    if not rows:
        raise DataError("the data have no rows")
    headers = list(rows[0].keys())
    columns = [map_header(h) for h in headers]
    seen: dict[str, str] = {}
    for col in columns:
        if col.quantity in seen:
            raise DataError(
                f"columns {seen[col.quantity]!r} and {col.header!r} both give {col.quantity}"
            )
        seen[col.quantity] = col.header
    missing = [q for q in required if q not in seen]
    if missing:
        raise DataError(
            f"missing column(s) {', '.join(missing)} (read: {', '.join(headers) or 'none'})"
        )
    values: dict[str, list[float]] = {c.quantity: [] for c in columns}
    for i, record in enumerate(rows, start=1):
        if set(record.keys()) != set(headers):
            raise DataError(f"row {i} has columns {sorted(record)}, expected {headers}")
        for col in columns:
            values[col.quantity].append(_number(record[col.header], col.header, i) * col.factor)
    return Table(tuple(columns), {q: np.asarray(v, dtype=float) for q, v in values.items()})


def parse_csv(text: str) -> list[dict[str, Any]]:
    """Rows of a CSV text with a header line; blank lines are skipped."""
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise DataError("the file is empty")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header, *body = list(reader)
    if not body:
        raise DataError(f"the file has a header ({', '.join(header)}) but no data rows")
    rows = []
    for i, cells in enumerate(body, start=1):
        if len(cells) != len(header):
            raise DataError(f"row {i} has {len(cells)} values, the header has {len(header)}")
        rows.append(dict(zip(header, cells, strict=True)))
    return rows


def parse_json_rows(payload: Any) -> list[dict[str, Any]]:
    """JSON rows: a list of objects, or ``{"rows": [...]}``."""
    if isinstance(payload, Mapping) and "rows" in payload:
        payload = payload["rows"]
    if not isinstance(payload, list) or not all(isinstance(r, Mapping) for r in payload):
        raise DataError('JSON data must be a list of row objects (or {"rows": [...]})')
    if not payload:
        raise DataError("the data have no rows")
    return [dict(r) for r in payload]
