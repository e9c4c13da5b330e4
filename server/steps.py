"""The layout of one logged control step, shared by the database, the CSV export and the stream.

A step is a flat tuple in ``STEP_COLUMNS`` order; ``activities`` is the list of every
neuron's activity in the order of the trial's ``neuron_names``. The CSV export writes the
layout of ``sim.episode_log`` (the same as ``grasper sim --log``): ``LOG_COLUMN`` names
each stored column there, and the activities become one ``a.<neuron>`` column each.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

from sim import episode_log as log

INPUT_COLUMNS = ("x_g", "y_g", "z_g", "x_o", "y_o", "z_o", "x_t", "y_t", "z_t", "f1", "f2", "f3")
"""The controller's 12 sensory inputs, in the controller's order (forces are the jaw forces)."""
MOTOR_COLUMNS = ("x_c", "y_c", "z_c", "jaw_c")
"""The 4 motor neurons' outputs (metres, radial contraction in mm)."""
SENT_COLUMNS = ("sent_x", "sent_y", "sent_z", "sent_jaw")
"""The command actually sent to the rig, after its safety clipping."""
PRESSURE_COLUMNS = ("p_muscle", "p_jaw1", "p_jaw2", "p_jaw3")
OBJECT_COLUMNS = ("obj_x", "obj_y", "obj_z")
"""True object centre where the rig knows it (simulation); null otherwise."""

STEP_COLUMNS: tuple[str, ...] = (
    "seq",
    "t",
    "phase",
    *INPUT_COLUMNS,
    "activities",
    *MOTOR_COLUMNS,
    *SENT_COLUMNS,
    *PRESSURE_COLUMNS,
    "contraction_mm",
    *OBJECT_COLUMNS,
    "wall_time",
    "overrun",
)
ACTIVITIES_INDEX = STEP_COLUMNS.index("activities")
LOG_COLUMN: dict[str, str] = {
    "seq": "step",
    "t": "t_s",
    "phase": "phase",
    **dict(zip(INPUT_COLUMNS, log.INPUT_COLUMNS, strict=True)),
    **dict(zip(MOTOR_COLUMNS, log.MOTOR_COLUMNS, strict=True)),
    **dict(zip(SENT_COLUMNS, log.SENT_COLUMNS, strict=True)),
    "p_muscle": "p_muscle_psig",
    **dict(zip(PRESSURE_COLUMNS[1:], log.JAW_PRESSURE_COLUMNS, strict=True)),
    "contraction_mm": "contraction_mm",
    **dict(zip(OBJECT_COLUMNS, log.OBJECT_COLUMNS, strict=True)),
    "wall_time": "wall_s",
    "overrun": "overrun",
}
"""Stored column -> its name in the CSV log, e.g. ``f1`` -> ``f1_n``, ``seq`` -> ``step``."""
SEQ_INDEX = STEP_COLUMNS.index("seq")

StepRow = tuple[Any, ...]
"""One step in ``STEP_COLUMNS`` order, ``activities`` as a Python list of floats."""


def to_db(trial_id: int, row: StepRow) -> tuple[Any, ...]:
    values = list(row)
    values[ACTIVITIES_INDEX] = json.dumps(row[ACTIVITIES_INDEX])
    return (trial_id, *values)


def from_db(values: Sequence[Any]) -> dict[str, Any]:
    """A database row (``STEP_COLUMNS`` order, no trial id) as the API's step dict."""
    step = dict(zip(STEP_COLUMNS, values, strict=True))
    step["activities"] = json.loads(step["activities"])
    step["overrun"] = bool(step["overrun"])
    return step


def to_message(row: StepRow) -> dict[str, Any]:
    step = dict(zip(STEP_COLUMNS, row, strict=True))
    step["overrun"] = bool(step["overrun"])
    return step


def csv_header(neuron_names: Sequence[str]) -> list[str]:
    return log.header(neuron_names)


def csv_fields(values: Sequence[Any]) -> list[Any]:
    """A database row (``STEP_COLUMNS`` order) as the CSV log's fields."""
    stored = dict(zip(STEP_COLUMNS, values, strict=True))
    activities = json.loads(stored.pop("activities"))
    return log.format_row({LOG_COLUMN[k]: v for k, v in stored.items()}, activities)
