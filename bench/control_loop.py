"""Benchmark: a 10 Hz control loop over the virtual firmwares, paced by monotonic deadlines.

Every step is ``read`` (M114 on the gantry, the carriage from its stepper counts, and one
pressure frame on the regulator, in parallel), a command (a smooth path in x, y, z and a
closure sweep, like the motor layer's lagged outputs), ``send`` (G1 + a muscle set-point)
and ``advance``; then the loop sleeps to the next deadline. The virtual gantry answers
each command after 12 ms; after the loop, 50 settled queries (M400 + M114, what homing and
bring-up use) are timed against the ~25 ms of the authors' rig. The firmwares run in
their own process (``grasper virtual-rig``), as real boards would; ``--in-process`` serves
them from a thread of this process instead. The same pacing without any I/O is measured
first: it is this machine's own timer and scheduling jitter, the floor for the loop's
figure.

    .venv/bin/python -m bench.control_loop [--duration 120] [--json out.json] [--in-process]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import itertools
import json
import math
import signal
import statistics
import subprocess
import sys
import time
from collections.abc import Awaitable, Callable, Iterator
from pathlib import Path

from devices.hardware_rig import HardwareRig
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware

PERIOD_S = 0.1


def percentile(values: list[float], q: float) -> float:
    ordered = sorted(values)
    index = min(len(ordered) - 1, max(0, math.ceil(q * len(ordered)) - 1))
    return ordered[index]


async def paced(duration_s: float, step: Callable[[int], Awaitable[None]]) -> dict[str, float]:
    """Run ``step`` every PERIOD_S on monotonic deadlines; report period errors and overruns."""
    starts: list[float] = []
    work: list[float] = []
    overruns = 0
    t0 = time.monotonic()
    deadline = t0
    i = 0
    while deadline - t0 < duration_s:
        delay = deadline - time.monotonic()
        if delay > 0:
            await asyncio.sleep(delay)
        begin = time.monotonic()
        starts.append(begin)
        await step(i)
        work.append(time.monotonic() - begin)
        i += 1
        deadline += PERIOD_S
        if time.monotonic() > deadline:
            overruns += 1
            deadline = time.monotonic()  # do not burst to catch up
    errors = [abs((b - a) - PERIOD_S) * 1000 for a, b in itertools.pairwise(starts)]
    return {
        "steps": float(len(starts)),
        "period_error_p50_ms": statistics.median(errors),
        "period_error_p99_ms": percentile(errors, 0.99),
        "period_error_max_ms": max(errors),
        "periods_within_5ms_pct": 100.0 * sum(e <= 5.0 for e in errors) / len(errors),
        "work_p50_ms": statistics.median(work) * 1000,
        "work_p99_ms": percentile(work, 0.99) * 1000,
        "overruns": float(overruns),
    }


async def no_io_baseline(duration_s: float) -> dict[str, float]:
    async def nothing(_: int) -> None:
        return None

    return await paced(duration_s, nothing)


@contextlib.contextmanager
def virtual_ports(in_process: bool) -> Iterator[tuple[str, str]]:
    """The virtual firmwares in their own process (like real boards), or on a thread here."""
    if in_process:
        with VirtualHardware() as hw:
            yield hw.ports.gantry, hw.ports.regulator
        return
    grasper = str(Path(sys.executable).parent / "grasper")
    process = subprocess.Popen(
        [grasper, "virtual-rig", "--latency-ms", "12"], stdout=subprocess.PIPE, text=True
    )
    try:
        assert process.stdout is not None
        ports = json.loads(process.stdout.readline())
        yield ports["gantry"], ports["regulator"]
    finally:
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=10)


async def rig_loop(duration_s: float, in_process: bool) -> dict[str, float]:
    with virtual_ports(in_process) as (gantry_port, regulator_port):
        rig = HardwareRig.from_ports(gantry_port, regulator_port, kind="virtual")
        await rig.connect()
        queries: list[float] = []

        async def step(i: int) -> None:
            t = i * PERIOD_S
            await rig.read()
            command = Command(
                0.10 * math.sin(0.4 * t),
                0.10 * math.cos(0.3 * t),
                -0.40 + 0.02 * math.sin(0.2 * t),
                9.5 + 9.5 * math.sin(0.5 * t),
            )
            await rig.send(command)
            await rig.advance(PERIOD_S)

        result = await paced(duration_s, step)
        for _ in range(50):
            begin = time.monotonic()
            await rig.gantry.settled_position()
            queries.append((time.monotonic() - begin) * 1000)
        result["gantry_retransmissions"] = float(rig.gantry.stats["retransmissions"])
        await rig.close()
    result["m400_m114_p50_ms"] = statistics.median(queries)
    return result


async def main(duration_s: float, in_process: bool) -> dict[str, dict[str, float]]:
    return {
        "no_io_baseline": await no_io_baseline(min(duration_s, 60.0)),
        "virtual_rig_loop": await rig_loop(duration_s, in_process),
    }


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=120.0, help="seconds of loop")
    parser.add_argument("--json", help="also write the results to this file")
    parser.add_argument(
        "--in-process", action="store_true", help="serve the firmwares from a thread here"
    )
    args = parser.parse_args()
    results = asyncio.run(main(args.duration, args.in_process))
    text = json.dumps(results, indent=2)
    print(text)
    if args.json:
        with open(args.json, "w") as handle:
            handle.write(text + "\n")
