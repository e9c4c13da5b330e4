"""One episode of an experiment as a unit of work, and what every engine's worker runs.

A job carries everything its episode depends on (index, task seed, ranges, pneumatics,
time limit, grasp settings), so that a worker anywhere, in a local process or on a Ray
node, produces the same record. ``run_job`` keeps the controller loaded between jobs of
one process (``sim.sweep``) and refuses to record an episode run with weights other than
the experiment's (``WorkerMismatch``: a cluster node with another version installed);
``error_record`` stands in for an episode whose worker raised.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, cast

from experiments.config import ExperimentConfig
from experiments.errors import WorkerMismatch
from experiments.grasp_settings import GraspSettings
from sim.episode import StopFlag
from sim.sweep import SweepRanges, random_task, run_seed_episode

if TYPE_CHECKING:
    from sim.rig import ForceSensing

_STOP: StopFlag | None = None
PARENT_CHECK_S = 1.0


@dataclass(frozen=True, slots=True)
class EpisodeJob:
    index: int
    seed: int
    ranges: SweepRanges
    pneumatics: bool
    max_time_s: float
    attempt: int = 1
    grasp: GraspSettings = field(default_factory=GraspSettings)

    def retry(self) -> EpisodeJob:
        return replace(self, attempt=self.attempt + 1)


def jobs_for(
    config: ExperimentConfig, skip: set[int] | frozenset[int] = frozenset()
) -> list[EpisodeJob]:
    """The jobs of ``config``'s episodes, without the indices in ``skip`` (already stored);
    the controller's sha256 is fixed here if the configuration does not carry it yet."""
    grasp = config.grasp.pinned()
    return [
        EpisodeJob(i, seed, config.ranges, config.pneumatics, config.max_time_s, grasp=grasp)
        for i, seed in enumerate(config.seeds())
        if i not in skip
    ]


def init_worker(flag: StopFlag, parent_pid: int) -> None:
    """Local worker initializer: episodes end at their next step once ``flag`` is set, and
    the process exits when its parent is gone (a killed runner leaves no workers behind)."""
    global _STOP
    _STOP = flag

    def exit_with_parent() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_CHECK_S)
        os._exit(1)

    threading.Thread(target=exit_with_parent, name="exit-with-parent", daemon=True).start()


def run_job(job: EpisodeJob) -> dict[str, Any]:
    grasp = job.grasp
    record = run_seed_episode(
        job.seed,
        job.ranges,
        pneumatics=job.pneumatics,
        max_time_s=job.max_time_s,
        stop=_STOP,
        grasp_mode=grasp.mode,
        harm=grasp.harm,
        force_sensing=cast("ForceSensing", grasp.force_sensing),
        controller_version=grasp.controller,
    )
    if record["controller_sha256"] != grasp.controller_sha256:
        raise WorkerMismatch(
            f"controller {grasp.controller!r} on this worker has sha256"
            f" {record['controller_sha256']}, the experiment's is {grasp.controller_sha256}"
        )
    record["index"] = job.index
    record["attempts"] = job.attempt
    return record


def error_record(job: EpisodeJob, message: str) -> dict[str, Any]:
    """The record of an episode that raised instead of finishing (kept, outcome ``error``)."""
    harm = job.grasp.harm
    task = random_task(job.seed, job.ranges, pneumatics=job.pneumatics, harm=harm)
    return {
        "index": job.index,
        "seed": job.seed,
        "task": task.to_dict(),
        "outcome": "error",
        "success": False,
        "reason": message,
        "failure_cause": message.split(":")[0],
        "attempts": job.attempt,
    }
