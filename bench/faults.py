"""Benchmark: how fast the hardware rig reacts to device faults, with the real boards' defaults.

A ``HardwareRig`` over the virtual firmwares (default settings: 12 ms gantry turnaround,
busy every 2 s; Marlin deadlines from ``MarlinTimeouts()``, 0.5 s regulator replies) runs
control steps until a fault is injected at run time; the figure is the time from the
injection to the rig being safe (the failing step has raised and the stop has run):

* ``gantry_silent``: the board stops answering (``gantry.silent``).
* ``regulator_silent``: the regulator stops answering (``regulator.silent``).
* ``muscle_over_pressure``: the muscle reads 20 psig (``regulator.over_pressure=muscle``).
* ``estop_gantry_hung``: ``stop()`` called while the gantry is silent and a step waits on it
  (the figure is how long ``stop`` takes).

    .venv/bin/python -m bench.faults [--repeat 5] [--json out.json]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import statistics
import time
from pathlib import Path

from devices.errors import DeviceError
from devices.hardware_rig import HardwareRig
from devices.regulator.protocol import Action, Port
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware

FAULTS = {
    "gantry_silent": "gantry.silent",
    "regulator_silent": "regulator.silent",
    "muscle_over_pressure": "regulator.over_pressure=muscle",
}


async def _step(rig: HardwareRig) -> None:
    obs = await rig.read()
    x, y, z = obs.grasper
    await rig.send(Command(x + 0.005, y, z, 0.0))


async def _until_safe(fault: str) -> float:
    """Seconds from injecting ``fault`` to the rig having raised and made itself safe."""
    with VirtualHardware() as hw:
        rig = HardwareRig.from_ports(hw.ports.gantry, hw.ports.regulator, kind="virtual")
        await rig.connect()
        for _ in range(5):
            await _step(rig)
        hw.inject(fault)
        t0 = time.monotonic()
        with contextlib.suppress(DeviceError):
            for _ in range(200):
                await _step(rig)
        elapsed = time.monotonic() - t0
        assert hw.regulator.action(Port.MUSCLE) == Action.OPEN, "the muscle was not vented"
        await rig.close()
    return elapsed


async def _estop_while_hung() -> float:
    with VirtualHardware() as hw:
        rig = HardwareRig.from_ports(hw.ports.gantry, hw.ports.regulator, kind="virtual")
        await rig.connect()
        await _step(rig)
        hw.inject("gantry.silent")
        stepping = asyncio.ensure_future(_step(rig))
        await asyncio.sleep(0.2)
        t0 = time.monotonic()
        await rig.stop()
        elapsed = time.monotonic() - t0
        with contextlib.suppress(DeviceError):
            await stepping
        await rig.close()
    return elapsed


async def measure(repeat: int) -> dict[str, dict[str, float]]:
    runs: dict[str, list[float]] = {name: [] for name in (*FAULTS, "estop_gantry_hung")}
    for _ in range(repeat):
        for name, fault in FAULTS.items():
            runs[name].append(await _until_safe(fault))
        runs["estop_gantry_hung"].append(await _estop_while_hung())
    return {
        name: {"median_s": statistics.median(v), "max_s": max(v), "runs": len(v)}
        for name, v in runs.items()
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    figures = asyncio.run(measure(args.repeat))
    for name, f in figures.items():
        print(f"{name:22} median {f['median_s']:.3f} s  max {f['max_s']:.3f} s  ({f['runs']} runs)")
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2))


if __name__ == "__main__":
    main()
