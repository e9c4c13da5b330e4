"""``grasper virtual-rig``: both virtual firmwares on pseudo-terminals, faults from stdin."""

from __future__ import annotations

import json
import signal
import sys
import threading
from dataclasses import replace
from typing import Annotated, Any

import typer

from cli.devices import emit


def virtual_rig(
    world: Annotated[str, typer.Option(help="'empty' (no contact) or 'sim' (PyBullet task).")] = (
        "empty"
    ),
    fault: Annotated[
        list[str] | None,
        typer.Option(help="Fault armed at start, e.g. gantry.drop_ok=2 (repeatable)."),
    ] = None,
    latency_ms: Annotated[float, typer.Option(help="Gantry command turnaround (ms).")] = 12.0,
    dialect: Annotated[
        str, typer.Option(help="Reply dialect: marlin2, ok_position, terse or rs.")
    ] = "marlin2",
    seed: Annotated[int, typer.Option(help="Seed of the sensor noise and fault bytes.")] = 0,
    acceleration: Annotated[
        bool, typer.Option(help="Plan moves with Marlin 2.x's default acceleration ramps.")
    ] = False,
    firmware_name: Annotated[
        str, typer.Option(help="M115's FIRMWARE_NAME ('': M115 is an unknown command).")
    ] = "Marlin 2.0.9.3 (virtual)",
) -> None:
    """Serve a virtual gantry and regulator on pseudo-terminals until interrupted.

    Prints {"gantry": PATH, "regulator": PATH}. Faults can be armed at run time by writing
    lines such as ``gantry.drop_ok=2``, ``gantry.board_reset``, ``regulator.leak=jaw2`` or
    ``clear`` to stdin; each is acknowledged with a JSON line.
    """
    from devices.errors import ConfigurationError, DeviceError
    from devices.frame import GantryFrame
    from devices.marlin.virtual import VirtualMarlinSettings
    from devices.marlin.virtual_settings import DIALECTS
    from devices.regulator.virtual import VirtualRegulatorSettings
    from devices.virtual_hardware import VirtualHardware
    from devices.world import EmptyWorld, VirtualWorld

    if dialect not in DIALECTS:
        raise typer.BadParameter(f"unknown dialect {dialect!r}: use {', '.join(sorted(DIALECTS))}")
    words = DIALECTS[dialect]
    marlin = VirtualMarlinSettings(
        latency_s=latency_ms / 1000.0,
        seed=seed,
        dialect=words,
        acceleration=acceleration,
        firmware_name=firmware_name,
    )
    the_world: VirtualWorld
    if world == "empty":
        the_world = EmptyWorld()
    elif world == "sim":
        from sim.virtual_world import SimWorld

        sim_world = SimWorld()
        start = GantryFrame().to_mm(sim_world.task.start_position)
        # The virtual board homes to the task's start so a homing rig begins each trial there.
        marlin = replace(marlin, start_mm=start, home_mm=start)
        the_world = sim_world
    else:
        raise typer.BadParameter(f"unknown world {world!r}: use 'empty' or 'sim'")
    hardware = VirtualHardware(
        the_world, gantry=marlin, regulator=VirtualRegulatorSettings(seed=seed)
    )
    try:
        for spec in fault or []:
            hardware.inject(spec)
    except ConfigurationError as exc:
        raise typer.BadParameter(str(exc)) from exc
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    hardware.start()
    emit(hardware.ports.as_dict())
    threading.Thread(target=_serve_fault_lines, args=(hardware,), daemon=True).start()
    try:
        while not stop.wait(0.2) and hardware.running:
            pass
    finally:
        try:
            hardware.stop()
        except DeviceError as exc:
            sys.stderr.write(json.dumps({"error": "VirtualHardware", "message": str(exc)}) + "\n")
            raise typer.Exit(1) from exc


def _serve_fault_lines(hardware: Any) -> None:
    from devices.errors import ConfigurationError

    for line in sys.stdin:
        spec = line.strip()
        if not spec:
            continue
        try:
            hardware.inject(spec)
            emit({"fault": spec, "armed": True})
        except ConfigurationError as exc:
            emit({"fault": spec, "armed": False, "message": str(exc)})
