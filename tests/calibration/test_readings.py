"""Reading calibration data: header and unit mapping, preview, and every bad input refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from calibration.errors import DataError, UnmappedColumn
from calibration.readings import read_jaw, read_muscle
from calibration.tables import map_header, parse_csv, parse_json_rows
from tests.calibration.synthetic import jaw_csv, jaw_rows, muscle_rows


def test_csv_with_the_canonical_header_reads_back() -> None:
    rows = jaw_rows(repeats=1)
    readings = read_jaw(parse_csv(jaw_csv(rows)))
    assert len(readings.force_n) == len(rows)
    assert readings.preview["pressures_psig"][:3] == [0.0, 0.1, 0.2]
    assert readings.preview["ranges"]["indentation"] == [0.0, 5.0]
    assert [c["quantity"] for c in readings.preview["columns"]] == [
        "pressure",
        "indentation",
        "force",
        "repeat",
    ]


@pytest.mark.parametrize(
    ("header", "quantity", "factor"),
    [
        ("pressure_kpa", "pressure", 0.1450377377),
        ("Pressure (kPa)", "pressure", 0.1450377377),
        ("pressure [psi]", "pressure", 1.0),
        ("indentation_m", "indentation", 1000.0),
        ("Depth (mm)", "indentation", 1.0),
        ("force_lbf", "force", 4.448221615),
        ("Load [N]", "force", 1.0),
        ("diameter_cm", "diameter", 10.0),
        ("repeat", "repeat", 1.0),
    ],
)
def test_header_spellings_and_units_map(header: str, quantity: str, factor: float) -> None:
    col = map_header(header)
    assert (col.quantity, col.factor) == (quantity, factor)


def test_converted_units_give_the_same_readings() -> None:
    rows = jaw_rows(repeats=1)
    converted = [
        {
            "pressure_kpa": r["pressure_psig"] / 0.1450377377,
            "indentation_m": r["indentation_mm"] / 1000,
            "force_n": r["force_n"],
        }
        for r in rows
    ]
    a, b = read_jaw(rows), read_jaw(parse_json_rows({"rows": converted}))
    np.testing.assert_allclose(b.pressure_psig, a.pressure_psig, atol=1e-9)
    np.testing.assert_allclose(b.indentation_mm, a.indentation_mm, atol=1e-9)


@pytest.mark.parametrize(
    ("header", "message"),
    [
        ("pressure", "gives no unit for pressure"),
        ("pressure_atm", "unknown unit 'atm' for pressure"),
        ("temperature_c", "names no known quantity"),
    ],
)
def test_headers_that_cannot_be_mapped_are_refused(header: str, message: str) -> None:
    with pytest.raises(UnmappedColumn, match=message):
        map_header(header)


def _jaw(**change: object) -> list[dict[str, object]]:
    """The paper's protocol with row 5 changed."""
    rows: list[dict[str, object]] = [dict(r) for r in jaw_rows(repeats=1)]
    rows[4].update(change)
    return rows


@pytest.mark.parametrize(
    ("rows", "message"),
    [
        ([], "no rows"),
        (_jaw(force_n=math.nan), "row 5: force_n is 'nan'|row 5: force_n is nan"),
        (_jaw(force_n="abc"), "row 5: force_n is not a number"),
        (_jaw(force_n=-0.4), "row 5: force_n is negative"),
        (_jaw(pressure_psig=-1.0), "row 5: pressure_psig is negative"),
        (
            [{**r, "pressure_psig": 1.0} for r in jaw_rows(repeats=1)[:11]],
            r"1 pressure\(s\) \(1 psig\)",
        ),
        (
            [{**r, "indentation_mm": r["indentation_mm"] / 1000} for r in jaw_rows(repeats=1)],
            "these look like metres",
        ),
        (jaw_rows(repeats=1)[:12] + jaw_rows(repeats=1)[3:4], "rows 4 and 13 are identical"),
        ([{k: v for k, v in r.items() if k != "force_n"} for r in jaw_rows(repeats=1)], "missing"),
    ],
    ids=[
        "empty",
        "nan",
        "text",
        "negative_force",
        "negative_pressure",
        "one_pressure",
        "metres",
        "duplicate",
        "missing_column",
    ],
)
def test_bad_jaw_data_are_refused_naming_the_problem(
    rows: list[dict[str, object]], message: str
) -> None:
    with pytest.raises(DataError, match=message):
        read_jaw(rows)


def test_repeats_may_repeat_values() -> None:
    rows = jaw_rows(repeats=2, noise_n=0.0)
    assert len(read_jaw(rows).force_n) == len(rows)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "the file is empty"),
        ("\n\n", "the file is empty"),
        ("pressure_psig,indentation_mm,force_n\n", "no data rows"),
        ("pressure_psig,indentation_mm,force_n\n1,2\n", "row 1 has 2 values"),
    ],
)
def test_bad_csv_files_are_refused(text: str, message: str) -> None:
    with pytest.raises(DataError, match=message):
        parse_csv(text)


def test_json_must_be_rows() -> None:
    with pytest.raises(DataError, match="list of row objects"):
        parse_json_rows({"pressure_psig": [1, 2]})


def test_a_sweep_whose_diameters_do_not_decrease_is_refused() -> None:
    rows = [{**r, "diameter_mm": 200 - r["diameter_mm"]} for r in muscle_rows()]
    with pytest.raises(DataError, match="the diameters do not decrease"):
        read_muscle(rows)


def test_a_sweep_at_one_pressure_is_refused() -> None:
    with pytest.raises(DataError, match="one pressure"):
        read_muscle([{"pressure_psig": 2.0, "diameter_mm": 90.0}] * 3)


def test_a_sweep_may_repeat_readings() -> None:
    readings = read_muscle(muscle_rows(readings=3))
    levels, _, counts = readings.steps()
    assert counts.tolist() == [3] * len(levels)
