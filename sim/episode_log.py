"""The per-step episode log as CSV: one row per control step, every signal by name.

Columns: ``t, phase, phase_name``, the 12 controller inputs (``x_g .. z_t, F1, F2, F3``),
the motor outputs (``x_c, y_c, z_c, jaw_c``), the command actually sent (``sent_x ..
sent_jaw_mm``), jaw pressures ``P1 .. P3`` and ``P_muscle`` (psig),
``contraction_mm``, the object position ``obj_x .. obj_z``, the contact forces
``Fc1 .. Fc3`` and the pressure proxy ``Fp1 .. Fp3`` (N; each empty when unknown), then
every neuron's activity as ``neuron.<name>``. Floats are written with ``repr`` so equal
episodes give byte-identical files.
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Sequence
from pathlib import Path

from sim.episode import StepRecord

INPUT_COLUMNS = ("x_g", "y_g", "z_g", "x_o", "y_o", "z_o", "x_t", "y_t", "z_t", "F1", "F2", "F3")
FIXED_COLUMNS = (
    "t", "phase", "phase_name", *INPUT_COLUMNS,
    "x_c", "y_c", "z_c", "jaw_c", "sent_x", "sent_y", "sent_z", "sent_jaw_mm",
    "P1", "P2", "P3", "P_muscle", "contraction_mm", "obj_x", "obj_y", "obj_z",
    "Fc1", "Fc2", "Fc3", "Fp1", "Fp2", "Fp3",
)  # fmt: skip


def header(neurons: Sequence[str]) -> list[str]:
    return [*FIXED_COLUMNS, *(f"neuron.{n}" for n in neurons)]


def row(step: StepRecord, neurons: Sequence[str]) -> list[object]:
    s = step.sent
    obj: Sequence[object] = step.object_position or ("", "", "")
    contact: Sequence[object] = step.contact_forces or ("", "", "")
    proxy: Sequence[object] = step.proxy_forces or ("", "", "")
    return [
        repr(step.t), step.phase, step.phase_name, *map(repr, step.inputs),
        *map(repr, step.motor), repr(s.x), repr(s.y), repr(s.z), repr(s.radial_contraction_mm),
        *map(repr, step.jaw_pressures), repr(step.muscle_pressure),
        repr(step.radial_contraction_mm),
        *(repr(v) if v != "" else "" for v in (*obj, *contact, *proxy)),
        *(repr(step.activities[n]) for n in neurons),
    ]  # fmt: skip


def write_csv(steps: Iterable[StepRecord], path: str | Path) -> int:
    """Write the log; return the number of rows."""
    steps = list(steps)
    neurons = list(steps[0].activities) if steps else []
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header(neurons))
        for step in steps:
            writer.writerow(row(step, neurons))
    return len(steps)
