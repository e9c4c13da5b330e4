"""Randomised closed-loop sweeps of any controller, optionally with injected sensor noise.

The helper of ``bench/training_seeds.py`` and ``bench/noise.py``: episode ``i`` of a sweep
seeded ``s`` runs ``sim.sweep.random_task(episode_seeds(s, n)[i])``, the task of the same
episode of ``grasper sim --sweep n --seed s``, so controllers compared on one seed see the
same tasks. A controller is a weight set (version name or ``.npz`` path) or ``"reference"``
(``controllers.reference_controller``, the non-recurrent baseline). With noise, the rig is
a ``sim.noise.NoisyRig`` seeded by the episode's task seed, so every controller sees the
same noise stream on the same task. Episodes run on ``workers`` processes, each loading a
controller once.
"""

from __future__ import annotations

import asyncio
import multiprocessing
from dataclasses import dataclass
from typing import Any

from sim.noise import SensorNoise

NO_NOISE = SensorNoise()

REFERENCE = "reference"
_LOADED: dict[str, Any] = {}


@dataclass(frozen=True)
class Episode:
    controller: str
    seed: int
    noise: SensorNoise = NO_NOISE


def _controller(name: str) -> Any:
    if name not in _LOADED:
        from controllers import GrasperController
        from controllers.reference_controller import ReferenceController

        # strict=False: a trained set that misses its specification still runs, so the
        # closed loop of every seed is measured (the table reports its check).
        _LOADED[name] = (
            ReferenceController()
            if name == REFERENCE
            else GrasperController.load(name, strict=False)
        )
    return _LOADED[name]


def run_one(ep: Episode) -> dict[str, Any]:
    """One episode as ``{"seed", "success", "reason", "sim_time_s"}``."""
    from sim.episode import run_episode
    from sim.noise import NoisyRig
    from sim.rig import SimRig
    from sim.sweep import random_task

    task = random_task(ep.seed)
    noise = ep.noise
    controller = _controller(ep.controller)

    async def episode() -> tuple[Any, str | None]:
        plain = SimRig(task)
        rig = NoisyRig(plain, noise, ep.seed)
        try:
            result = await run_episode(rig, controller, task, keep_steps=False)
            reason = result.reason
            if reason is not None and reason.startswith(NOT_RESTING):
                # The runner judged the release on the (noisy) forces it was fed; judge it
                # on the true ones of the same final state instead.
                reason = _resting_failure(await plain.read(), task.target_position[2])
            return result, reason
        finally:
            await rig.close()

    result, reason = asyncio.run(episode())
    return {
        "seed": ep.seed,
        "success": reason is None,
        "reason": reason,
        "sim_time_s": result.sim_time_s,
    }


NOT_RESTING = "object not resting on the platform"


def _resting_failure(obs: Any, target_z: float) -> str | None:
    """The runner's resting check (``sim.episode``) on the true contact forces."""
    from sim.episode import REST_TOLERANCE_M

    forces = sum(obs.contact_forces)
    if abs(obs.object_position[2] - target_z) > REST_TOLERANCE_M or forces >= 0.5:
        return f"{NOT_RESTING} (true contact forces {forces:.1f} N)"
    return None


def run_episodes(episodes: list[Episode], workers: int) -> list[dict[str, Any]]:
    """Every episode's record, in the order given."""
    if workers <= 1:
        return [run_one(ep) for ep in episodes]
    with multiprocessing.get_context("spawn").Pool(workers) as pool:
        return pool.map(run_one, episodes, chunksize=4)


def sweep_episodes(controller: str, n: int, seed: int, **noise: float) -> list[Episode]:
    from sim.sweep import episode_seeds

    return [Episode(controller, s, SensorNoise(**noise)) for s in episode_seeds(seed, n)]


def success_rate(records: list[dict[str, Any]]) -> float:
    return sum(r["success"] for r in records) / max(len(records), 1)
