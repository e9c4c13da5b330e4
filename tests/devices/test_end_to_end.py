"""A paper object picked and placed over the virtual rig backed by the PyBullet world.

Every byte of the hardware path is exercised (G-code lines, checksums, M114's stepper
counts, the regulator's binary frames, the pressure force proxy) against physics, in real
time, and the trial is compared with a pure-simulation episode of the same controller, as
the paper compares its physical rig with its simulation (Fig. 9). The object is the Fig. 8
(ii) cylinder. The paper's 39 mm cube, the smallest size the jaws grip, is gripped over
this rig too (``python -m bench.virtual_rig --object cube``), but only while the real-time
loop keeps its pace: on a CPU-starved machine the late steps let the jaws meet it during
the descent (docs/benchmarks.md, "Hardware loop"), and a suite must not fail on the load
of the machine that runs it.
"""

from __future__ import annotations

import math

import pytest

from controllers import GrasperController
from devices.frame import GantryFrame
from devices.hardware_rig import HardwareRig
from devices.marlin.virtual import VirtualMarlinSettings
from devices.virtual_hardware import VirtualHardware
from server.pacing import DeadlinePacer
from sim.episode import EpisodeResult, run_episode
from sim.objects import preset
from sim.rig import SimRig
from sim.task import TaskSpec
from sim.virtual_world import SimWorld


def durations(result: EpisodeResult) -> dict[str, float]:
    return {p.roman: round(p.end_s - p.start_s, 1) for p in result.phases}


@pytest.mark.slow
@pytest.mark.timeout(240)
async def test_pick_and_place_over_the_virtual_rig_matches_the_simulation() -> None:
    controller = GrasperController.load()
    task = TaskSpec(object=preset("fig8-ii"))
    sim_rig = SimRig(task)
    pure = await run_episode(sim_rig, controller, task)
    await sim_rig.close()
    assert pure.success, pure.reason

    world = SimWorld(task)
    start = GantryFrame().to_mm(task.start_position)
    settings = VirtualMarlinSettings(start_mm=start, home_mm=start)
    with VirtualHardware(world, gantry=settings) as hw:
        rig = HardwareRig.from_ports(
            hw.ports.gantry,
            hw.ports.regulator,
            kind="virtual",
        )
        await rig.connect()
        virtual = await run_episode(
            rig, controller, task, pace=DeadlinePacer(0.1).wait, max_time_s=180.0, settle_s=0.0
        )
        await rig.close()
        placed = world.object_position()
    world.close()

    assert virtual.success, virtual.reason
    assert [p.roman for p in virtual.phases] == [p.roman for p in pure.phases]
    tx, ty, _ = task.target_position
    assert math.hypot(placed[0] - tx, placed[1] - ty) < 0.01
    assert virtual.max_jaw_force_n > 15.0  # the proxy saw the grip through the pressures
    print(
        f"\npure sim {pure.sim_time_s:.1f} s {durations(pure)}"
        f"\nvirtual rig {virtual.sim_time_s:.1f} s {durations(virtual)}"
        f"\ngantry commands {len(hw.gantry.executed)}, regulator frames"
        f" {len(hw.regulator.executed)}"
    )
