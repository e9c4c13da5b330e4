"""The layout of one logged control step, shared by the database, the CSV export and the stream.

A step is a flat tuple in ``STEP_COLUMNS`` order; ``activities`` is the list of every
neuron's activity in the order of the trial's ``neuron_names``. The CSV export expands it
into one ``a_<neuron>`` column per neuron.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from typing import Any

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
    head = list(STEP_COLUMNS[:ACTIVITIES_INDEX])
    tail = list(STEP_COLUMNS[ACTIVITIES_INDEX + 1 :])
    return head + [f"a_{name}" for name in neuron_names] + tail


def csv_fields(values: Sequence[Any]) -> list[Any]:
    """A database row as CSV fields: activities spread out, nulls empty, booleans 0/1."""
    activities = json.loads(values[ACTIVITIES_INDEX])
    fields = [*values[:ACTIVITIES_INDEX], *activities, *values[ACTIVITIES_INDEX + 1 :]]
    return ["" if v is None else repr(v) if isinstance(v, float) else v for v in fields]
