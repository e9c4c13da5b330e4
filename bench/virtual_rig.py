"""A paper object picked and placed over the virtual rig, repeated: how often, and where it is met.

    .venv/bin/python -m bench.virtual_rig                      # the paper's cube, 3 runs
    .venv/bin/python -m bench.virtual_rig --object fig8-ii --runs 5 --json out.json
    .venv/bin/python -m bench.virtual_rig --acceleration       # Marlin's ramps (a real board)

Each run is the hardware path end to end in real time (G-code and regulator frames over
pseudo-terminals to the virtual firmwares, backed by ``sim.SimWorld``), as
``tests/devices/test_end_to_end.py`` runs it once. Per run it reports the outcome and the
two figures that decide a grip of the smallest objects: how far above its final height the
grasper still was when a jaw first touched (0 once the descent ended first; the hardware
path reads the carriage from M114's stepper counts and descends up to 0.5 mm per control
step), and how far the object had been pushed off the grasper's axis by the end of phase
III. It also counts the steps that overran their 0.1 s deadline by more than 5 ms:
the virtual firmwares run in real time, so a loaded machine changes the physics they see.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import logging
import math
from pathlib import Path
from typing import Any

from controllers import GrasperController
from devices.frame import GantryFrame
from devices.hardware_rig import HardwareRig
from devices.marlin.virtual import VirtualMarlinSettings
from devices.virtual_hardware import VirtualHardware
from server.pacing import DeadlinePacer
from sim.episode import StepRecord, run_episode
from sim.objects import preset
from sim.task import TaskSpec
from sim.virtual_world import SimWorld

CLOSE_GRASPER = 3


async def one_run(object_name: str, max_time_s: float, acceleration: bool) -> dict[str, Any]:
    controller = GrasperController.load()
    task = TaskSpec(object=preset(object_name))
    world = SimWorld(task)
    scene = world.scene
    seen: dict[str, float] = {}

    def watch(step: StepRecord) -> None:
        carriage, obj = scene.carriage_position(), scene.object_position()
        if "touch_above_mm" not in seen and max(scene.jaw_state().forces_n) > 0.0:
            seen["touch_above_mm"] = (carriage[2] - step.motor[2]) * 1000.0
        if step.phase == CLOSE_GRASPER:
            seen["off_axis_mm"] = math.hypot(carriage[0] - obj[0], carriage[1] - obj[1]) * 1000.0

    start = GantryFrame().to_mm(task.start_position)
    settings = VirtualMarlinSettings(start_mm=start, home_mm=start, acceleration=acceleration)
    with VirtualHardware(world, gantry=settings) as hw:
        rig = HardwareRig.from_ports(hw.ports.gantry, hw.ports.regulator, kind="virtual")
        await rig.connect()
        pacer = DeadlinePacer(0.1)
        result = await run_episode(
            rig, controller, task, pace=pacer.wait, max_time_s=max_time_s,
            settle_s=0.0, on_step=watch, keep_steps=False,
        )  # fmt: skip
        await rig.close()
    world.close()
    phase_iii = [p for p in result.phases if p.phase == CLOSE_GRASPER]
    return {
        "success": result.success,
        "reason": result.reason,
        "sim_time_s": round(result.sim_time_s, 1),
        "phase_iii_s": round(phase_iii[0].end_s - phase_iii[0].start_s, 1) if phase_iii else None,
        "touch_above_mm": round(seen.get("touch_above_mm", math.nan), 2),
        "off_axis_mm": round(seen.get("off_axis_mm", math.nan), 2),
        "overruns": pacer.overruns,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--object", default="cube", help="an object preset (default: cube)")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--max-time", type=float, default=180.0, help="per run, seconds")
    parser.add_argument("--json", type=Path, help="also write the runs to this file")
    parser.add_argument(
        "--acceleration", action="store_true", help="the virtual planner ramps as Marlin's does"
    )
    args = parser.parse_args()
    logging.getLogger("server.pacing").setLevel(logging.ERROR)  # counted per run instead
    runs = []
    for k in range(args.runs):
        run = asyncio.run(one_run(args.object, args.max_time, args.acceleration))
        runs.append(run)
        print(f"run {k + 1}/{args.runs}: {json.dumps(run)}", flush=True)
    wins = sum(r["success"] for r in runs)
    print(f"{args.object}: {wins} of {args.runs} succeeded over the virtual rig")
    if args.json:
        record = {"object": args.object, "acceleration": args.acceleration, "runs": runs}
        args.json.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
