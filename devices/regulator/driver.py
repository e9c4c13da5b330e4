"""Async driver of the four-port pressure regulator (SPEC section 6) over a serial port.

Every command frame is answered by one pressure frame; a missing or corrupt answer is
retried (the frames are idempotent: actions and set-points, no increments). Readings
outside the sensors' range or not finite are a sensor dropout: re-read, then
``PneumaticFault``.

Limits are set-point limits, enforced before sending (defaults from the paper's tested
ranges: the muscle was swept to 12 psig, the jaws characterised up to 2.5 psig); explicit
pressure commands above them raise ``SafetyLimitExceeded``, the muscle contraction command
clamps (to the calibration's valid range, then to the limit). Raw INFLATE (toward supply
pressure, with no set-point) is refused. A jaw in contact may read above its limit: the
rise is the contact, not a command (the rig's watchdogs judge readings).

``latch_safe`` (the rig's stop) refuses every later frame that could add air (any action
but OPEN, HOLD and IGNORE) until ``connect``: vents, holds and reads still go out.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass

from devices.calibration import MuscleCalibration
from devices.errors import (
    ConfigurationError,
    DeviceError,
    DeviceTimeout,
    NotConnected,
    PneumaticFault,
    PreparationFailed,
    ProtocolError,
    SafetyLimitExceeded,
    StopLatched,
)
from devices.regulator.protocol import (
    JAWS,
    Action,
    Port,
    PressureFrame,
    RegulatorCommand,
    ReplyDecoder,
    TextFrame,
    encode_command,
    make_command,
)
from devices.serial.stream import SerialStream, shut_down

SAFE_ACTIONS = (Action.OPEN, Action.HOLD, Action.IGNORE)
"""What a latched (stopped) regulator still sends: nothing that adds air."""


@dataclass(frozen=True, slots=True)
class PressureLimits:
    muscle_max_psig: float = 12.0
    jaw_max_psig: float = 2.5

    def __post_init__(self) -> None:
        if not (0 < self.muscle_max_psig <= 12.0 and 0 < self.jaw_max_psig <= 12.0):
            raise ConfigurationError(f"pressure limits must be within 0..12 psig: {self}")

    def limit(self, port: Port) -> float:
        return self.muscle_max_psig if port == Port.MUSCLE else self.jaw_max_psig


@dataclass(frozen=True, slots=True)
class Pressures:
    muscle: float
    jaws: tuple[float, float, float]
    t: float

    def of(self, port: Port) -> float:
        return self.muscle if port == Port.MUSCLE else self.jaws[port - 1]


@dataclass(frozen=True, slots=True)
class SentFrame:
    """A command as it went out (frame bytes, quantised set-points) and the reply to it."""

    command: RegulatorCommand
    frame: bytes
    pressures: Pressures

    def setpoint(self, port: Port) -> float | None:
        return self.command.setpoint(port)


@dataclass(frozen=True, slots=True)
class MuscleCommand:
    contraction_mm: float
    """The contraction asked for, after clamping to the calibration's valid range."""
    pressure_psig: float
    """The set-point actually sent (quantised to the protocol's 12/255 psi steps)."""
    sent: SentFrame


