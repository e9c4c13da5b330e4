"""The trial log: trials, their configuration and outcome, and reading their steps.

Writes (few: a trial's creation and status changes) go through one connection under a
lock. Reads use one connection per thread, without any lock: in WAL mode readers never
wait for the writer, so twenty clients polling the list do not queue behind each other.
Steps are written by ``StepWriter`` on its own connection; long exports open a connection
of their own.

A write that fails (disk full, I/O error) raises ``LogUnavailable`` naming the file, except
a trial's final outcome: that is kept in memory, shown by every read, and written by the
next write that succeeds (or, if none does before a restart, the trial becomes
``interrupted`` at the next start, like any trial a dead server left running).

A read or a write that meets a corrupt page (``database disk image is malformed``) marks
the log corrupt for good (``failure`` says so, naming the file): from then on every write
is refused with ``LogUnavailable`` (503), since writing to a damaged file can only spread the
damage; the next start refuses the file after its ``quick_check``. There is no periodic
scan: ``quick_check`` reads the whole file, so the damage is found where it is met.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import sqlite3
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import sqlite_utils

from server import db as dbmod
from server.errors import LogUnavailable
from server.steps import STEP_COLUMNS, from_db

log = logging.getLogger(__name__)

FINAL_STATUSES = ("succeeded", "failed", "aborted", "interrupted")
_STEP_SELECT = ", ".join(STEP_COLUMNS)


def utc_now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


@dataclass(frozen=True, slots=True)
class TrialRow:
    id: int
    rig: str
    status: str
    reason: str | None
    created_at: str
    started_at: str | None
    finished_at: str | None
    config: dict[str, Any]
    neuron_names: list[str]
    summary: dict[str, Any] | None
    overruns: int

    @classmethod
    def from_record(cls, r: dict[str, Any]) -> TrialRow:
        return cls(
            id=r["id"],
            rig=r["rig"],
            status=r["status"],
            reason=r["reason"],
            created_at=r["created_at"],
            started_at=r["started_at"],
            finished_at=r["finished_at"],
            config=json.loads(r["config"]),
            neuron_names=json.loads(r["neuron_names"]),
            summary=json.loads(r["summary"]) if r["summary"] else None,
            overruns=r["overruns"],
        )


class TrialStore:
    def __init__(self, path: Path | str) -> None:
        self.path = path
        self._db = dbmod.connect(path, migrate=True)
        self._lock = threading.Lock()
        self._local = threading.local()
        self._readers: list[sqlite_utils.Database] = []
        self._unrecorded: dict[int, dict[str, Any]] = {}
        """Final outcomes that could not be written yet (trial id -> column values)."""
        self._write_failure: str | None = None
        self._corruption: str | None = None

    @property
    def failure(self) -> str | None:
        """Why the log cannot be written now: corrupt (for good), or the last write failed."""
        return self._corruption or self._write_failure

    def note_corruption(self, exc: BaseException) -> str:
        """Remember that the file is corrupt (``exc`` met it); the reason, naming the file."""
        if self._corruption is None:
            self._corruption = (
                f"the trial log {self.path} is corrupt ({exc}): it is no longer written;"
                " restore it from a backup or start the server with another --db"
            )
            log.error("%s", self._corruption)
        return self._corruption

    @contextmanager
    def _reading(self) -> Iterator[None]:
        """A read that meets corruption marks the log corrupt and raises ``LogUnavailable``."""
        try:
            yield
        except sqlite3.DatabaseError as exc:
            if not dbmod.is_corruption(exc):
                raise
            raise LogUnavailable(self.note_corruption(exc)) from None

    @contextmanager
    def _writing(self) -> Iterator[sqlite_utils.Database]:
        """The write connection, under the lock; a failed write becomes ``LogUnavailable``."""
        with self._lock:
            if self._corruption is not None:
                raise LogUnavailable(self._corruption)
            try:
                yield self._db
                for trial_id, values in list(self._unrecorded.items()):
                    self._write_outcome(trial_id, values)
                    del self._unrecorded[trial_id]
            except sqlite3.Error as exc:
                if self._db.conn.in_transaction:
                    self._db.conn.rollback()
                if dbmod.is_corruption(exc):
                    raise LogUnavailable(self.note_corruption(exc)) from None
                self._write_failure = f"the trial log {self.path} cannot be written: {exc}"
                raise LogUnavailable(self._write_failure) from None
            self._write_failure = None

    def _write_outcome(self, trial_id: int, values: dict[str, Any]) -> None:
        self._db.execute(
            "UPDATE trials SET status = ?, reason = ?, finished_at = ?, summary = ?,"
            " overruns = ? WHERE id = ?",
            [*values.values(), trial_id],
        )

    def _with_outcome(self, row: TrialRow) -> TrialRow:
        values = self._unrecorded.get(row.id)
        if values is None:
            return row
        summary = values["summary"]
        return dataclasses.replace(
            row,
            status=values["status"],
            reason=values["reason"],
            finished_at=values["finished_at"],
            summary=json.loads(summary) if summary else None,
            overruns=values["overruns"],
        )

    def close(self) -> None:
        with self._lock:
            self._db.close()
            for reader in self._readers:
                reader.close()
            self._readers.clear()

    def _reader(self) -> sqlite_utils.Database:
        reader: sqlite_utils.Database | None = getattr(self._local, "db", None)
        if reader is None:
            reader = dbmod.connect(self.path)
            self._local.db = reader
            with self._lock:
                self._readers.append(reader)
        return reader

    def _one(self, trial_id: int, db: sqlite_utils.Database | None = None) -> TrialRow | None:
        with self._reading():
            rows = list(
                (db or self._reader()).query("SELECT * FROM trials WHERE id = ?", [trial_id])
            )
        return self._with_outcome(TrialRow.from_record(rows[0])) if rows else None

    def create(self, rig: str, config: dict[str, Any], *, status: str = "queued") -> TrialRow:
        with self._writing() as db:
            cursor = db.execute(
                "INSERT INTO trials (rig, status, created_at, config) VALUES (?, ?, ?, ?)",
                [rig, status, utc_now(), json.dumps(config)],
            )
            row = self._one(int(cursor.lastrowid or 0), db)
        assert row is not None
        return row

    def get(self, trial_id: int) -> TrialRow | None:
        return self._one(trial_id)

    def list_trials(
        self, *, status: str | None, rig: str | None, limit: int, offset: int
    ) -> tuple[list[TrialRow], int]:
        where, params = [], []
        if status is not None:
            where.append("status = ?")
            params.append(status)
        if rig is not None:
            where.append("rig = ?")
            params.append(rig)
        clause = f"WHERE {' AND '.join(where)}" if where else ""
        db = self._reader()
        with self._reading():
            total = db.execute(f"SELECT count(*) FROM trials {clause}", params).fetchone()[0]
            rows = list(
                db.query(
                    f"SELECT * FROM trials {clause} ORDER BY id DESC LIMIT ? OFFSET ?",
                    [*params, limit, offset],
                )
            )
        return [self._with_outcome(TrialRow.from_record(r)) for r in rows], int(total)

    def set_running(self, trial_id: int) -> None:
        """The trial holds its rig from now on (its run info follows from the rig process,
        which may even have ended it already: only a queued trial becomes running)."""
        with self._writing() as db:
            db.execute(
                "UPDATE trials SET status = 'running', started_at = ?"
                " WHERE id = ? AND status = 'queued'",
                [utc_now(), trial_id],
            )

    def record_run(
        self, trial_id: int, neuron_names: Sequence[str], config: dict[str, Any]
    ) -> None:
        """Store what is known once the run starts: neuron names and the full configuration."""
        with self._writing() as db:
            db.execute(
                "UPDATE trials SET status = 'running', started_at = COALESCE(started_at, ?),"
                " neuron_names = ?, config = ? WHERE id = ?",
                [utc_now(), json.dumps(list(neuron_names)), json.dumps(config), trial_id],
            )

    def finish(
        self,
        trial_id: int,
        status: str,
        reason: str | None,
        summary: dict[str, Any] | None,
        overruns: int = 0,
    ) -> None:
        """Record a trial's outcome; never raises for the log (see the module's docstring)."""
        if status not in FINAL_STATUSES:
            raise ValueError(f"{status!r} is not a final trial status")
        values = {
            "status": status,
            "reason": reason,
            "finished_at": utc_now(),
            "summary": json.dumps(summary) if summary is not None else None,
            "overruns": overruns,
        }
        with self._lock:
            self._unrecorded[trial_id] = values
        try:
            with self._writing():
                pass  # writes the outcome with every other unrecorded one
        except LogUnavailable as exc:
            log.error("trial %d ended %s; its outcome is not stored yet: %s", trial_id, status, exc)

    def mark_interrupted(self, reason_running: str, reason_queued: str) -> list[int]:
        """Trials a dead process left ``running`` or ``queued`` become ``interrupted``."""
        with self._writing(), self._db.atomic():
            ids = [
                int(r["id"])
                for r in self._db.query(
                    "SELECT id FROM trials WHERE status IN ('running', 'queued') ORDER BY id"
                )
            ]
            now = utc_now()
            for status, reason in (("running", reason_running), ("queued", reason_queued)):
                self._db.execute(
                    "UPDATE trials SET status = 'interrupted', reason = ?, finished_at = ?"
                    " WHERE status = ?",
                    [reason, now, status],
                )
            return ids

    def record_event(self, rig: str, kind: str, trial_id: int | None, detail: str) -> None:
        with self._writing() as db:
            db.execute(
                "INSERT INTO rig_events (rig, at, kind, trial_id, detail) VALUES (?, ?, ?, ?, ?)",
                [rig, utc_now(), kind, trial_id, detail],
            )

    def events(self, rig: str, limit: int = 20) -> list[dict[str, Any]]:
        with self._reading():
            return list(
                self._reader().query(
                    "SELECT * FROM rig_events WHERE rig = ? ORDER BY id DESC LIMIT ?", [rig, limit]
                )
            )

    def step_count(self, trial_id: int) -> int:
        with self._reading():
            row = (
                self._reader()
                .execute("SELECT count(*) FROM steps WHERE trial_id = ?", [trial_id])
                .fetchone()
            )
        return int(row[0])

    def steps(
        self,
        trial_id: int,
        *,
        t_from: float | None = None,
        t_to: float | None = None,
        after_seq: int = -1,
        up_to_seq: int | None = None,
        limit: int = 1000,
    ) -> list[dict[str, Any]]:
        """Steps in ``seq`` order, optionally within a time range and a ``seq`` window."""
        sql = f"SELECT {_STEP_SELECT} FROM steps WHERE trial_id = ? AND seq > ?"
        params: list[Any] = [trial_id, after_seq]
        if up_to_seq is not None:
            sql += " AND seq <= ?"
            params.append(up_to_seq)
        if t_from is not None:
            sql += " AND t >= ?"
            params.append(t_from)
        if t_to is not None:
            sql += " AND t <= ?"
            params.append(t_to)
        sql += " ORDER BY seq LIMIT ?"
        params.append(limit)
        with self._reading():
            rows = self._reader().execute(sql, params).fetchall()
        return [from_db(r) for r in rows]

    def iter_step_rows(self, trial_id: int, batch: int = 2000) -> Iterator[tuple[Any, ...]]:
        """Every stored step of a trial, read in pages on a private connection (for exports)."""
        conn = dbmod.connect(self.path)
        try:
            last = -1
            while True:
                with self._reading():  # a corrupt page cuts the export, and is remembered
                    rows = conn.execute(
                        f"SELECT {_STEP_SELECT} FROM steps WHERE trial_id = ? AND seq > ?"
                        " ORDER BY seq LIMIT ?",
                        [trial_id, last, batch],
                    ).fetchall()
                if not rows:
                    return
                yield from rows
                last = rows[-1][0]
        finally:
            conn.close()
