"""Bring-up tools: ``grasper gantry ...``, ``grasper regulator ...`` (and ``virtual-rig``).

Every command prints JSON on stdout. Failures print ``{"error": <type>, "message": ...,
"after": [what was done to leave the device safe]}`` on stderr and exit non-zero: 3 safety
limit (nothing was sent), 4 not connected (port missing or unplugged), 5 timeout, 6 halted,
7 preparation failed, 1 any other device error. Opening a Marlin port resets most boards
(DTR): the position is then unknown until homed, hence ``move --home``.

What each command leaves behind: the gantry commands leave the carriage stopped where the
command ended (after a fault: quick-stopped, M410). ``regulator read`` changes nothing;
``vent`` leaves every port open; ``prepare-jaws`` leaves the jaws held at 1 psig (what a
trial expects); ``set`` vents its port again after ``--wait`` unless ``--keep`` is given
(then the port keeps regulating, or holds with ``--hold``). After any fault every port is
vented.
"""

from __future__ import annotations

import asyncio
import json
import sys
from collections.abc import Awaitable, Callable, Coroutine
from typing import Annotated, Any, TypeVar

import typer

T = TypeVar("T")

gantry_app = typer.Typer(help="Marlin gantry bring-up: home, position, move, stop.")
regulator_app = typer.Typer(help="Pressure regulator bring-up: read, set, vent, prepare-jaws.")

SAFE_TIMEOUT_S = 3.0
"""How long a command waits for the device to confirm it was left safe after a fault."""

PortOption = Annotated[
    str,
    typer.Option(
        "--port", help="Serial device, udev symlink, serial:<USB serial number> or pyserial URL."
    ),
]
BaudOption = Annotated[int, typer.Option("--baud", help="Baud rate.")]


def register(app: typer.Typer) -> None:
    from cli.devices_list import devices_app
    from cli.virtual_rig import virtual_rig

    app.command("virtual-rig")(virtual_rig)
    app.add_typer(devices_app, name="devices")
    app.add_typer(gantry_app, name="gantry")
    app.add_typer(regulator_app, name="regulator")


def emit(payload: dict[str, Any]) -> None:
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
        emit(asyncio.run(operation()))
    except errors.DeviceError as exc:
        message = {
            "error": type(exc).__name__,
            "message": str(exc),
            "after": getattr(exc, "__notes__", []),
        }
        sys.stderr.write(json.dumps(message) + "\n")
        code = next((c for kind, c in codes if isinstance(exc, kind)), 1)
        raise typer.Exit(code) from exc


async def _leave_safe(
    failure: Exception, make_safe: Callable[[], Awaitable[object]], done: str
) -> None:
    """After a fault: make the device safe (bounded) and note on the error what was done."""
    from devices.errors import DeviceError

    try:
        await asyncio.wait_for(make_safe(), timeout=SAFE_TIMEOUT_S)
        failure.add_note(done)
    except (DeviceError, TimeoutError) as exc:
        failure.add_note(f"not done ({done}): {exc}")


def _xyz(position: tuple[float, float, float]) -> dict[str, float]:
    return {"x": position[0], "y": position[1], "z": position[2]}


# --- gantry ------------------------------------------------------------------------------

_gantry_options: dict[str, Any] = {}


@gantry_app.callback()
def gantry(port: PortOption, baud: BaudOption = 115200) -> None:
    """Talk to a Marlin gantry on PORT."""
    _gantry_options.update(port=port, baudrate=baud)


async def _with_gantry(action: Callable[[Any], Awaitable[T]]) -> T:
    from devices.errors import DeviceError
    from devices.marlin.driver import MarlinGantry

    driver = MarlinGantry(_gantry_options["port"], baudrate=_gantry_options["baudrate"])
    try:
        await driver.connect()
        return await action(driver)
    except DeviceError as exc:
        if driver.connected:
            await _leave_safe(exc, driver.quick_stop, "gantry quick-stopped (M410)")
        raise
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


@gantry_app.command("info")
def gantry_info() -> None:
    """Print what M115 said (firmware, the dialect spoken to it, capabilities); no motion."""

    async def go(driver: Any) -> dict[str, Any]:
        from devices.marlin.lines import identify_firmware

        caps = driver.capabilities
        identity = identify_firmware(caps.firmware)
        return {
            "firmware": caps.firmware,
            "dialect": identity.dialect,
            "known": identity.known,
            "summary": identity.describe(),
            "capabilities": sorted(name for name, on in caps.flags.items() if on),
        }

    _run(lambda: _with_gantry(go))


# --- regulator ---------------------------------------------------------------------------

_regulator_options: dict[str, Any] = {}


@regulator_app.callback()
def regulator(port: PortOption, baud: BaudOption = 115200) -> None:
    """Talk to the four-port pressure regulator on PORT."""
    _regulator_options.update(port=port, baudrate=baud)


async def _with_regulator(action: Callable[[Any], Awaitable[T]]) -> T:
    from devices.errors import DeviceError
    from devices.regulator.driver import PneumaticRegulator

    driver = PneumaticRegulator(_regulator_options["port"], baudrate=_regulator_options["baudrate"])
    try:
        await driver.connect()
        return await action(driver)
    except DeviceError as exc:
        if driver.connected:
            await _leave_safe(exc, driver.vent, "every port vented")
        raise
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
    wait: Annotated[
        float, typer.Option("--wait", min=0.0, max=60.0, help="Seconds to regulate and read.")
    ] = 1.0,
    keep: Annotated[
        bool,
        typer.Option("--keep", help="Leave the port regulating (or holding, with --hold) on exit."),
    ] = False,
) -> None:
    """Regulate one port to PSI (within the driver's pressure limits) for --wait seconds,
    print the last reading, then vent that port again unless --keep is given."""
    from devices.regulator.protocol import port_of

    try:
        port = port_of(port_name)
    except (KeyError, ValueError) as exc:
        raise typer.BadParameter(
            f"unknown port {port_name!r}: use muscle, jaw1, jaw2 or jaw3"
        ) from exc

    async def go(driver: Any) -> dict[str, Any]:
        sent = _sent(await driver.set_pressure(port, psi, hold_at_setpoint=hold))
        await asyncio.sleep(wait)
        reading = _pressures(await driver.read())
        if keep:
            left = "holding" if hold else "regulating"
        else:
            await driver.vent([port])
            left = "vented"
        return {**sent, "reading": reading, "left": left}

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
