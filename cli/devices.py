"""Bring-up tools: ``grasper virtual-rig``, ``grasper gantry ...``, ``grasper regulator ...``.

Every command prints JSON on stdout. Failures print ``{"error": <type>, "message": ...}``
on stderr and exit non-zero: 3 safety limit (nothing was sent), 4 not connected (port
missing or unplugged), 5 timeout, 6 halted, 7 preparation failed, 1 any other device
error. Opening a Marlin port resets most boards (DTR): the position is then unknown
until homed, hence ``move --home``.
"""

from __future__ import annotations

import asyncio
import json
import signal
import sys
import threading
from collections.abc import Awaitable, Callable, Coroutine
from typing import Annotated, Any, TypeVar

import typer

T = TypeVar("T")

gantry_app = typer.Typer(help="Marlin gantry bring-up: home, position, move, stop.")
regulator_app = typer.Typer(help="Pressure regulator bring-up: read, set, vent, prepare-jaws.")

PortOption = Annotated[str, typer.Option("--port", help="Serial device or pyserial URL.")]
BaudOption = Annotated[int, typer.Option("--baud", help="Baud rate.")]


def register(app: typer.Typer) -> None:
    app.command("virtual-rig")(virtual_rig)
    app.add_typer(gantry_app, name="gantry")
    app.add_typer(regulator_app, name="regulator")


def _emit(payload: dict[str, Any]) -> None:
    sys.stdout.write(json.dumps(payload) + "\n")
    sys.stdout.flush()


def _run(operation: Callable[[], Coroutine[Any, Any, dict[str, Any]]]) -> None:
    from devices import errors

    codes: list[tuple[type[errors.DeviceError], int]] = [
        (errors.SafetyLimitExceeded, 3),
        (errors.NotConnected, 4),
        (errors.DeviceTimeout, 5),
        (errors.DeviceHalted, 6),
        (errors.PreparationFailed, 7),
    ]
    try:
        _emit(asyncio.run(operation()))
    except errors.DeviceError as exc:
        message = {"error": type(exc).__name__, "message": str(exc)}
        sys.stderr.write(json.dumps(message) + "\n")
        code = next((c for kind, c in codes if isinstance(exc, kind)), 1)
        raise typer.Exit(code) from exc


def _xyz(position: tuple[float, float, float]) -> dict[str, float]:
    return {"x": position[0], "y": position[1], "z": position[2]}


# --- gantry ------------------------------------------------------------------------------

_gantry_options: dict[str, Any] = {}


@gantry_app.callback()
def gantry(port: PortOption, baud: BaudOption = 115200) -> None:
    """Talk to a Marlin gantry on PORT."""
    _gantry_options.update(port=port, baudrate=baud)


async def _with_gantry(action: Callable[[Any], Awaitable[T]]) -> T:
    from devices.marlin.driver import MarlinGantry

    driver = MarlinGantry(_gantry_options["port"], baudrate=_gantry_options["baudrate"])
    try:
        await driver.connect()
        return await action(driver)
    finally:
        await driver.close()


@gantry_app.command("home")
def gantry_home() -> None:
    """Home all axes (G28) and print the position reached."""

    async def go(driver: Any) -> dict[str, Any]:
        sent = await driver.home()
        return {"sent": sent, "position": _xyz(await driver.settled_position())}

    _run(lambda: _with_gantry(go))


@gantry_app.command("position")
def gantry_position() -> None:
    """Print the settled position in mm (M400 then M114)."""

    async def go(driver: Any) -> dict[str, Any]:
        return _xyz(await driver.settled_position())

    _run(lambda: _with_gantry(go))


@gantry_app.command("move")
def gantry_move(
    x: float,
    y: float,
    z: float,
    feed: Annotated[
        float | None, typer.Option("--feed", help="Feedrate F in mm/min (clipped to the limits).")
    ] = None,
    home: Annotated[bool, typer.Option("--home", help="Home (G28) before moving.")] = False,
) -> None:
    """Move to X Y Z (mm, absolute), wait for the move to end, print what was sent."""

    async def go(driver: Any) -> dict[str, Any]:
        if home:
            await driver.home()
        sent = await driver.move(x, y, z, None if feed is None else feed / 60.0)
        return {
            "sent": {
                "x": sent.x,
                "y": sent.y,
                "z": sent.z,
                "feed_mm_min": sent.feed_mm_min,
                "command": sent.command,
            },
            "position": _xyz(await driver.settled_position()),
        }

    _run(lambda: _with_gantry(go))


@gantry_app.command("stop")
def gantry_stop() -> None:
    """Quick stop (M410): abort planned moves (re-home afterwards)."""

    async def go(driver: Any) -> dict[str, Any]:
        return {"sent": await driver.quick_stop()}

    _run(lambda: _with_gantry(go))


# --- regulator ---------------------------------------------------------------------------

_regulator_options: dict[str, Any] = {}


@regulator_app.callback()
def regulator(port: PortOption, baud: BaudOption = 115200) -> None:
    """Talk to the four-port pressure regulator on PORT."""
    _regulator_options.update(port=port, baudrate=baud)


