"""One episode of an experiment as a unit of work, and what every engine's worker runs.

A job carries everything its episode depends on (index, task seed, ranges, pneumatics,
time limit), so that a worker anywhere, in a local process or on a Ray node, produces
the same record. ``run_job`` keeps the controller loaded between jobs of one process
(``sim.sweep``); ``error_record`` stands in for an episode whose worker raised.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

from experiments.config import ExperimentConfig
from sim.episode import StopFlag
from sim.sweep import NO_HARM, Harm, SweepRanges, random_task, run_seed_episode

if TYPE_CHECKING:
    from controllers.grasp_modes import GraspMode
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
    grasp_mode: GraspMode | None = None
    harm: Harm = NO_HARM
    force_sensing: ForceSensing = "contact"

    def retry(self) -> EpisodeJob:
        return replace(self, attempt=self.attempt + 1)


def jobs_for(
    config: ExperimentConfig,
    skip: set[int] | frozenset[int] = frozenset(),
    *,
    grasp_mode: GraspMode | None = None,
    harm: Harm = NO_HARM,
    force_sensing: ForceSensing = "contact",
) -> list[EpisodeJob]:
    """The jobs of ``config``'s episodes, without the indices in ``skip`` (already stored),
    in ``grasp_mode`` on objects made fragile or deformable by ``harm``, the controller
    reading the jaw forces ``force_sensing`` gives."""
    return [
        EpisodeJob(
            i,
            seed,
            config.ranges,
            config.pneumatics,
            config.max_time_s,
            grasp_mode=grasp_mode,
            harm=harm,
            force_sensing=force_sensing,
        )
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
    record = run_seed_episode(
        job.seed,
        job.ranges,
        pneumatics=job.pneumatics,
        max_time_s=job.max_time_s,
        stop=_STOP,
        grasp_mode=job.grasp_mode,
        harm=job.harm,
        force_sensing=job.force_sensing,
    )
    record["index"] = job.index
    record["attempts"] = job.attempt
    return record


def error_record(job: EpisodeJob, message: str) -> dict[str, Any]:
    """The record of an episode that raised instead of finishing (kept, outcome ``error``)."""
    task = random_task(job.seed, job.ranges, pneumatics=job.pneumatics, harm=job.harm)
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
