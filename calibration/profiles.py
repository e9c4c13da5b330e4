"""Profile drafts from measurements, and the device models built from a stored fit.

A profile is what the server stores: its ``kind`` (``jaw`` or ``muscle``), the raw
``data`` (rows in canonical units), the ``fit`` (only what the model needs: coefficients,
and the valid range of a muscle fit) and the ``statistics`` (fitnlm's table, the model
comparison, the preview of what was read, the plot data).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from calibration.errors import FitError
from calibration.jaw_fit import compare_jaw, fit_jaw, jaw_curves
from calibration.muscle_fit import DEGREE, fit_muscle
from calibration.readings import read_jaw, read_muscle
from devices.calibration import JawCalibration, MuscleCalibration
from devices.errors import ConfigurationError

KINDS = ("jaw", "muscle")
JAW_NAMES = ("c1", "c2", "c3", "c4", "c5", "c6")
MUSCLE_NAMES = tuple(f"c{k}" for k in range(1, DEGREE + 1))


def analyse_jaw(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    readings = read_jaw(rows)
    fit = fit_jaw(readings)
    return {
        "kind": "jaw",
        "model_form": fit.model.form,
        "data": readings.rows(),
        "fit": {
            "model": "eq7",
            "coefficients": dict(zip(JAW_NAMES, map(float, fit.estimates), strict=True)),
        },
        "statistics": {
            **fit.to_dict(),
            "comparison": compare_jaw(readings),
            "preview": readings.preview,
            "plots": jaw_curves(fit, readings),
        },
    }


def analyse_muscle(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    readings = read_muscle(rows)
    fit = fit_muscle(readings)
    try:
        fit.calibration("draft")
    except ConfigurationError as exc:
        raise FitError(f"the fitted polynomial cannot be used as a calibration: {exc}") from None
    estimates = [float(v) for v in fit.statistics.estimates]
    return {
        "kind": "muscle",
        "model_form": "P = c6 dr^6 + c5 dr^5 + c4 dr^4 + c3 dr^3 + c2 dr^2 + c1 dr",
        "data": readings.rows(),
        "fit": {
            "model": "eq9",
            "coefficients": dict(zip(MUSCLE_NAMES, estimates, strict=True)),
            "max_contraction_mm": fit.valid_max_mm,
        },
        "statistics": {**fit.to_dict(), "preview": readings.preview, "plots": fit.curves()},
    }


def analyse(kind: str, rows: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    if kind == "jaw":
        return analyse_jaw(rows)
    if kind == "muscle":
        return analyse_muscle(rows)
    raise ValueError(f"unknown calibration kind {kind!r} (known: {', '.join(KINDS)})")


def jaw_calibration(fit: Mapping[str, Any], profile_id: str) -> JawCalibration:
    c = fit["coefficients"]
    a, b, cc, d, e, f = (float(c[name]) for name in JAW_NAMES)
    return JawCalibration(a, b, cc, d, e, f, profile_id=profile_id)


def muscle_calibration(fit: Mapping[str, Any], profile_id: str) -> MuscleCalibration:
    c = fit["coefficients"]
    highest_first = tuple(float(c[name]) for name in reversed(MUSCLE_NAMES))
    return MuscleCalibration(highest_first, float(fit["max_contraction_mm"]), profile_id=profile_id)