async def _with_regulator(action: Callable[[Any], Awaitable[T]]) -> T:
    from devices.regulator.driver import PneumaticRegulator

    driver = PneumaticRegulator(_regulator_options["port"], baudrate=_regulator_options["baudrate"])
    try:
        await driver.connect()
        return await action(driver)
    finally:
        await driver.close()


def _pressures(reading: Any) -> dict[str, float]:
    return {
        "muscle": reading.muscle,
        "jaw1": reading.jaws[0],
        "jaw2": reading.jaws[1],
        "jaw3": reading.jaws[2],
    }


def _sent(sent: Any) -> dict[str, Any]:
    from devices.regulator.protocol import Port

    return {
        "actions": {p.name.lower(): sent.command.actions[p].name for p in Port},
        "setpoints_psig": {
            p.name.lower(): sent.setpoint(p) for p in Port if sent.setpoint(p) is not None
        },
        "frame": sent.frame.hex(),
        "pressures": _pressures(sent.pressures),
    }


@regulator_app.command("read")
def regulator_read() -> None:
    """Print the four pressures (psig)."""

    async def go(driver: Any) -> dict[str, Any]:
        return _pressures(await driver.read())

    _run(lambda: _with_regulator(go))


@regulator_app.command("set")
def regulator_set(
    port_name: Annotated[str, typer.Argument(metavar="PORT_NAME", help="muscle, jaw1, jaw2, jaw3")],
    psi: float,
    hold: Annotated[
        bool, typer.Option("--hold", help="Hold the valves once the set-point is reached.")
    ] = False,
) -> None:
    """Regulate one port to PSI (within the driver's pressure limits)."""
    from devices.regulator.protocol import port_of

    try:
        port = port_of(port_name)
    except (KeyError, ValueError) as exc:
        raise typer.BadParameter(
            f"unknown port {port_name!r}: use muscle, jaw1, jaw2 or jaw3"
        ) from exc

    async def go(driver: Any) -> dict[str, Any]:
        return _sent(await driver.set_pressure(port, psi, hold_at_setpoint=hold))

    _run(lambda: _with_regulator(go))


@regulator_app.command("vent")
def regulator_vent() -> None:
    """Open every port to atmosphere."""

    async def go(driver: Any) -> dict[str, Any]:
        return _sent(await driver.vent())

    _run(lambda: _with_regulator(go))


@regulator_app.command("prepare-jaws")
def regulator_prepare_jaws(
    timeout: Annotated[float, typer.Option(help="Seconds to wait for the jaws to settle.")] = 10.0,
) -> None:
    """Inflate the jaws to 1 psig, wait until all are within 0.050 psig, hold them."""

    async def go(driver: Any) -> dict[str, Any]:
        return {"held": _pressures(await driver.prepare_jaws(timeout_s=timeout))}

    _run(lambda: _with_regulator(go))


# --- virtual rig -------------------------------------------------------------------------


def virtual_rig(
    world: Annotated[str, typer.Option(help="'empty' (no contact) or 'sim' (PyBullet task).")] = (
        "empty"
    ),
    fault: Annotated[
        list[str] | None,
        typer.Option(help="Fault armed at start, e.g. gantry.drop_ok=2 (repeatable)."),
    ] = None,
    latency_ms: Annotated[float, typer.Option(help="Gantry command turnaround (ms).")] = 12.0,
    seed: Annotated[int, typer.Option(help="Seed of the sensor noise and fault bytes.")] = 0,
) -> None:
    """Serve a virtual gantry and regulator on pseudo-terminals until interrupted.

    Prints {"gantry": PATH, "regulator": PATH}. Faults can be armed at run time by writing
    lines such as ``gantry.drop_ok=2``, ``gantry.board_reset``, ``regulator.leak=jaw2`` or
    ``clear`` to stdin; each is acknowledged with a JSON line.
    """
    from devices.errors import ConfigurationError, DeviceError
    from devices.frame import GantryFrame
    from devices.marlin.virtual import VirtualMarlinSettings
    from devices.regulator.virtual import VirtualRegulatorSettings
    from devices.virtual_hardware import VirtualHardware
    from devices.world import EmptyWorld, VirtualWorld

    marlin = VirtualMarlinSettings(latency_s=latency_ms / 1000.0, seed=seed)
    the_world: VirtualWorld
    if world == "empty":
        the_world = EmptyWorld()
    elif world == "sim":
        from sim.virtual_world import SimWorld

        sim_world = SimWorld()
        start = GantryFrame().to_mm(sim_world.task.start_position)
        # The virtual board homes to the task's start so a homing rig begins each trial there.
        marlin = VirtualMarlinSettings(
            latency_s=latency_ms / 1000.0, seed=seed, start_mm=start, home_mm=start
        )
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
    _emit(hardware.ports.as_dict())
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
            _emit({"fault": spec, "armed": True})
        except ConfigurationError as exc:
            _emit({"fault": spec, "armed": False, "message": str(exc)})
