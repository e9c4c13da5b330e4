"""The per-step log layout, one for ``grasper sim --log`` and the server's ``steps.csv``.

One row per control step; every column name carries its unit (``_m`` metres, ``_n``
newtons, ``_psig`` gauge psi, ``_mm`` millimetres, ``_s`` seconds):

- ``step`` (0, 1, ...), ``t_s``, ``phase`` (1..9), ``phase_roman`` (I..IX), ``phase_name``;
- the 12 controller inputs ``x_g_m .. z_g_m`` (grasper), ``x_o_m .. z_o_m`` (object),
  ``x_t_m .. z_t_m`` (target), ``f1_n, f2_n, f3_n`` (jaw forces);
- the motor outputs ``x_c_m, y_c_m, z_c_m, jaw_c_mm`` and the command actually sent
  after the rig's clipping ``sent_x_m .. sent_jaw_mm``;
- ``p_jaw1_psig .. p_jaw3_psig, p_muscle_psig``, ``contraction_mm`` (measured radial
  contraction), ``obj_x_m .. obj_z_m`` (true object centre; empty when the rig does not
  know it);
- ``fc1_n .. fc3_n`` (simulated contact force) and ``fp1_n .. fp3_n`` (the hardware's
  pressure proxy), whichever the rig reports beside the force the controller read (the
  server's trial log stores neither: empty in ``steps.csv``);
- ``wall_s`` (wall-clock seconds since the trial started) and ``overrun`` (1 when a paced
  step started late): the server records them; ``grasper sim --log`` leaves them empty so
  that the same task and seed give a byte-identical file;
- ``a.<neuron>``: every neuron's activity, in the controller's order.

Floats are written with ``repr`` (exact round trip).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path

from sim.episode import StepRecord
from sim.phases import phase_name, roman

INPUT_COLUMNS = (
    "x_g_m", "y_g_m", "z_g_m", "x_o_m", "y_o_m", "z_o_m", "x_t_m", "y_t_m", "z_t_m",
    "f1_n", "f2_n", "f3_n",
)  # fmt: skip
MOTOR_COLUMNS = ("x_c_m", "y_c_m", "z_c_m", "jaw_c_mm")
SENT_COLUMNS = ("sent_x_m", "sent_y_m", "sent_z_m", "sent_jaw_mm")
JAW_PRESSURE_COLUMNS = ("p_jaw1_psig", "p_jaw2_psig", "p_jaw3_psig")
OBJECT_COLUMNS = ("obj_x_m", "obj_y_m", "obj_z_m")
SENSING_COLUMNS = ("fc1_n", "fc2_n", "fc3_n", "fp1_n", "fp2_n", "fp3_n")
"""Contact force and pressure proxy per jaw; optional in a row's values (empty if absent)."""
FIXED_COLUMNS: tuple[str, ...] = (
    "step", "t_s", "phase", "phase_roman", "phase_name", *INPUT_COLUMNS, *MOTOR_COLUMNS,
    *SENT_COLUMNS, *JAW_PRESSURE_COLUMNS, "p_muscle_psig", "contraction_mm",
    *OBJECT_COLUMNS, *SENSING_COLUMNS, "wall_s", "overrun",
)  # fmt: skip
DERIVED_COLUMNS = ("phase_roman", "phase_name")
"""Columns computed from ``phase``: not part of a row's values."""
VALUE_COLUMNS = tuple(c for c in FIXED_COLUMNS if c not in DERIVED_COLUMNS)
_MEASURED = FIXED_COLUMNS[FIXED_COLUMNS.index("phase_name") + 1 :]
ACTIVITY_PREFIX = "a."


def header(neurons: Sequence[str]) -> list[str]:
    return [*FIXED_COLUMNS, *(f"{ACTIVITY_PREFIX}{n}" for n in neurons)]


def _text(value: object) -> object:
    if value is None:
        return ""
    if isinstance(value, bool):
        return int(value)
    return repr(value) if isinstance(value, float) else value


def format_row(values: Mapping[str, object], activities: Sequence[float]) -> list[object]:
    """One CSV row from ``values`` keyed by ``VALUE_COLUMNS`` (None for an empty field)."""
    phase = values["phase"]
    if not isinstance(phase, int):
        raise TypeError(f"phase must be an int, got {phase!r}")
    return [
        _text(values["step"]), _text(values["t_s"]), phase, roman(phase), phase_name(phase),
        *(_text(values.get(c) if c in SENSING_COLUMNS else values[c]) for c in _MEASURED),
        *(repr(float(a)) for a in activities),
    ]  # fmt: skip


def record_values(index: int, step: StepRecord) -> dict[str, object]:
    """A ``StepRecord`` keyed by ``VALUE_COLUMNS`` (no wall time or overrun: unpaced)."""
    s = step.sent
    obj = step.object_position or (None, None, None)
    contact = step.contact_forces or (None, None, None)
    proxy = step.proxy_forces or (None, None, None)
    values: list[object] = [
        index, step.t, step.phase, *step.inputs, *step.motor,
        s.x, s.y, s.z, s.radial_contraction_mm, *step.jaw_pressures, step.muscle_pressure,
        step.radial_contraction_mm, *obj, *contact, *proxy, None, None,
    ]  # fmt: skip
    return dict(zip(VALUE_COLUMNS, values, strict=True))


def write_csv(steps: Iterable[StepRecord], path: str | Path) -> int:
    """Write the log; return the number of rows."""
    steps = list(steps)
    neurons = list(steps[0].activities) if steps else []
    with open(path, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header(neurons))
        for i, step in enumerate(steps):
            activities = [step.activities[n] for n in neurons]
            writer.writerow(format_row(record_values(i, step), activities))
    return len(steps)
