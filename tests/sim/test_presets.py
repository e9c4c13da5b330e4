"""Every object preset, each in its own shape and mass, completes the paper's task.

The Fig. 8 presets carry the paper's six masses (58, 706, 328, 497, 62, 62.9 g); their
shapes and sizes are ours. Each must pass phases I..IX and end on the target under both
force-sensing options: the simulated contact force and the hardware's pressure proxy.
"""

from __future__ import annotations

import math

import pytest

from controllers import GrasperController
from sim.episode import run_episode
from sim.objects import PRESETS, preset
from sim.rig import ForceSensing, SimRig
from sim.task import TaskSpec

FIG8_MASSES_G = {"fig8-i": 58, "fig8-ii": 706, "fig8-iii": 328, "fig8-iv": 497, "fig8-v": 62,
                 "fig8-vi": 62.9}  # fmt: skip


def test_the_fig8_presets_carry_the_papers_masses() -> None:
    assert {n: round(PRESETS[n].mass_kg * 1000, 1) for n in FIG8_MASSES_G} == FIG8_MASSES_G


@pytest.mark.slow
@pytest.mark.parametrize("sensing", ["contact", "proxy"])
@pytest.mark.parametrize("name", sorted(PRESETS))
async def test_every_preset_succeeds_in_its_own_shape(
    name: str, sensing: ForceSensing, controller: GrasperController
) -> None:
    task = TaskSpec(object=preset(name))
    rig = SimRig(task, force_sensing=sensing)
    try:
        result = await run_episode(rig, controller, task)
    finally:
        await rig.close()
    assert result.success, f"{name} ({sensing}): {result.reason}"
    assert [p.roman for p in result.phases][-1] == "IX"
    assert result.final_object_position is not None
    fx, fy, _ = result.final_object_position
    assert math.hypot(fx - task.target_position[0], fy - task.target_position[1]) < 0.01
