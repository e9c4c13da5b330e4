"""Validated calibration data sets: jaw indentation readings and muscle sweep readings.

``read_jaw`` and ``read_muscle`` take rows (from CSV or JSON), map their headers
(``calibration.tables``) and refuse, with a message naming the problem, what cannot be a
calibration of that kind: NaN or negative values, indentations that look like metres under
a millimetre header, duplicated rows, a single pressure, diameters that do not decrease.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from calibration.errors import DataError
from calibration.tables import Table, read_rows

METRES_SUSPECT_MM = 0.01
"""Largest value (mm) under which a millimetre column is taken for metres given by mistake."""
PREVIEW_ROWS = 10


def _non_negative(table: Table, quantity: str) -> None:
    values = table.values[quantity]
    bad = np.flatnonzero(values < 0)
    if bad.size:
        col = table.column(quantity)
        raise DataError(
            f"row {bad[0] + 1}: {col.header} is negative ({values[bad[0]] / col.factor:g});"
            f" {quantity} must be >= 0 ({bad.size} negative value(s))"
        )


def _not_metres(table: Table, quantity: str) -> None:
    col = table.column(quantity)
    values = table.values[quantity]
    if col.unit == "mm" and values.max() > 0 and values.max() < METRES_SUSPECT_MM:
        raise DataError(
            f"{col.header}: every value is under {METRES_SUSPECT_MM} mm (largest"
            f" {values.max():g}); these look like metres: name the column"
            f" {quantity}_m, or convert them to mm"
        )


def _no_duplicates(table: Table) -> None:
    keys = np.column_stack([table.values[c.quantity] for c in table.columns])
    first: dict[tuple[float, ...], int] = {}
    for i, row in enumerate(map(tuple, keys.tolist()), start=1):
        if row in first:
            raise DataError(
                f"rows {first[row]} and {i} are identical ({', '.join(map(str, row))}):"
                " a row was pasted twice (number repeated readings with a repeat column)"
            )
        first[row] = i


def _preview(table: Table) -> dict[str, Any]:
    return {
        "rows": table.rows,
        "columns": [c.describe() for c in table.columns],
        "first_rows": [
            {c.quantity: float(table.values[c.quantity][i]) for c in table.columns}
            for i in range(min(PREVIEW_ROWS, table.rows))
        ],
        "ranges": {
            q: [float(v.min()), float(v.max())] for q, v in table.values.items() if q != "repeat"
        },
        "pressures_psig": sorted({round(float(p), 6) for p in table.values["pressure"]}),
    }


@dataclass(frozen=True, slots=True)
class JawReadings:
    """Load-tester readings: pressure (psig), indentation (mm), force (N) per row."""

    pressure_psig: np.ndarray
    indentation_mm: np.ndarray
    force_n: np.ndarray
    preview: dict[str, Any]

    def rows(self) -> list[dict[str, float]]:
        return [
            {"pressure_psig": float(p), "indentation_mm": float(l_), "force_n": float(f)}
            for p, l_, f in zip(self.pressure_psig, self.indentation_mm, self.force_n, strict=True)
        ]


@dataclass(frozen=True, slots=True)
class MuscleReadings:
    """Sweep readings: pressure (psig) and one diameter reading (mm) per row."""

    pressure_psig: np.ndarray
    diameter_mm: np.ndarray
    preview: dict[str, Any]

    def rows(self) -> list[dict[str, float]]:
        return [
            {"pressure_psig": float(p), "diameter_mm": float(d)}
            for p, d in zip(self.pressure_psig, self.diameter_mm, strict=True)
        ]

    def steps(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(pressure, mean diameter, readings) per pressure step, in increasing pressure."""
        levels = np.unique(self.pressure_psig)
        means = np.array([self.diameter_mm[self.pressure_psig == p].mean() for p in levels])
        counts = np.array([np.count_nonzero(self.pressure_psig == p) for p in levels])
        return levels, means, counts


def read_jaw(rows: Sequence[Mapping[str, Any]]) -> JawReadings:
    table = read_rows(rows, ("pressure", "indentation", "force"))
    for q in ("pressure", "indentation", "force"):
        _non_negative(table, q)
    _not_metres(table, "indentation")
    _no_duplicates(table)
    pressures = np.unique(table.values["pressure"])
    if pressures.size < 3:
        listed = ", ".join(f"{p:g}" for p in pressures)
        raise DataError(
            f"the data hold {pressures.size} pressure(s) ({listed} psig): the jaw model's"
            " pressure dependence needs readings at 3 pressures or more"
        )
    if np.unique(table.values["indentation"]).size < 3:
        raise DataError("the data hold fewer than 3 distinct indentations: F(l) is quadratic")
    v = table.values
    return JawReadings(v["pressure"], v["indentation"], v["force"], _preview(table))


def read_muscle(rows: Sequence[Mapping[str, Any]]) -> MuscleReadings:
    table = read_rows(rows, ("pressure", "diameter"))
    for q in ("pressure", "diameter"):
        _non_negative(table, q)
    _not_metres(table, "diameter")
    readings = MuscleReadings(table.values["pressure"], table.values["diameter"], _preview(table))
    levels, means, _ = readings.steps()
    if levels.size < 2:
        raise DataError(
            f"the sweep holds one pressure ({levels[0]:g} psig): a sweep steps the pressure"
        )
    slope = np.polyfit(levels, means, 1)[0]
    if means[-1] >= means[0] or slope >= 0:
        raise DataError(
            f"the diameters do not decrease: the mean is {means[0]:g} mm at {levels[0]:g} psig"
            f" and {means[-1]:g} mm at {levels[-1]:g} psig (trend {slope:+.3g} mm/psi);"
            " the muscle contracts as the pressure rises (is the diameter column right?)"
        )
    return readings
