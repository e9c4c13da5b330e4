"""The experiments' tables in the trial-log database (migration 0005).

One ``ExperimentStore`` per process and thread of use; every write is its own short
transaction, so an episode is on disk as soon as ``add_episode`` returns and a crash keeps
every finished one. An experiment left ``running`` by a process that is gone reads as
``interrupted`` (``mark_stale``), with the count of episodes it kept.
"""

from __future__ import annotations

import json
import os
import sqlite3
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlite_utils

from experiments.config import ExperimentConfig
from experiments.errors import ExperimentNotFound
from migrations import apply_migrations

FINAL_STATUSES = frozenset({"finished", "aborted", "failed", "interrupted"})
OUTCOMES = ("success", "failure", "error")
EPISODE_COLUMNS = (
    "idx, seed, outcome, failure_cause, reason, attempts, sim_time_s, wall_time_s,"
    " max_jaw_force_n, peak_f1, peak_f2, peak_f3, shape, size_x, size_y, size_z, mass_kg,"
    " friction, obj_x, obj_y, obj_z, target_x, target_y, target_z, final_x, final_y, final_z,"
    " calibration, task, finished_at"
)


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def _alive(pid: int) -> bool:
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
    retried: int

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
        "task": json.dumps(task),
        "finished_at": _now(),
    }


