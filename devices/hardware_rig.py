"""``HardwareRig``: the Marlin gantry and the pressure regulator as one ``Rig``.

The same class drives the physical rig (kind "hardware") and the virtual firmwares (kind
"virtual"): only the ports differ. Units are converted here: Marlin millimetres to the
controller's metres through ``GantryFrame``; jaw pressures to forces through one
``ForceProxy`` per jaw whose baseline is the pressure measured when the jaw was held
(the paper's proxy uses 1 psig; the measured hold is closer to each jaw's truth); the
muscle's pressure to its radial contraction through the calibration's inverse.

``read`` takes the carriage's position from M114's stepper counts
(``MarlinGantry.carriage_position``: no M400, so it never waits on motion), so each step's
move may take the whole control period and moves queue in Marlin's planner. ``send``
clips to the workspace and then, per axis, to within one period's travel at the axis
speed limit of the position the last ``read`` measured (not of the last target): however
far the controller asks, the carriage is never commanded further than one period ahead of
where it was seen, and on a path that does not turn back no axis has more than one
period of travel queued (a quick stop, M410, drops whatever is queued). ``connect`` reads
the settled position (M400, homing) and refuses a gantry whose counts it cannot use
(``ProtocolError``). ``read`` and ``send`` each finish within the control period plus
``step_margin_s`` or fail with ``DeviceTimeout`` naming the device that did not answer.
Every reading passes the pneumatic watchdogs (over-pressure, leak, stuck valve:
``devices.regulator.watchdogs``).

On any failure (a refusal because the rig was stopped, ``StopLatched``, is none) the
rig makes itself safe (gantry quick-stopped, muscle and any faulty
port vented, jaws held) and re-raises the typed error. ``stop`` latches both drivers
first, so that from then until ``connect`` nothing that moves or adds air is sent, and
runs once per connection: later calls return at once (or re-raise the first fault if the
stop could not reach a device). The clock (``Observation.t``) restarts at ``connect``
and at ``start_clock``, which a trial calls at its start.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, field, replace
from typing import Any, TypeVar

from devices.bounded import both_within
from devices.calibration import ForceProxy, MuscleCalibration
from devices.errors import (
    DeviceError,
    DeviceTimeout,
    NotConnected,
    PneumaticFault,
    SafetyLimitExceeded,
    StopLatched,
)
from devices.frame import GantryFrame
from devices.marlin.driver import MarlinGantry
from devices.marlin.settings import GantryLimits, MarlinTimeouts
from devices.regulator.driver import PneumaticRegulator, PressureLimits
from devices.regulator.protocol import JAWS, Action, Port
from devices.regulator.watchdogs import PneumaticWatchdogs, WatchdogSettings
from devices.rig import DEFAULT_WORKSPACE, Command, Observation, RigDescription, RigKind, Workspace

Vec3 = tuple[float, float, float]
T = TypeVar("T")


@dataclass(frozen=True, slots=True)
class HardwareRigSettings:
    frame: GantryFrame = field(default_factory=GantryFrame)
    workspace: Workspace = DEFAULT_WORKSPACE
    max_speed_m_s: Vec3 = (0.3, 0.3, 0.005)
    control_period_s: float = 0.1
    move_fraction: float = 1.0
    """Share of a period's travel a step's target may lie from the measured position: a
    whole period (the read never waits on motion; below 1 the gantry moves slower than
    its limits)."""
    step_margin_s: float = 1.0
    """A read or a send may take the control period plus this; then ``DeviceTimeout``."""
    stop_timeout_s: float = 1.0
    """How long ``stop`` waits for each device to confirm (the stop itself goes out at once)."""
    home_on_connect: bool = True
    prepare_jaws_on_connect: bool = True
    jaw_target_psig: float = 1.0
    jaw_tolerance_psig: float = 0.05
    jaw_timeout_s: float = 10.0
    force_proxy: ForceProxy = field(default_factory=ForceProxy)
    watchdogs: WatchdogSettings = field(default_factory=WatchdogSettings)
    calibration: MuscleCalibration = field(default_factory=MuscleCalibration)
    name: str = "cr10-s5 + soft grasper"


class HardwareRig:
    def __init__(
        self,
        gantry: MarlinGantry,
        regulator: PneumaticRegulator,
        *,
        kind: RigKind = "hardware",
        settings: HardwareRigSettings | None = None,
    ) -> None:
        self.gantry = gantry
        self.regulator = regulator
        self.settings = settings or HardwareRigSettings()
        self._kind = kind
        self._proxies = [self.settings.force_proxy] * 3
        self._watchdogs = PneumaticWatchdogs(self.settings.watchdogs)
        self._opened = False
        self._position_m: Vec3 | None = None
        self._t0 = time.monotonic()
        self._stop: asyncio.Future[list[DeviceError]] | None = None
        """The one stop of this connection (its errors), once it has begun."""
        self._vent: tuple[Port, ...] = (Port.MUSCLE,)
        self.failure: DeviceError | None = None
        """The error that made the rig go safe, until the next ``connect``."""

    @classmethod
    def from_ports(
        cls,
        gantry_port: str,
        regulator_port: str,
        *,
        kind: RigKind = "hardware",
        settings: HardwareRigSettings | None = None,
        baudrate: int = 115200,
        gantry_limits: GantryLimits | None = None,
        gantry_timeouts: MarlinTimeouts | None = None,
        pressure_limits: PressureLimits | None = None,
        regulator_timeout_s: float = 0.5,
    ) -> HardwareRig:
        settings = settings or HardwareRigSettings()
        gantry = MarlinGantry(
            gantry_port, baudrate=baudrate, limits=gantry_limits, timeouts=gantry_timeouts
        )
        regulator = PneumaticRegulator(
            regulator_port,
            baudrate=baudrate,
            limits=pressure_limits,
            calibration=settings.calibration,
            reply_timeout_s=regulator_timeout_s,
        )
        return cls(gantry, regulator, kind=kind, settings=settings)

    @property
    def description(self) -> RigDescription:
        s = self.settings
        return RigDescription(
            kind=self._kind,
            name=s.name,
            workspace=s.workspace,
            max_speed_m_s=s.max_speed_m_s,
            control_period_s=s.control_period_s,
            realtime=True,
            details={
                "gantry_port": self.gantry.port,
                "regulator_port": self.regulator.port,
                "firmware": self.gantry.capabilities.firmware,
                "capabilities": " ".join(
                    sorted(k for k, on in self.gantry.capabilities.flags.items() if on)
                ),
                "muscle_calibration": s.calibration.profile_id,
            },
        )

    @property
    def connected(self) -> bool:
        return self.gantry.connected and self.regulator.connected and self.failure is None

    async def connect(self) -> None:
        self.failure = None
        self._stop = None
        self._vent = (Port.MUSCLE,)
        self._watchdogs.reset()
        await self._guard(self._connect)

    async def _connect(self) -> None:
        s = self.settings
        self._opened = True
        await self.gantry.connect()
        await self.regulator.connect()
        await self.regulator.vent([Port.MUSCLE])
        if s.home_on_connect:
            await self.gantry.home()
        if s.prepare_jaws_on_connect:
            held = await self.regulator.prepare_jaws(
                s.jaw_target_psig, tolerance_psig=s.jaw_tolerance_psig, timeout_s=s.jaw_timeout_s
            )
            self._proxies = [replace(s.force_proxy, baseline_psig=p) for p in held.jaws]
            self._watchdogs.hold_jaws(held.jaws)
        await self.gantry.settled_position()
        self._position_m = s.frame.to_m(await self.gantry.carriage_position())
        self.start_clock()

    def start_clock(self) -> None:
        """Restart ``Observation.t`` at 0 now (``connect`` does; so does each trial's start)."""
        self._t0 = time.monotonic()

    @property
    def _step_limit_s(self) -> float:
        return self.settings.control_period_s + self.settings.step_margin_s

    async def read(self) -> Observation:
        return await self._guard(self._read)

    async def _read(self) -> Observation:
        self._check_usable()
        position_mm, pressures = await both_within(
            (
                (f"the gantry on {self.gantry.port}", self.gantry.carriage_position()),
                (f"the regulator on {self.regulator.port}", self.regulator.read()),
            ),
            self._step_limit_s,
            "read",
        )
        self._watchdogs.check(pressures, time.monotonic())
        position = self.settings.frame.to_m(position_mm)
        self._position_m = position
        f1, f2, f3 = (
            proxy.force(p) for proxy, p in zip(self._proxies, pressures.jaws, strict=True)
        )
        return Observation(
            t=time.monotonic() - self._t0,
            grasper=position,
            jaw_forces=(f1, f2, f3),
            jaw_pressures=pressures.jaws,
            muscle_pressure=pressures.muscle,
            radial_contraction_mm=self.settings.calibration.contraction_for(pressures.muscle),
        )

    async def send(self, command: Command) -> Command:
        return await self._guard(lambda: self._send(command))

    async def _send(self, command: Command) -> Command:
        self._check_usable()
        if self._stop is not None:
            raise StopLatched("the rig was stopped; nothing was sent; reconnect to move again")
        values = (
            *command.position,
            command.radial_contraction_mm,
            command.muscle_pressure_psig or 0,
        )
        if not all(math.isfinite(v) for v in values):
            raise SafetyLimitExceeded(f"command {command} is not finite; nothing was sent")
        target = self._reachable(self.settings.workspace.clip(command.position))
        target_mm = self.gantry.limits.clip(self.settings.frame.to_mm(target))
        move, (contraction, psig) = await both_within(
            (
                (f"the gantry on {self.gantry.port}", self.gantry.move(*target_mm)),
                (f"the regulator on {self.regulator.port}", self._set_muscle(command)),
            ),
            self._step_limit_s,
            "send",
        )
        self._watchdogs.set_point(Port.MUSCLE, psig)
        x, y, z = self.settings.frame.to_m((move.x, move.y, move.z))
        pressure = None if command.muscle_pressure_psig is None else psig
        return Command(x, y, z, contraction, muscle_pressure_psig=pressure)

    async def _set_muscle(self, command: Command) -> tuple[float, float]:
        """The muscle's (contraction, set-point sent): by contraction, or by the command's
        pressure clipped to the regulator's limit."""
        psig = command.muscle_pressure_psig
        if psig is None:
            muscle = await self.regulator.set_muscle_contraction(command.radial_contraction_mm)
            return muscle.contraction_mm, muscle.pressure_psig
        clipped = min(max(psig, 0.0), self.regulator.limits.muscle_max_psig)
        sent = (await self.regulator.set_pressure(Port.MUSCLE, clipped)).setpoint(Port.MUSCLE)
        actual = clipped if sent is None else sent
        return self.settings.calibration.contraction_for(actual), actual

    def _reachable(self, target: Vec3) -> Vec3:
        """Clip a target, per axis, to what the speed limit covers in ``move_fraction`` of a
        period from the position the last read measured (the invariant above)."""
        if self._position_m is None:
            return target
        budget = self.settings.control_period_s * self.settings.move_fraction
        x, y, z = (
            p + min(max(t - p, -v * budget), v * budget)
            for t, p, v in zip(target, self._position_m, self.settings.max_speed_m_s, strict=True)
        )
        return (x, y, z)

    async def regulate_jaws(self, psig: float) -> Vec3:
        """Bring the three jaws to ``psig`` and keep the regulator holding them there (a jaw
        calibration: the cavity stays at the set-point while a load tester indents it).

        Bounded by ``jaw_timeout_s`` (then the jaws are vented and ``PreparationFailed``);
        the driver refuses a set-point beyond its jaw limit. Returns the readings once the
        jaws came within ``jaw_tolerance_psig`` of the set-point sent. The leak watchdog
        judges them against that set-point from now on, not against those readings: from
        a higher pressure they are still coming down, and the rest of the approach (as
        fast as a leak) is the regulator's doing."""
        return await self._guard(lambda: self._regulate_jaws(psig))

    async def _regulate_jaws(self, psig: float) -> Vec3:
        self._check_usable()
        if self._stop is not None:
            raise StopLatched("the rig was stopped; nothing was sent; reconnect to regulate")
        s = self.settings
        held = await self.regulator.prepare_jaws(
            psig, tolerance_psig=s.jaw_tolerance_psig, timeout_s=s.jaw_timeout_s
        )
        modulate = dict.fromkeys(JAWS, Action.INFLATE_AND_MODULATE)
        sent = await self.regulator.send(modulate, dict.fromkeys(JAWS, psig))
        j1, j2, j3 = (sent.setpoint(jaw) or 0.0 for jaw in JAWS)
        self._watchdogs.hold_jaws((j1, j2, j3))
        for jaw, setpoint in zip(JAWS, (j1, j2, j3), strict=True):
            self._watchdogs.set_point(jaw, setpoint)
        return held.jaws

    async def advance(self, dt: float) -> None:
        """Physical time passes by itself: nothing to do (the caller paces the loop)."""
        if not (math.isfinite(dt) and dt >= 0):
            raise SafetyLimitExceeded(f"advance needs a finite dt >= 0, got {dt}")

    async def stop(self) -> None:
        """Latch both drivers, then quick-stop the gantry and vent while holding the jaws.

        Runs once per connection; a later call waits for that one and returns (or raises
        the first fault, if the stop could not reach a device)."""
        if not self._opened:
            return  # never connected (or closed): there is nothing to make safe
        if self._stop is None:
            self.gantry.latch_stop("the rig was stopped")
            self.regulator.latch_safe("the rig was stopped")
            self._watchdogs.stop_regulating()
            self._stop = asyncio.ensure_future(self._make_safe())
        errors = await asyncio.shield(self._stop)
        if errors:
            raise self.failure or errors[0]

    async def _make_safe(self) -> list[DeviceError]:
        timeout = self.settings.stop_timeout_s
        results = await asyncio.gather(
            _within(self.gantry.quick_stop(), timeout, f"the gantry on {self.gantry.port}"),
            _within(self._vent_and_hold(), timeout, f"the regulator on {self.regulator.port}"),
            return_exceptions=True,
        )
        self._position_m = None
        errors = [r for r in results if isinstance(r, BaseException)]
        for error in errors:
            if not isinstance(error, DeviceError):
                raise error
        return [e for e in errors if isinstance(e, DeviceError)]

    async def close(self) -> None:
        if self.gantry.connected or self.regulator.connected:
            with contextlib.suppress(DeviceError):
                await self.stop()
        self._opened = False
        await self.gantry.close()
        await self.regulator.close()

    async def _vent_and_hold(self) -> Any:
        vent = dict.fromkeys(self._vent, Action.OPEN)
        return await self.regulator.send({**dict.fromkeys(JAWS, Action.HOLD), **vent})

    def _check_usable(self) -> None:
        if self.failure is not None:
            raise NotConnected(f"the rig went safe after a failure ({self.failure}); reconnect")

    async def _guard(self, operation: Callable[[], Awaitable[T]]) -> T:
        try:
            return await operation()
        except DeviceError as exc:
            if self.failure is None and not isinstance(exc, StopLatched):
                self.failure = exc
                if isinstance(exc, PneumaticFault):
                    self._vent = (Port.MUSCLE, *(Port(p) for p in exc.ports))
                with contextlib.suppress(DeviceError):
                    await self.stop()
            raise


async def _within(call: Awaitable[T], timeout_s: float, device: str) -> T:
    try:
        return await asyncio.wait_for(call, timeout=timeout_s)
    except TimeoutError:
        raise DeviceTimeout(f"{device} did not confirm the stop within {timeout_s:.1f} s") from None