class PneumaticRegulator:
    def __init__(
        self,
        port: str,
        *,
        baudrate: int = 115200,
        limits: PressureLimits | None = None,
        calibration: MuscleCalibration | None = None,
        reply_timeout_s: float = 0.5,
        retries: int = 3,
        sensor_range_psig: tuple[float, float] = (-15.0, 30.0),
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.port = port
        self.baudrate = baudrate
        self.limits = limits or PressureLimits()
        self.calibration = calibration or MuscleCalibration()
        self.reply_timeout_s = reply_timeout_s
        self.retries = retries
        self.sensor_range_psig = sensor_range_psig
        self._clock = clock
        self._decoder = ReplyDecoder()
        self._stream: SerialStream | None = None
        self._reader: asyncio.Task[None] | None = None
        self._frames: asyncio.Queue[PressureFrame] = asyncio.Queue()
        self._lock = asyncio.Lock()
        self._failure: DeviceError | None = None
        self._failed = asyncio.Event()
        self._latched: str | None = None
        self._decoded = 0
        """Frames decoded on this connection (any: a device that sends none is no regulator)."""
        self._owed = 0
        """Replies still due to frames whose transaction was cancelled while it waited (a
        send racing a failed gantry move): the regulator answers every frame in order, so
        the next transaction skips that many before it takes one as its own. Without it, a
        stop's vent was "confirmed" by the cancelled frame's late reply while the vent
        itself had not been executed yet."""
        self.messages: list[str] = []
        """Text frames the regulator sent (its ready banner, diagnostics)."""
        self.stats = {"retries": 0, "invalid_readings": 0}

    @property
    def connected(self) -> bool:
        return self._stream is not None and self._failure is None

    @property
    def skipped_bytes(self) -> int:
        return self._decoder.skipped_bytes

    @property
    def latched(self) -> bool:
        return self._latched is not None

    def latch_safe(self, reason: str) -> None:
        """From now until ``connect``, send nothing that adds air (vent, hold, read only)."""
        self._latched = self._latched or reason

    async def connect(self, *, banner_s: float = 0.3) -> Pressures:
        """Open the port (reopen it after a failure), wait for the banner, read once.

        Clears the stop latch."""
        self._latched = None
        if self._stream is not None and self._failure is not None:
            await self.close()
        if self._stream is None:
            self._stream = await SerialStream.open(
                self.port, baudrate=self.baudrate, name="regulator"
            )
            self._failure = None
            self._decoded = 0
            self._owed = 0
            self._failed.clear()
            self._reader = asyncio.create_task(
                self._read_loop(), name=f"regulator-reader {self.port}"
            )
            await asyncio.sleep(banner_s)
        try:
            return await self.read()
        except DeviceTimeout as exc:
            raise await self._unanswered(exc) from exc
        except BaseException:
            await self.close()
            raise

    async def _unanswered(self, exc: DeviceTimeout) -> DeviceError:
        """Close after a connect without a reply frame; say what, if anything, came instead."""
        seen = self._stream.seen() if self._stream is not None else "nothing was received"
        spoke_protocol = self._decoded > 0
        got_bytes = self._stream is not None and self._stream.received > 0
        await self.close()
        if got_bytes and not spoke_protocol:
            return ProtocolError(
                f"the regulator on {self.port} answers, but not with the regulator's frames"
                f" (no status frame within {(self.retries + 1) * self.reply_timeout_s:.1f} s):"
                f" {seen}; is this the regulator's port?"
            )
        return DeviceTimeout(f"{exc}; {seen}")

    async def read(self) -> Pressures:
        return (await self.send({})).pressures

    async def send(
        self, actions: dict[Port, Action], setpoints: dict[Port, float] | None = None
    ) -> SentFrame:
        """Send one frame (ports not named: IGNORE) after checking it against the limits."""
        setpoints = setpoints or {}
        for port, action in actions.items():
            if action == Action.INFLATE:
                raise SafetyLimitExceeded(
                    f"unregulated INFLATE on {port.name} is refused; use a set-point action"
                )
        for port, psi in setpoints.items():
            if not (math.isfinite(psi) and 0.0 <= psi <= self.limits.limit(port)):
                raise SafetyLimitExceeded(
                    f"{port.name} set-point {psi} psig is outside 0..{self.limits.limit(port)}"
                    " psig; nothing was sent"
                )
        command = make_command(actions, setpoints)
        frame = encode_command(command)
        self._check_latch(command)
        async with self._lock:
            pressures = await self._transact(frame, command)
        return SentFrame(command, frame, pressures)

    def _check_latch(self, command: RegulatorCommand) -> None:
        unsafe = [
            f"{port.name} {action.name}"
            for port, action in zip(Port, command.actions, strict=True)
            if action not in SAFE_ACTIONS
        ]
        if self._latched is not None and unsafe:
            raise StopLatched(
                f"the regulator on {self.port} is stopped ({self._latched});"
                f" {', '.join(unsafe)} was not sent; reconnect to pressurise again"
            )

    async def set_pressure(
        self, port: Port, psi: float, *, hold_at_setpoint: bool = False
    ) -> SentFrame:
        action = Action.INFLATE_AND_STOP if hold_at_setpoint else Action.INFLATE_AND_MODULATE
        return await self.send({port: action}, {port: psi})

    async def set_muscle_contraction(self, contraction_mm: float) -> MuscleCommand:
        if not math.isfinite(contraction_mm):
            raise SafetyLimitExceeded(f"radial contraction {contraction_mm} mm is not finite")
        clamped = min(max(contraction_mm, 0.0), self.calibration.max_contraction_mm)
        psi = min(self.calibration.pressure_for(clamped), self.limits.muscle_max_psig)
        sent = await self.set_pressure(Port.MUSCLE, psi)
        actual = sent.setpoint(Port.MUSCLE)
        assert actual is not None
        return MuscleCommand(clamped, actual, sent)

    async def vent(self, ports: Iterable[Port] = tuple(Port)) -> SentFrame:
        return await self.send(dict.fromkeys(ports, Action.OPEN))

    async def hold(self, ports: Iterable[Port]) -> SentFrame:
        return await self.send(dict.fromkeys(ports, Action.HOLD))

    async def prepare_jaws(
        self,
        target_psig: float = 1.0,
        *,
        tolerance_psig: float = 0.05,
        timeout_s: float = 10.0,
        poll_s: float = 0.05,
    ) -> Pressures:
        """Inflate the jaws to ``target_psig``, wait until all are within tolerance, hold them.

        The tolerance is checked against the set-point actually sent (1 psig quantises to
        0.988 psig). On timeout the jaws are vented and ``PreparationFailed`` names them.
        """
        sent = await self.send(
            dict.fromkeys(JAWS, Action.INFLATE_AND_MODULATE), dict.fromkeys(JAWS, target_psig)
        )
        setpoint = sent.setpoint(Port.JAW1)
        assert setpoint is not None
        deadline = self._clock() + timeout_s
        reading = sent.pressures
        while True:
            errors = [abs(reading.of(j) - setpoint) for j in JAWS]
            if all(e <= tolerance_psig for e in errors):
                return (await self.hold(JAWS)).pressures
            if self._clock() >= deadline:
                await self.vent(JAWS)
                state = ", ".join(f"{j.name} {reading.of(j):.3f}" for j in JAWS)
                off = ", ".join(
                    j.name for j, e in zip(JAWS, errors, strict=True) if e > tolerance_psig
                )
                raise PreparationFailed(
                    f"jaws did not settle within {tolerance_psig:.3f} psig of {setpoint:.3f} psig"
                    f" in {timeout_s:.1f} s: {off} off (psig: {state}); jaws vented"
                )
            await asyncio.sleep(poll_s)
            reading = await self.read()

    async def close(self) -> None:
        reader, self._reader = self._reader, None
        stream, self._stream = self._stream, None
        await shut_down(reader, stream)

    async def _transact(self, frame: bytes, command: RegulatorCommand) -> Pressures:
        invalid: str | None = None
        for attempt in range(self.retries + 1):
            self._check_usable()
            self._check_latch(command)
            if attempt:
                self.stats["retries"] += 1
            while not self._frames.empty():
                self._frames.get_nowait()
                self._owed = max(0, self._owed - 1)
            assert self._stream is not None
            try:
                self._stream.write(frame)
            except NotConnected as exc:
                self._failure = NotConnected(f"the regulator on {self.port} disconnected: {exc}")
                raise self._failure from exc
            try:
                reply = await self._own_reply()
            except asyncio.CancelledError:
                self._owed += 1  # this frame's reply is still due
                raise
            if reply is None:
                continue
            invalid = self._invalid(reply)
            if invalid is None:
                a, b, c, d = reply.psi
                return Pressures(a, (b, c, d), self._clock())
            self.stats["invalid_readings"] += 1
            command = make_command({})
            frame = encode_command(command)
        if invalid is not None:
            raise PneumaticFault(f"regulator sensor dropout: {invalid}")
        raise DeviceTimeout(
            f"regulator dropout: the regulator on {self.port} sent no frame in"
            f" {(self.retries + 1) * self.reply_timeout_s:.1f} s ({self.retries + 1} attempts)"
        )

    async def _own_reply(self) -> PressureFrame | None:
        """The reply to the frame just written: the replies still owed come first."""
        while self._owed:
            if await self._next_frame() is None:
                self._owed = 0  # lost; the caller retries, and any reply confirms its frame
                return None
            self._owed -= 1
        return await self._next_frame()

    async def _next_frame(self) -> PressureFrame | None:
        get = asyncio.ensure_future(self._frames.get())
        failed = asyncio.ensure_future(self._failed.wait())
        try:
            done, _ = await asyncio.wait(
                {get, failed}, timeout=self.reply_timeout_s, return_when=asyncio.FIRST_COMPLETED
            )
        finally:
            for task in (get, failed):
                task.cancel()
                with contextlib.suppress(asyncio.CancelledError):
                    await task
        if get in done and not get.cancelled():
            return get.result()
        self._check_usable()
        return None

    def _invalid(self, frame: PressureFrame) -> str | None:
        lo, hi = self.sensor_range_psig
        for port, value in zip(Port, frame.psi, strict=True):
            if not (math.isfinite(value) and lo <= value <= hi):
                return f"{port.name} read {value!r} psig (valid {lo}..{hi})"
        return None

    def _check_usable(self) -> None:
        if self._stream is None:
            raise NotConnected(f"the regulator on {self.port} is not connected")
        if self._failure is not None:
            raise self._failure

    async def _read_loop(self) -> None:
        assert self._stream is not None
        try:
            while True:
                for frame in self._decoder.feed(await self._stream.read()):
                    self._decoded += 1
                    if isinstance(frame, TextFrame):
                        self.messages.append(frame.text)
                    else:
                        self._frames.put_nowait(frame)
        except NotConnected as exc:
            self._failure = NotConnected(f"the regulator on {self.port} disconnected: {exc}")
            self._failed.set()
