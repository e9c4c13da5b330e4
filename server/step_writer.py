"""Batched step logging off the control loop: a thread that commits queued steps.

``submit`` only appends to a queue (microseconds, never blocks on the disk), so logging
cannot delay a control step. The writer thread commits whatever is queued at least every
``flush_interval_s`` (default 0.25 s, at most 1 s), so a killed process loses at most the
last fraction of a second of steps. ``sync`` waits until everything submitted before it is
committed (used before a trial is marked finished, and before a stream replays the log).

A commit that fails (disk full, I/O error) does not stop the writer: ``failure`` says why,
every trial with steps in the failed batch is remembered (``take_failure``) so that it
ends ``failed`` naming the log, and the newest ``_MAX_BATCH`` rows are retried every
``RETRY_S`` until a commit succeeds again, which clears ``failure``.
"""

from __future__ import annotations

import logging
import queue
import sqlite3
import threading
import time
from pathlib import Path
from typing import Any

from server import db as dbmod
from server.steps import SEQ_INDEX, STEP_COLUMNS, StepRow, to_db

log = logging.getLogger(__name__)

_INSERT = (
    f"INSERT OR REPLACE INTO steps (trial_id, {', '.join(STEP_COLUMNS)})"
    f" VALUES ({', '.join('?' for _ in range(len(STEP_COLUMNS) + 1))})"
)
_MAX_FLUSH_INTERVAL_S = 1.0
_MAX_BATCH = 5000
RETRY_S = 1.0


class StepWriter:
    def __init__(self, path: Path | str, *, flush_interval_s: float = 0.25) -> None:
        if not 0 < flush_interval_s <= _MAX_FLUSH_INTERVAL_S:
            raise ValueError(f"flush interval must be in (0, 1] s, got {flush_interval_s}")
        self._path = path
        self._interval = flush_interval_s
        self._queue: queue.SimpleQueue[tuple[int, StepRow] | threading.Event | None] = (
            queue.SimpleQueue()
        )
        self._flushed: dict[int, int] = {}
        self._flushed_lock = threading.Lock()
        self.rows_written = 0
        self.rows_lost = 0
        self.failure: str | None = None
        """Why the last commit failed; None while steps are being stored."""
        self._pending: list[tuple[int, StepRow]] = []
        self._troubled: dict[int, str] = {}
        self._thread = threading.Thread(target=self._run, name="step-writer", daemon=True)
        self._thread.start()

    def submit(self, trial_id: int, row: StepRow) -> None:
        self._queue.put((trial_id, row))

    def sync(self, timeout: float = 10.0) -> bool:
        """Block until every step submitted before this call is committed."""
        if not self._thread.is_alive():
            return False
        done = threading.Event()
        self._queue.put(done)
        return done.wait(timeout)

    def take_failure(self, trial_id: int) -> str | None:
        """Why some of this trial's steps could not be stored (None: all were); forgets it."""
        with self._flushed_lock:
            return self._troubled.pop(trial_id, None)

    def flushed_seq(self, trial_id: int) -> int:
        """Highest ``seq`` of the trial committed so far (-1 if none)."""
        with self._flushed_lock:
            return self._flushed.get(trial_id, -1)

    def close(self) -> None:
        self._queue.put(None)
        self._thread.join(timeout=10.0)

    def _run(self) -> None:
        conn = dbmod.connect(self._path)
        try:
            self._loop(conn.conn)
        except BaseException as exc:  # the log must say why steps stopped being written
            self.failure = f"the step writer stopped: {type(exc).__name__}: {exc}"
            log.exception("step writer stopped")
            raise
        finally:
            conn.close()

    def _loop(self, conn: Any) -> None:
        """Collect steps for up to one flush interval (or a full batch), then commit them."""
        stopping = False
        while not stopping:
            batch: list[tuple[int, StepRow]] = []
            waiters: list[threading.Event] = []
            try:
                item = self._queue.get(timeout=RETRY_S if self._pending else None)
            except queue.Empty:
                self._commit(conn, [])
                continue
            deadline = time.monotonic() + self._interval
            while True:
                if item is None:
                    stopping = True
                elif isinstance(item, threading.Event):
                    waiters.append(item)
                else:
                    batch.append(item)
                remaining = deadline - time.monotonic()
                if stopping or waiters or remaining <= 0 or len(batch) >= _MAX_BATCH:
                    break
                try:
                    item = self._queue.get(timeout=remaining)
                except queue.Empty:
                    break
            if batch or self._pending:
                self._commit(conn, batch)
            for waiter in waiters:
                waiter.set()

    def _commit(self, conn: Any, new: list[tuple[int, StepRow]]) -> None:
        batch = self._pending + new
        try:
            with conn:
                conn.executemany(_INSERT, [to_db(trial_id, row) for trial_id, row in batch])
        except (sqlite3.Error, OSError) as exc:
            self._failed(batch, f"the trial log {self._path} cannot be written: {exc}")
            return
        if self.failure is not None:
            log.warning("the trial log is written again")
        self.failure = None
        self._pending = []
        self.rows_written += len(batch)
        with self._flushed_lock:
            for trial_id, row in batch:
                if row[SEQ_INDEX] > self._flushed.get(trial_id, -1):
                    self._flushed[trial_id] = row[SEQ_INDEX]

    def _failed(self, batch: list[tuple[int, StepRow]], why: str) -> None:
        if self.failure is None:
            log.error("steps not stored: %s", why)
        self.failure = why
        with self._flushed_lock:
            for trial_id, _ in batch:
                self._troubled.setdefault(trial_id, f"steps could not be stored: {why}")
        self.rows_lost += max(0, len(batch) - _MAX_BATCH)
        self._pending = batch[-_MAX_BATCH:]
