"""Calibration data generated from known models, as a lab's instruments would record them."""

from __future__ import annotations

import numpy as np

from devices.calibration import JawCalibration, MuscleCalibration

PAPER_JAW_PRESSURES = (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0, 1.5, 1.8, 2.5)
DEFLATED_DIAMETER_MM = 93.0


def jaw_rows(
    jaw: JawCalibration | None = None, *, noise_n: float = 0.05, seed: int = 1, repeats: int = 3
) -> list[dict[str, float]]:
    """The paper's load-tester protocol: its pressures, 0..5 mm in 0.5 mm steps, repeats."""
    jaw = jaw or JawCalibration()
    rng = np.random.default_rng(seed)
    return [
        {
            "pressure_psig": p,
            "indentation_mm": float(depth),
            "force_n": max(jaw.force(p, float(depth)) + float(rng.normal(0, noise_n)), 0.0),
            "repeat": rep,
        }
        for p in PAPER_JAW_PRESSURES
        for rep in range(repeats)
        for depth in np.linspace(0.0, 5.0, 11)
    ]


def jaw_csv(rows: list[dict[str, float]]) -> str:
    lines = ["pressure_psig,indentation_mm,force_n,repeat"]
    lines += [
        f"{r['pressure_psig']},{r['indentation_mm']},{r['force_n']:.5f},{int(r['repeat'])}"
        for r in rows
    ]
    return "\n".join(lines) + "\n"


def muscle_rows(
    muscle: MuscleCalibration | None = None,
    *,
    top_psig: float = 9.5,
    noise_mm: float = 0.0,
    seed: int = 2,
    readings: int = 3,
) -> list[dict[str, float]]:
    """A sweep in 0.5 psig steps: diameters shrink by twice the contraction at each step."""
    muscle = muscle or MuscleCalibration()
    rng = np.random.default_rng(seed)
    return [
        {
            "pressure_psig": float(p),
            "diameter_mm": DEFLATED_DIAMETER_MM
            - 2 * muscle.contraction_for(float(p))
            + float(rng.normal(0, noise_mm)),
        }
        for p in np.arange(0.0, top_psig + 1e-9, 0.5)
        for _ in range(readings)
    ]


def muscle_csv(rows: list[dict[str, float]]) -> str:
    lines = ["pressure_psig,diameter_mm"]
    lines += [f"{r['pressure_psig']},{r['diameter_mm']:.4f}" for r in rows]
    return "\n".join(lines) + "\n"
