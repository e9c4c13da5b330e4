"""The ``local`` engine: spawn-context worker processes on this machine.

Each worker imports PyBullet and loads the controller once, then runs jobs until the pool
closes. Records come back as episodes finish, in any order. An abort sets a shared event
that every running episode checks at each control step, so the workers stop within one
step; their cut-short episodes are dropped (not stored) and run again on resume. A worker
that dies breaks the pool: the run stops with ``EngineUnavailable``, keeping what finished.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from typing import Any

from experiments.errors import EngineUnavailable
from experiments.jobs import EpisodeJob, error_record, init_worker, run_job

POLL_S = 0.25
RecordSink = Callable[[dict[str, Any]], None]


class LocalEngine:
    name = "local"

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.address: str | None = None

    def preflight(self) -> None:
        """Nothing to check: processes on this machine are always available."""

    def run(
        self, jobs: Sequence[EpisodeJob], on_record: RecordSink, should_stop: Callable[[], bool]
    ) -> bool:
        """Run ``jobs``; return ``False`` if ``should_stop`` cut the run short."""
        if not jobs:
            return True
        ctx = get_context("spawn")
        stop = ctx.Event()
        pool = ProcessPoolExecutor(
            max_workers=min(self.workers, len(jobs)),
            mp_context=ctx,
            initializer=init_worker,
            initargs=(stop, os.getpid()),
        )
        try:
            pending: dict[Future[dict[str, Any]], EpisodeJob] = {
                pool.submit(run_job, job): job for job in jobs
            }
            while pending:
                done, _ = wait(pending, timeout=POLL_S, return_when=FIRST_COMPLETED)
                for future in done:
                    job = pending.pop(future)
                    on_record(_record(future, job))
                if pending and should_stop():
                    return False
            return True
        finally:
            stop.set()
            pool.shutdown(wait=True, cancel_futures=True)


def _record(future: Future[dict[str, Any]], job: EpisodeJob) -> dict[str, Any]:
    try:
        return future.result()
    except BrokenProcessPool as exc:
        raise EngineUnavailable(
            f"a worker process died while running episode {job.index} ({exc})"
        ) from exc
    except Exception as exc:
        return error_record(job, f"{type(exc).__name__}: {exc}")
