"""The trial log on a full disk (a file-size limit on this process, for a moment): the step
writer reports and retries instead of dying, and a trial's outcome is never lost."""

from __future__ import annotations

import resource
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from server.step_writer import StepWriter
from server.trial_store import TrialStore
from tests.server.test_storage import step


@contextmanager
def file_size_limit(limit: int) -> Iterator[None]:
    """Writes beyond ``limit`` bytes of any file fail with EFBIG (Python ignores SIGXFSZ)."""
    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    resource.setrlimit(resource.RLIMIT_FSIZE, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))


def _wait(condition: object, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition() and time.monotonic() < deadline:  # type: ignore[operator]
        time.sleep(0.02)


def test_the_writer_reports_a_full_disk_retries_and_recovers(tmp_path: Path) -> None:
    path = tmp_path / "log.sqlite"
    store = TrialStore(path)
    trial = store.create("sim", {})
    writer = StepWriter(path, flush_interval_s=0.05)
    try:
        with file_size_limit(path.stat().st_size + 60_000):
            for seq in range(400):
                writer.submit(trial.id, step(seq, n_neurons=90))
            _wait(lambda: writer.failure is not None)
            assert writer.failure is not None and str(path) in writer.failure
            assert writer.sync(5.0)  # the writer thread is alive and answering
            store.finish(trial.id, "succeeded", None, {"success": True})
            assert store.failure is not None  # not written: kept in memory
            assert store.get(trial.id).status == "succeeded"  # type: ignore[union-attr]
        _wait(lambda: writer.failure is None)  # room again: the retry stores the rest
        assert writer.failure is None and writer.sync(5.0)
        assert store.step_count(trial.id) == 400
        reason = writer.take_failure(trial.id)
        assert reason is not None and reason.startswith("steps could not be stored")
        assert writer.take_failure(trial.id) is None
        store.create("sim", {})  # the next write also stores the outcome kept in memory
    finally:
        writer.close()
        store.close()
    reopened = TrialStore(path)
    assert reopened.get(trial.id).status == "succeeded"  # type: ignore[union-attr]
    reopened.close()
