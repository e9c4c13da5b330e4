"""The experiments' tables in the trial-log database (migrations 0005, 0006).

One ``ExperimentStore`` per process and thread of use; every write is its own short
transaction, so an episode is on disk as soon as ``add_episode`` returns and a crash keeps
every finished one. An experiment left ``running`` by a process that is gone reads as
``interrupted`` (``mark_stale``), with the count of episodes it kept.
"""

from __future__ import annotations

import json
import os
import sqlite3
from pathlib import Path
from typing import Any

import sqlite_utils

from experiments.config import ExperimentConfig
from experiments.errors import ExperimentNotFound
from experiments.rows import (
    EPISODE_COLUMNS,
    FINAL_STATUSES,
    ExperimentRow,
    alive,
    episode_row,
    now,
)
from migrations import apply_migrations

__all__ = ["EPISODE_COLUMNS", "FINAL_STATUSES", "ExperimentRow", "ExperimentStore"]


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
                    now(),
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
        done, successes, crushed = self._counts(r["id"])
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
            crushed=crushed,
            retried=r["retried"],
            runner_pid=r["runner_pid"],
        )

    def get(self, experiment_id: int) -> ExperimentRow:
        self.mark_stale()
        r = self.conn.execute("SELECT * FROM experiments WHERE id = ?", (experiment_id,)).fetchone()
        if r is None:
            raise ExperimentNotFound(experiment_id)
        return self._row(r)

    def list_experiments(
        self, *, limit: int = 50, offset: int = 0, grasp_mode: str | None = None
    ) -> tuple[list[ExperimentRow], int]:
        """Newest first; ``grasp_mode``: only experiments in that mode."""
        self.mark_stale()
        where, args = "", list[Any]()
        if grasp_mode is not None:
            where = " WHERE COALESCE(json_extract(config, '$.grasp_mode.name'), 'original') = ?"
            args = [grasp_mode]
        rows = self.conn.execute(
            f"SELECT * FROM experiments{where} ORDER BY id DESC LIMIT ? OFFSET ?",
            (*args, limit, offset),
        ).fetchall()
        (total,) = self.conn.execute(f"SELECT COUNT(*) FROM experiments{where}", args).fetchone()
        return [self._row(r) for r in rows], int(total)

    def _counts(self, experiment_id: int) -> tuple[int, int, int]:
        done, ok, crushed = self.conn.execute(
            "SELECT COUNT(*), COALESCE(SUM(outcome = 'success'), 0), COALESCE(SUM(crushed), 0)"
            " FROM experiment_episodes WHERE experiment_id = ?",
            (experiment_id,),
        ).fetchone()
        return int(done), int(ok), int(crushed)

    def counts(self, experiment_id: int) -> tuple[int, int]:
        """Stored episodes and successes."""
        return self._counts(experiment_id)[:2]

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
        self,
        experiment_id: int,
        *,
        outcome: str | None = None,
        crushed: bool | None = None,
        limit: int = 100,
        offset: int = 0,
    ) -> tuple[list[dict[str, Any]], int]:
        """Stored episodes by index, of one ``outcome`` and crushed or not if given."""
        where, args = "experiment_id = ?", list[Any]([experiment_id])
        if outcome is not None:
            where, args = f"{where} AND outcome = ?", [*args, outcome]
        if crushed is not None:
            where = f"{where} AND COALESCE(crushed, 0) = ?"
            args = [*args, int(crushed)]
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
                (status, reason, now(), experiment_id),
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
        stale = [int(r[0]) for r in rows if r[1] is None or not alive(int(r[1]))]
        for experiment_id in stale:
            done, _ = self.counts(experiment_id)
            self.finish(
                experiment_id,
                "interrupted",
                f"the process running it stopped; the {done} episodes it finished are kept"
                f" (`grasper experiment resume {experiment_id}` runs the rest)",
            )
        return stale
