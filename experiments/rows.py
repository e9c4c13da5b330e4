"""The rows of the experiments' tables as Python sees them, and a worker record as a row.

``ExperimentRow`` is one experiment with its counts; ``episode_row`` flattens a worker's
record (``sim.sweep.run_seed_episode``) into the episode table's columns, which
``EPISODE_COLUMNS`` lists in their stored order (the exports use it).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from experiments.config import ExperimentConfig

FINAL_STATUSES = frozenset({"finished", "aborted", "failed", "interrupted"})
EPISODE_COLUMNS = (
    "idx, seed, outcome, failure_cause, reason, attempts, sim_time_s, wall_time_s,"
    " max_jaw_force_n, peak_f1, peak_f2, peak_f3, shape, size_x, size_y, size_z, mass_kg,"
    " friction, obj_x, obj_y, obj_z, target_x, target_y, target_z, final_x, final_y, final_z,"
    " calibration, crushed, deformation_mm, grasp_attempts, crush_force_n, yield_force_n,"
    " task, finished_at"
)


def now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@dataclass(frozen=True, slots=True)
class ExperimentRow:
    id: int
    status: str
    reason: str | None
    created_at: str
    finished_at: str | None
    config: ExperimentConfig
    provenance: dict[str, Any]
    engine: str
    workers: int
    address: str | None
    done: int
    successes: int
    crushed: int
    retried: int
    runner_pid: int | None

    def to_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "status": self.status,
            "reason": self.reason,
            "created_at": self.created_at,
            "finished_at": self.finished_at,
            "config": self.config.to_dict(),
            "provenance": self.provenance,
            "engine": self.engine,
            "workers": self.workers,
            "address": self.address,
            "episodes_done": self.done,
            "successes": self.successes,
            "success_rate": self.successes / self.done if self.done else None,
            "crushed": self.crushed,
            "crushed_rate": self.crushed / self.done if self.done else None,
            "retried": self.retried,
        }


def episode_row(experiment_id: int, idx: int, record: dict[str, Any]) -> dict[str, Any]:
    """The episode table's row of a worker's record (``sim.sweep.run_seed_episode``)."""
    task = record["task"]
    obj = task["object"]
    final = record.get("final_object_position") or (None, None, None)
    peaks = record.get("peak_forces_n") or (None, None, None)
    cal = record.get("calibration")
    return {
        "experiment_id": experiment_id,
        "idx": idx,
        "seed": record["seed"],
        "outcome": record["outcome"],
        "failure_cause": record.get("failure_cause"),
        "reason": record.get("reason"),
        "attempts": record.get("attempts", 1),
        "sim_time_s": record.get("sim_time_s"),
        "wall_time_s": record.get("wall_time_s"),
        "max_jaw_force_n": record.get("max_jaw_force_n"),
        "peak_f1": peaks[0],
        "peak_f2": peaks[1],
        "peak_f3": peaks[2],
        "shape": obj["shape"],
        "size_x": obj["size"][0],
        "size_y": obj["size"][1],
        "size_z": obj["size"][2],
        "mass_kg": obj["mass_kg"],
        "friction": obj["friction"],
        "obj_x": task["object_position"][0],
        "obj_y": task["object_position"][1],
        "obj_z": task["object_position"][2],
        "target_x": task["target_position"][0],
        "target_y": task["target_position"][1],
        "target_z": task["target_position"][2],
        "final_x": final[0],
        "final_y": final[1],
        "final_z": final[2],
        "calibration": None if cal is None else f"{cal['jaw']}/{cal['muscle']}",
        "crushed": None if "crushed" not in record else int(record["crushed"]),
        "deformation_mm": record.get("deformation_mm"),
        "grasp_attempts": record.get("grasp_attempts"),
        "crush_force_n": obj.get("crush_force_n"),
        "yield_force_n": obj.get("yield_force_n"),
        "task": json.dumps(task),
        "finished_at": now(),
    }