class ExperimentStore:
    def __init__(self, path: Path | str) -> None:
        if str(path) != ":memory:":
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(str(path), timeout=10.0, check_same_thread=False)
        self.conn.row_factory = sqlite3.Row
        self.conn.execute("PRAGMA busy_timeout = 10000")
        self.conn.execute("PRAGMA foreign_keys = ON")
        db = sqlite_utils.Database(self.conn)
        db.enable_wal()
        apply_migrations(db)

    def close(self) -> None:
        self.conn.close()

    def create(
        self,
        config: ExperimentConfig,
        provenance: dict[str, Any],
        *,
        engine: str,
        workers: int,
        address: str | None = None,
        runner_pid: int | None = None,
    ) -> int:
        with self.conn:
            cur = self.conn.execute(
                "INSERT INTO experiments (status, created_at, episodes, seed, engine, workers,"
                " address, config, provenance, runner_pid) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    "running",
                    _now(),
                    config.episodes,
                    config.seed,
                    engine,
                    workers,
                    address,
                    json.dumps(config.to_dict()),
                    json.dumps(provenance),
                    runner_pid,
                ),
            )
        assert cur.lastrowid is not None
        return cur.lastrowid

    def claim(self, experiment_id: int, *, engine: str, workers: int, address: str | None) -> None:
        """Mark it running in this process (a run or a resume starts here)."""
        with self.conn:
            self.conn.execute(
                "UPDATE experiments SET status = 'running', engine = ?, workers = ?, address = ?,"
                " runner_pid = ? WHERE id = ?",
                (engine, workers, address, os.getpid(), experiment_id),
            )

    def reopen(self, experiment_id: int) -> None:
        """A stopped experiment becomes running again, owned by this process until claimed."""
        with self.conn:
            self.conn.execute(
                "UPDATE experiments SET status = 'running', reason = NULL, finished_at = NULL,"
                " runner_pid = ?, abort_requested = 0 WHERE id = ?",
                (os.getpid(), experiment_id),
            )

    def _row(self, r: sqlite3.Row) -> ExperimentRow:
        done, successes = self.counts(r["id"])
        return ExperimentRow(
            id=r["id"],
            status=r["status"],
            reason=r["reason"],
            created_at=r["created_at"],
            finished_at=r["finished_at"],
            config=ExperimentConfig.from_dict(json.loads(r["config"])),
            provenance=json.loads(r["provenance"]),
            engine=r["engine"],
            workers=r["workers"],
            address=r["address"],
            done=done,
            successes=successes,
            retried=r["retried"],
        )

    def get(self, experiment_id: int) -> ExperimentRow:
        self.mark_stale()
        r = self.conn.execute("SELECT * FROM experiments WHERE id = ?", (experiment_id,)).fetchone()
        if r is None:
            raise ExperimentNotFound(experiment_id)
        return self._row(r)

    def list_experiments(
        self, *, limit: int = 50, offset: int = 0
    ) -> tuple[list[ExperimentRow], int]:
        self.mark_stale()
        rows = self.conn.execute(
            "SELECT * FROM experiments ORDER BY id DESC LIMIT ? OFFSET ?", (limit, offset)
        ).fetchall()
        (total,) = self.conn.execute("SELECT COUNT(*) FROM experiments").fetchone()
        return [self._row(r) for r in rows], int(total)

    def counts(self, experiment_id: int) -> tuple[int, int]:
        done, ok = self.conn.execute(
            "SELECT COUNT(*), COALESCE(SUM(outcome = 'success'), 0) FROM experiment_episodes"
            " WHERE experiment_id = ?",
            (experiment_id,),
        ).fetchone()
        return int(done), int(ok)

    def done_indices(self, experiment_id: int) -> set[int]:
        rows = self.conn.execute(
            "SELECT idx FROM experiment_episodes WHERE experiment_id = ?", (experiment_id,)
        )
        return {int(r[0]) for r in rows}

    def add_episode(self, experiment_id: int, idx: int, record: dict[str, Any]) -> None:
        row = episode_row(experiment_id, idx, record)
        names = ", ".join(row)
        with self.conn:
            self.conn.execute(
                f"INSERT INTO experiment_episodes ({names}) VALUES ({', '.join('?' * len(row))})",
                tuple(row.values()),
            )
            if row["attempts"] > 1:
                self.conn.execute(
                    "UPDATE experiments SET retried = retried + 1 WHERE id = ?", (experiment_id,)
                )

    def episodes(
        self, experiment_id: int, *, outcome: str | None = None, limit: int = 100, offset: int = 0
    ) -> tuple[list[dict[str, Any]], int]:
        where = "experiment_id = ?" + ("" if outcome is None else " AND outcome = ?")
        args: list[Any] = [experiment_id] if outcome is None else [experiment_id, outcome]
        rows = self.conn.execute(
            f"SELECT {EPISODE_COLUMNS} FROM experiment_episodes WHERE {where}"
            " ORDER BY idx LIMIT ? OFFSET ?",
            (*args, limit, offset),
        ).fetchall()
        (total,) = self.conn.execute(
            f"SELECT COUNT(*) FROM experiment_episodes WHERE {where}", args
        ).fetchone()
        return [{**dict(r), "task": json.loads(r["task"])} for r in rows], int(total)

    def failures(self, experiment_id: int) -> dict[str, int]:
        """Episodes that did not succeed, counted by cause, most frequent first."""
        rows = self.conn.execute(
            "SELECT COALESCE(failure_cause, outcome), COUNT(*) AS n FROM experiment_episodes"
            " WHERE experiment_id = ? AND outcome != 'success' GROUP BY 1 ORDER BY n DESC, 1",
            (experiment_id,),
        )
        return {str(r[0]): int(r[1]) for r in rows}

    def outcomes(self, experiment_id: int) -> list[dict[str, Any]]:
        """Index, seed, success and failure cause of every stored episode, by index."""
        rows = self.conn.execute(
            "SELECT idx, seed, outcome, failure_cause FROM experiment_episodes"
            " WHERE experiment_id = ? ORDER BY idx",
            (experiment_id,),
        )
        return [
            {
                "index": r[0],
                "seed": r[1],
                "success": r[2] == "success",
                "outcome": r[2],
                "failure_cause": r[3],
            }
            for r in rows
        ]

    def finish(self, experiment_id: int, status: str, reason: str | None = None) -> None:
        with self.conn:
            self.conn.execute(
                "UPDATE experiments SET status = ?, reason = ?, finished_at = ?, runner_pid = NULL"
                " WHERE id = ?",
                (status, reason, _now(), experiment_id),
            )

    def request_abort(self, experiment_id: int) -> None:
        with self.conn:
            self.conn.execute(
                "UPDATE experiments SET abort_requested = 1 WHERE id = ?", (experiment_id,)
            )

    def abort_requested(self, experiment_id: int) -> bool:
        r = self.conn.execute(
            "SELECT abort_requested FROM experiments WHERE id = ?", (experiment_id,)
        ).fetchone()
        return bool(r and r[0])

    def mark_stale(self) -> list[int]:
        """Mark running experiments whose process is gone as interrupted; return their ids."""
        rows = self.conn.execute(
            "SELECT id, runner_pid FROM experiments WHERE status = 'running'"
        ).fetchall()
        stale = [int(r[0]) for r in rows if r[1] is None or not _alive(int(r[1]))]
        for experiment_id in stale:
            done, _ = self.counts(experiment_id)
            self.finish(
                experiment_id,
                "interrupted",
                f"the process running it stopped; the {done} episodes it finished are kept"
                f" (`grasper experiment resume {experiment_id}` runs the rest)",
            )
        return stale
