"""Centring closes the loop in PyBullet on the fragile sphere regrasp used to crush.

Seed 336614359 of ``grasper sim --sweep --fragile --seed 0``: a 166 g sphere of crush
force 13.2 N standing 0.9 mm off the grasper's axis (the placement jitter). Without
centring, jaws 1 and 3 pinch it while jaw 2 stays short and the staged squeeze crushes it
(docs/benchmarks.md); with it the gantry follows the jaws' net push until the three
forces balance.
"""

from __future__ import annotations

import math

import pytest

from controllers import GrasperController
from controllers.centring import OFFSETS
from controllers.grasp_modes import GraspMode
from sim.episode import EpisodeResult, run_episode
from sim.rig import SimRig
from sim.sweep import FRAGILE_CRUSH_N, random_task

pytestmark = pytest.mark.slow
OFF_CENTRE_SEED = 336614359
OFFSET_NEURONS = [name for pair in OFFSETS.values() for name in pair]


async def _run(mode: GraspMode) -> EpisodeResult:
    task = random_task(OFF_CENTRE_SEED, harm=(FRAGILE_CRUSH_N, None))
    rig = SimRig(task)
    try:
        return await run_episode(rig, GrasperController.load(grasp_mode=mode), task)
    finally:
        await rig.close()


async def test_without_centring_the_off_centre_sphere_is_crushed() -> None:
    result = await _run(GraspMode("regrasp", centring_gain_mm_n_s=0.0))
    assert result.crushed and not result.success


async def test_centring_grips_the_off_centre_sphere_lightly_on_every_jaw() -> None:
    result = await _run(GraspMode("regrasp"))
    assert result.success, result.reason
    assert result.max_jaw_force_n < 6.5
    lift = next(s for s in result.steps if s.phase == 4)
    assert min(lift.jaw_forces) > 3.0
    # The grasper ends within 0.3 mm of the sphere's centre at the hand-over (0.9 mm before).
    x_g, y_g = lift.inputs[0], lift.inputs[1]
    assert lift.object_position is not None
    assert math.hypot(lift.object_position[0] - x_g, lift.object_position[1] - y_g) < 3e-4
    for step in result.steps:
        offsets = [step.activities[name] for name in OFFSET_NEURONS]
        if step.phase < 3 or step.phase > 4:
            assert max(offsets) < 1e-5, (step.t, step.phase, offsets)
