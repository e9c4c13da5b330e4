"""Sweep tasks that used to fail, replayed: each pins the physics that fixed its cause.

- 2115491239: a 59 mm cylinder that crept 9 mm off centre through the grip while carried
  (the contact solver's residual force at 20 iterations) and then leaned on an open jaw,
  so the release (phase VII) never ended;
- 863117762: a 39 x 44 mm box pinched by jaws 2 and 3 while jaw 1, the one that must
  travel furthest, was held at 14.5 N by the ring's coupling and phase III never ended.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest

from controllers import GrasperController
from sim.episode import EpisodeResult, StepRecord, run_episode
from sim.rig import SimRig
from sim.sweep import random_task

pytestmark = pytest.mark.slow
CARRY_PHASES = (4, 5, 6)
MAX_CREEP_M = 0.003
"""How far the object may move through the grip between the lift and the set-down."""


async def _replay(
    seed: int, controller: GrasperController, on_step: Callable[[StepRecord], None]
) -> EpisodeResult:
    task = random_task(seed)
    rig = SimRig(task)
    try:
        return await run_episode(rig, controller, task, max_time_s=60.0, on_step=on_step)
    finally:
        await rig.close()


async def test_a_carried_object_stays_put_in_the_grip_and_is_released(
    controller: GrasperController,
) -> None:
    offsets: list[tuple[float, float]] = []

    def on_step(step: StepRecord) -> None:
        if step.phase in CARRY_PHASES and step.object_position is not None:
            x_g, y_g = step.inputs[0], step.inputs[1]
            offsets.append((step.object_position[0] - x_g, step.object_position[1] - y_g))

    result = await _replay(2115491239, controller, on_step)
    x0, y0 = offsets[0]
    creep = [math.hypot(x - x0, y - y0) for x, y in offsets]
    assert max(creep) < MAX_CREEP_M, f"the object crept {1000 * max(creep):.1f} mm in the grip"
    assert result.success, result.reason
    release = next(p for p in result.phases if p.roman == "VII")
    assert release.end_s - release.start_s < 10.0


async def test_the_jaw_that_travels_furthest_still_reaches_the_grip(
    controller: GrasperController,
) -> None:
    grips: list[tuple[float, float, float]] = []

    def on_step(step: StepRecord) -> None:
        if step.phase == 4 and not grips:
            grips.append(step.jaw_forces)

    result = await _replay(863117762, controller, on_step)
    assert result.success, result.reason
    assert grips and min(grips[0]) > 15.0, "phase IV starts with all three jaws above 15 N"
    closing = next(p for p in result.phases if p.roman == "III")
    assert closing.end_s - closing.start_s < 20.0
