"""Running an experiment: its missing episodes on an engine, each stored as it finishes.

``create_experiment`` validates and records an experiment; ``run_experiment`` runs the
episodes not yet stored (all of them for a new one, the rest for a resume) and ends it
as ``finished``, ``aborted`` (on request: ``should_stop``, Ctrl-C, or the abort flag in
the database that ``POST /experiments/{id}/abort`` sets) or ``failed`` (the engine could
not run), always keeping every episode that finished.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Protocol

from experiments.config import ExperimentConfig, provenance
from experiments.errors import ExperimentConflict, ExperimentError, InvalidExperiment
from experiments.jobs import EpisodeJob, jobs_for
from experiments.local_engine import LocalEngine
from experiments.ray_engine import RayEngine
from experiments.store import ExperimentRow, ExperimentStore

ENGINES = ("local", "ray")
MAX_WORKERS = 256
ABORT_CHECK_S = 0.5


class Engine(Protocol):
    name: str
    workers: int
    address: str | None

    def preflight(self) -> None: ...

    def run(
        self,
        jobs: list[EpisodeJob],
        on_record: Callable[[dict[str, Any]], None],
        should_stop: Callable[[], bool],
    ) -> bool: ...


def make_engine(name: str, workers: int, address: str | None = None) -> Engine:
    """The engine by name; ``InvalidExperiment`` for a bad name, count or address."""
    if name not in ENGINES:
        raise InvalidExperiment("engine", f"must be one of {', '.join(ENGINES)}, got {name!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise InvalidExperiment(
            "workers", f"must be an integer within [1, {MAX_WORKERS}], got {workers!r}"
        )
    if name == "local":
        if address:
            raise InvalidExperiment("address", "only the ray engine takes a cluster address")
        return LocalEngine(workers)
    return RayEngine(workers, address)


@dataclass(slots=True)
class Progress:
    """What a progress bar shows; ``done`` counts the episodes stored before this run too."""

    total: int
    done: int
    successes: int
    started_done: int
    started_at: float

    @property
    def rate(self) -> float:
        """Episodes per second in this run."""
        elapsed = time.monotonic() - self.started_at
        return (self.done - self.started_done) / elapsed if elapsed > 0 else 0.0

    @property
    def eta_s(self) -> float | None:
        rate = self.rate
        return (self.total - self.done) / rate if rate > 0 else None

    def to_dict(self) -> dict[str, Any]:
        eta = self.eta_s
        return {
            "done": self.done,
            "total": self.total,
            "successes": self.successes,
            "rate_per_s": round(self.rate, 4),
            "eta_s": None if eta is None else round(eta, 1),
        }


def create_experiment(store: ExperimentStore, config: ExperimentConfig, engine: Engine) -> int:
    """Record a new experiment, owned by this process until a runner claims it, with the
    sha256 of its controller's weights fixed (``InvalidExperiment`` if they are missing)."""
    config = replace(config, grasp=config.grasp.pinned())
    return store.create(
        config,
        provenance(config),
        engine=engine.name,
        workers=engine.workers,
        address=engine.address,
        runner_pid=os.getpid(),
    )


def reopen_experiment(store: ExperimentStore, experiment_id: int) -> ExperimentRow:
    """Make a stopped experiment runnable again (resume) with its stored settings; a running
    one, or one whose controller weights changed since, is a conflict."""
    row = store.get(experiment_id)
    try:
        row.config.grasp.pinned()
    except InvalidExperiment as exc:
        raise ExperimentConflict(f"experiment {experiment_id} cannot resume: {exc}") from None
    if row.status == "running":
        raise ExperimentConflict(f"experiment {experiment_id} is running: abort it first")
    if row.done >= row.config.episodes:
        raise ExperimentConflict(
            f"experiment {experiment_id} has all {row.done} episodes: nothing to resume"
        )
    store.reopen(experiment_id)
    return store.get(experiment_id)


def run_experiment(
    store: ExperimentStore,
    experiment_id: int,
    engine: Engine,
    *,
    on_progress: Callable[[Progress], None] | None = None,
    should_stop: Callable[[], str | None] | None = None,
) -> ExperimentRow:
    """Run the missing episodes of ``experiment_id`` on ``engine`` in this process.

    ``should_stop`` returns why to stop (or ``None``); it is polled while episodes run.
    """
    store.claim(experiment_id, engine=engine.name, workers=engine.workers, address=engine.address)
    row = store.get(experiment_id)
    n = row.config.episodes
    progress = Progress(n, row.done, row.successes, row.done, time.monotonic())
    last_check = [0.0, False]
    stopped_because: list[str] = []

    def on_record(record: dict[str, Any]) -> None:
        if record["outcome"] == "aborted":
            return
        store.add_episode(experiment_id, record["index"], record)
        progress.done += 1
        progress.successes += record["outcome"] == "success"
        if on_progress is not None:
            on_progress(progress)

    def stop() -> bool:
        why = should_stop() if should_stop is not None else None
        if why is not None:
            stopped_because.append(why)
            return True
        now = time.monotonic()
        if now - float(last_check[0]) >= ABORT_CHECK_S:
            last_check[:] = [now, store.abort_requested(experiment_id)]
        return bool(last_check[1])

    jobs = jobs_for(row.config, store.done_indices(experiment_id))
    try:
        completed = engine.run(jobs, on_record, stop)
    except ExperimentError as exc:
        store.finish(experiment_id, "failed", f"{exc}; {_kept(store, experiment_id, n)}")
        raise
    except BaseException as exc:
        why = "interrupted (Ctrl-C)" if isinstance(exc, KeyboardInterrupt) else repr(exc)
        store.finish(experiment_id, "aborted", f"{why}; {_kept(store, experiment_id, n)}")
        raise
    if completed:
        store.finish(experiment_id, "finished")
    else:
        why = stopped_because[0] if stopped_because else "aborted on request"
        store.finish(experiment_id, "aborted", f"{why}; {_kept(store, experiment_id, n)}")
    return store.get(experiment_id)


def _kept(store: ExperimentStore, experiment_id: int, n: int) -> str:
    done, _ = store.counts(experiment_id)
    return (
        f"the {done} of {n} episodes that finished are kept"
        f" (`grasper experiment resume {experiment_id}` runs the rest)"
    )
