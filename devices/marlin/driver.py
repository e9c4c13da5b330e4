"""Async driver of the Marlin gantry (Creality CR-10 S5) over a serial port.

The byte transport (``SerialStream``) and the protocol (``MarlinHost``) are separate; this
module only moves bytes between them, keeps time and exposes the operations. Limits are
enforced before anything is sent:

* ``move`` raises ``SafetyLimitExceeded`` for a target outside the workspace (a bring-up
  mistake must not go somewhere else silently; the rig clips before calling it) and clips
  the feedrate to the fastest one that keeps every axis under its limit.
* Every operation returns what was actually sent.

Limits, deadlines and result types live in ``devices.marlin.settings``. Each command's
deadline comes from what it should take: the motion planned ahead of it (every move adds
its length / feedrate) or, for G28, the full travel at homing speed.

Two reads of the position: ``settled_position`` waits for the planner to empty (M400)
and reads M114's position, which is then the carriage's; ``carriage_position`` does not
wait: it converts M114's stepper counts (kept by the stepper interrupt, so they are where
the carriage is during a move, where M114's ``X: Y: Z:`` are the target it is heading for)
with the steps per mm the firmware's M503 report gave at connect. Every settled read
(homing's too) checks the counts against the position: a firmware whose counts disagree
(a home offset, a G92 shift, a misreported M92) or that reported no steps per mm makes
``carriage_position`` raise ``ProtocolError`` with the reason until the next connect or
home; the settled reads keep working.

``latch_stop`` (called by ``quick_stop`` and ``emergency_stop``) refuses every later command
that could move the carriage until ``connect``: queries (M114, M400, M105, M115, M503) still
go out, so the position can be read after a stop.

After ``start`` mid-session the next operation raises ``BoardReset`` (the trial is aborted)
and the one after re-runs the handshake (``M110 N0``, ``M115``, ``G90``, ``M114``,
``M503``). A board that printed ``start`` (mid-session, or on open: the DTR reset)
believes it is at 0, 0, 0 wherever the carriage is: every move (G0/G1) is refused with
``NotHomed`` until ``home`` (G28) completes; ``position_lost`` says why. A board that
answers without a banner did not reset and keeps what it knew. After ``Error:Printer
halted`` every operation raises ``DeviceHalted`` until the port is reopened (which resets
the board).
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from collections.abc import Callable

from devices.errors import (
    BoardReset,
    DeviceError,
    DeviceHalted,
    DeviceTimeout,
    NotConnected,
    NotHomed,
    ProtocolError,
    SafetyLimitExceeded,
    StopLatched,
)
from devices.marlin.counts import (
    Counts,
    counts_mm,
    disagreement,
    parse_counts,
    parse_steps_per_mm,
    steps_fault,
)
from devices.marlin.host import MarlinHost, Outcome, Reply
from devices.marlin.lines import LineDecoder, parse_capabilities, parse_position
from devices.marlin.settings import Capabilities, GantryLimits, MarlinTimeouts, SentMove
from devices.serial.stream import SerialStream, shut_down

Vec3 = tuple[float, float, float]
QUERIES = ("M114", "M400", "M105", "M115", "M503")
"""What a latched (stopped) gantry still accepts: they read, they never move."""
MOTION = ("G0", "G1", "G28")
LATCHED_ALLOWED = (*QUERIES, "M410", "M112")


def _allowed_when_latched(frame: bytes) -> bool:
    """Whether a numbered line (``N<n> <command>*<checksum>``) may go out after a stop."""
    parts = frame.decode("ascii", errors="replace").split(" ", 2)
    return len(parts) > 1 and parts[1].split("*")[0] in LATCHED_ALLOWED


class MarlinGantry:
    def __init__(
        self,
        port: str,
        *,
        baudrate: int = 115200,
        limits: GantryLimits | None = None,
        timeouts: MarlinTimeouts | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.port = port
        self.baudrate = baudrate
        self.limits = limits or GantryLimits()
        self.timeouts = timeouts or MarlinTimeouts()
        self._clock = clock
        t = self.timeouts
        self._host = MarlinHost(
            name=f"the gantry on {port}",
            max_resends=t.max_resends,
            keepalive_s=t.keepalive_s,
            retry_s=t.ack_s,
            max_timeouts=t.max_timeouts,
            busy_cap_s=t.busy_cap_s,
            keepalive_required=t.keepalive_required,
        )
        self._decoder = LineDecoder()
        self._stream: SerialStream | None = None
        self._reader: asyncio.Task[None] | None = None
        self._lock = asyncio.Lock()
        self._waiter: asyncio.Future[Reply] | None = None
        self._failure: DeviceError | None = None
        self._pending_reset: BoardReset | None = None
        self._halted: str | None = None
        self._needs_handshake = True
        self._in_banner = False
        self._saw_start = False
        self._last_rx = 0.0
        self._requeries = 0
        self._motion_end = 0.0
        """When the motion planned so far should be over (clock time)."""
        self._latched: str | None = None
        self.capabilities = Capabilities()
        self.homed = False
        self.position_lost: str | None = None
        """Why moves are refused until G28 (the board reset), or None."""
        self.target_mm: Vec3 | None = None
        """Last commanded target (from M114 or the last move), Marlin mm."""
        self.steps_per_mm: Vec3 | None = None
        """X, Y, Z steps per mm from the firmware's M503 report at connect."""
        self._counts_fault: str | None = None
        """Why the stepper counts cannot be read as the carriage's position, or None."""

    @property
    def connected(self) -> bool:
        return self._stream is not None and self._failure is None

    @property
    def stats(self) -> dict[str, int]:
        return {
            **self._host.stats,
            "discarded_lines": self._decoder.discarded_lines,
            "position_requeries": self._requeries,
        }

    @property
    def lines_sent(self) -> int:
        """How many numbered lines have gone out since the last ``M110 N0``."""
        return self._host.next_line_number

    @property
    def latched(self) -> bool:
        return self._latched is not None

    def latch_stop(self, reason: str) -> None:
        """From now until ``connect``, refuse every command that could move the carriage."""
        self._latched = self._latched or reason

    async def connect(self) -> Capabilities:
        """Open the port and handshake; a failed or halted session is closed and reopened.

        Clears the stop latch."""
        self._latched = None
        if self._stream is not None:
            if self._failure is None and self._halted is None:
                return self.capabilities
            await self.close()
        self._stream = await SerialStream.open(self.port, baudrate=self.baudrate, name="gantry")
        self._failure = None
        self._halted = None
        self._pending_reset = None
        self._reader = asyncio.create_task(self._read_loop(), name=f"marlin-reader {self.port}")
        try:
            async with self._lock:
                await self._await_banner()
                await self._handshake()
        except (DeviceTimeout, ProtocolError) as exc:
            seen = self._stream.seen() if self._stream is not None else "nothing was received"
            await self.close()
            raise type(exc)(f"{exc}; {seen}") from exc
        except BaseException:
            await self.close()
            raise
        return self.capabilities

    async def home(self) -> str:
        await self._execute("G28")
        self._motion_end = self._clock()
        self.homed = True
        self.position_lost = None
        if self.steps_per_mm is not None:
            self._counts_fault = None  # judged again on the homed carriage
        self.target_mm = await self._settled_read()
        return "G28"

    async def move(self, x: float, y: float, z: float, feed_mm_s: float | None = None) -> SentMove:
        target = (float(x), float(y), float(z))
        if not all(math.isfinite(v) for v in target):
            raise SafetyLimitExceeded(f"move target {target} is not finite")
        if not self.limits.contains(target):
            raise SafetyLimitExceeded(
                f"move target {target} mm is outside the workspace"
                f" {self.limits.lower_mm}..{self.limits.upper_mm} mm; nothing was sent"
            )
        if feed_mm_s is not None and not (math.isfinite(feed_mm_s) and feed_mm_s > 0):
            raise SafetyLimitExceeded(f"feedrate {feed_mm_s} mm/s must be positive")
        feed = self.feed_limit(target, feed_mm_s)
        xs, ys, zs = (round(v, 3) for v in target)
        feed_mm_min = math.floor(feed * 600.0) / 10.0  # round down: never above the limit
        command = f"G1 X{xs:.3f} Y{ys:.3f} Z{zs:.3f} F{feed_mm_min:.1f}"
        start = self.target_mm
        await self._execute(command)
        if start is not None:
            length = math.dist(start, (xs, ys, zs))
            self._motion_end = max(self._clock(), self._motion_end) + length / feed
        self.target_mm = (xs, ys, zs)
        return SentMove(xs, ys, zs, feed_mm_min, command)

    def feed_limit(self, target: Vec3, requested_mm_s: float | None = None) -> float:
        """Path speed (mm/s) for a move to ``target``: the request, clipped to the axis limits."""
        start = self.target_mm
        if start is None:
            fastest = min(self.limits.max_feed_mm_s)
        else:
            delta = [abs(t - s) for t, s in zip(target, start, strict=True)]
            dist = math.sqrt(sum(d * d for d in delta))
            ratios = [
                vmax * dist / d
                for vmax, d in zip(self.limits.max_feed_mm_s, delta, strict=True)
                if d > 1e-9
            ]
            fastest = min(ratios) if ratios else min(self.limits.max_feed_mm_s)
        return fastest if requested_mm_s is None else min(requested_mm_s, fastest)

    async def settled_position(self) -> Vec3:
        """Wait for the planner to empty (M400), then read the position (M114), checking
        the stepper counts against it."""
        await self._execute("M400")
        self._motion_end = self._clock()
        self.target_mm = await self._settled_read()
        return self.target_mm

    async def position(self) -> Vec3:
        """The last commanded target as the firmware reports it (M114, no waiting)."""
        self.target_mm, _ = await self._query_position(counts=False)
        return self.target_mm

    async def carriage_position(self) -> Vec3:
        """Where the carriage is now, moving or not (M114's stepper counts, no M400), in mm;
        ``ProtocolError`` if the counts cannot be trusted."""
        self.target_mm, counts = await self._query_position(counts=self._counts_fault is None)
        steps = self.steps_per_mm
        if self._counts_fault is not None or counts is None or steps is None:
            raise ProtocolError(
                f"the gantry on {self.port} cannot report its carriage during motion:"
                f" {self._counts_fault or 'its M114 replies carry no stepper counts'}"
            )
        return counts_mm(counts, steps)

    async def _settled_read(self) -> Vec3:
        """M114 on a carriage at rest: its position; counts that disagree with it (or are
        missing) stop ``carriage_position`` until the next connect or home."""
        steps = self.steps_per_mm
        target, counts = await self._query_position(counts=steps is not None)
        if steps is not None:
            missing = "its M114 replies carry no stepper counts"
            fault = missing if counts is None else disagreement(target, counts, steps)
            self._counts_fault = self._counts_fault or fault
        return target

    async def quick_stop(self) -> str:
        """M410: abort all planned moves; out of band when the firmware has the emergency parser.

        Latches the stop: nothing that moves is sent afterwards until ``connect``."""
        self.latch_stop("quick stop (M410)")
        self.homed = False
        self._motion_end = self._clock()
        if self.capabilities.emergency_parser:
            self._write_out_of_band("M410")
        else:
            await self._execute("M410")
        return "M410"

    async def emergency_stop(self) -> str:
        """M112: the firmware halts and needs a reset (reopen the port)."""
        self.latch_stop("emergency stop (M112)")
        if self.capabilities.emergency_parser:
            self._write_out_of_band("M112")
        else:
            with contextlib.suppress(DeviceHalted):
                await self._execute("M112")
        self._halted = self._halted or "emergency stop (M112) sent by the host"
        return "M112"

    async def close(self) -> None:
        reader, self._reader = self._reader, None
        stream, self._stream = self._stream, None
        await shut_down(reader, stream)
        self._fail_waiter(NotConnected(f"the gantry on {self.port} was closed"))
        self._needs_handshake = True
        self.homed = False

    async def _query_position(self, *, counts: bool) -> tuple[Vec3, Counts | None]:
        """M114's position and stepper counts, re-queried (5 times) while the position or,
        with ``counts``, the counts are missing (noise split the line); then the position
        alone."""
        position: Vec3 | None = None
        for _ in range(5):
            reply = await self._execute("M114")
            position, found = parse_position(reply.lines), parse_counts(reply.lines)
            if position is not None and (found is not None or not counts):
                return position, found
            self._requeries += 1
        if position is not None:
            return position, None
        raise ProtocolError(f"M114 replies did not contain a position: {reply.lines}")

    async def _execute(self, command: str) -> Reply:
        self._check_latch(command)
        async with self._lock:
            self._check_latch(command)
            self._check_usable()
            if self._needs_handshake:
                await self._await_banner(started=True)  # let the reboot's output drain first
                await self._handshake()
            self._check_homed(command)
            return await self._transact(command)

    def _check_latch(self, command: str) -> None:
        word = command.split()[0]
        if self._latched is not None and word not in LATCHED_ALLOWED:
            raise StopLatched(
                f"the gantry on {self.port} is stopped ({self._latched}); {word} was not sent;"
                " reconnect to move again"
            )

    def _check_homed(self, command: str) -> None:
        word = command.split()[0]
        if self.position_lost is not None and word in ("G0", "G1"):
            raise NotHomed(
                f"the gantry on {self.port} does not know its position: {self.position_lost};"
                f" {word} was not sent; home it (G28) first"
            )

    def _check_usable(self) -> None:
        if self._stream is None:
            raise NotConnected(f"the gantry on {self.port} is not connected")
        if self._failure is not None:
            raise self._failure
        if self._halted is not None:
            raise DeviceHalted(f"the gantry is halted ({self._halted}); reopen the port to reset")
        if self._pending_reset is not None:
            error, self._pending_reset = self._pending_reset, None
            raise error

    async def _await_banner(self, *, started: bool = False) -> None:
        """Wait for the boot banner to end (quiet after ``start``), at most ``banner_s`` for
        ``start`` and ``banner_s`` more for the quiet: a slow or chattering board then gets
        the handshake anyway (its replies queue behind the rest of the banner)."""
        self._in_banner, self._saw_start = True, started
        start = self._clock()
        try:
            while self._failure is None:
                now = self._clock()
                if self._saw_start and now - self._last_rx >= self.timeouts.banner_quiet_s:
                    return
                if now - start >= self.timeouts.banner_s * (2 if self._saw_start else 1):
                    return
                await asyncio.sleep(0.02)
            raise self._failure
        finally:
            self._in_banner = False

    async def _handshake(self) -> None:
        for attempt in range(3):
            self._host.reset_numbering()
            try:
                await self._transact("M110 N0")
                firmware, flags = parse_capabilities((await self._transact("M115")).lines)
                await self._transact("G90")
                position = parse_position((await self._transact("M114")).lines)
                steps = await self._report_steps()
            except BoardReset:
                if attempt == 2:
                    raise
                await self._await_banner(started=True)
                continue
            self.capabilities = Capabilities(firmware, flags)
            self._counts_fault = steps_fault(steps)
            self.steps_per_mm = steps if self._counts_fault is None else None
            self.target_mm = position
            self._needs_handshake = False
            self._pending_reset = None
            return

    async def _report_steps(self) -> Vec3 | None:
        """Steps per mm from M503's ``M92`` line, asked 3 times: a reply can be lost when
        a resend request completes the command first (as M114's is re-queried)."""
        for _ in range(3):
            report = await self._transact("M503")
            steps = parse_steps_per_mm((*report.lines, *report.echoes))
            if steps is not None:
                return steps
            self._requeries += 1
        return None

    def _deadline_s(self, command: str) -> float:
        """What ``command`` should take (motion planned ahead of it, G28's travel) + margin."""
        t = self.timeouts
        if command.split()[0] == "G28":
            expected = self.limits.homing_time_s()
        else:
            expected = max(0.0, self._motion_end - self._clock())
        return t.ack_s + t.motion_factor * expected

    async def _transact(self, command: str) -> Reply:
        timeout = self._deadline_s(command)
        if self._failure is not None:
            raise self._failure
        waiter: asyncio.Future[Reply] = asyncio.get_running_loop().create_future()
        self._waiter = waiter
        try:
            self._write(self._host.start(command, now=self._clock(), timeout_s=timeout))
            while not waiter.done():
                deadline = self._host.deadline
                remaining = 0.0 if deadline is None else deadline - self._clock()
                if remaining <= 0:
                    self._apply(self._host.expire(self._clock()))
                    continue
                await asyncio.wait({waiter}, timeout=remaining)
            reply = waiter.result()
            if self._latched is not None and command.split()[0] in MOTION:
                # Planned after the stop reached the board: stop it again, now it is queued.
                self._stop_again()
                raise StopLatched(
                    f"the gantry on {self.port} was stopped ({self._latched}) while"
                    f" {command!r} was in flight; it was stopped again"
                )
            return reply
        finally:
            self._waiter = None
            if self._host.busy:
                self._host.abandon()

    def _write(self, data: bytes) -> None:
        if self._stream is None:
            raise NotConnected(f"the gantry on {self.port} is not connected")
        try:
            self._stream.write(data)
        except NotConnected as exc:
            self._failure = NotConnected(f"the gantry on {self.port} disconnected: {exc}")
            raise self._failure from exc

    def _write_out_of_band(self, command: str) -> None:
        if self._stream is None or self._failure is not None:
            raise self._failure or NotConnected(f"the gantry on {self.port} is not connected")
        self._write(self._host.out_of_band(command))

    def _stop_again(self) -> None:
        if self.capabilities.emergency_parser:
            self._write_out_of_band("M410")

    def _apply(self, outcome: Outcome) -> None:
        if self._latched is not None and any(not _allowed_when_latched(d) for d in outcome.write):
            # Never (re)transmit a command that moves after the stop latched.
            self._host.abandon()
            self._fail_waiter(
                StopLatched(f"the gantry on {self.port} is stopped; a retransmission was dropped")
            )
            return
        for data in outcome.write:
            self._write(data)
        if outcome.reply is not None and self._waiter is not None and not self._waiter.done():
            self._waiter.set_result(outcome.reply)
        if outcome.error is not None:
            self._on_error(outcome.error)

    def _on_error(self, error: DeviceError) -> None:
        if isinstance(error, BoardReset):
            self._needs_handshake = True
            self.homed = False
            self.position_lost = "the board reset (it printed 'start')"
            if self._in_banner:
                self._saw_start = True
                return
            if self._waiter is None or self._waiter.done():
                self._pending_reset = error
        elif isinstance(error, DeviceHalted):
            self._halted = str(error)
        self._fail_waiter(error)

    def _fail_waiter(self, error: DeviceError) -> None:
        if self._waiter is not None and not self._waiter.done():
            self._waiter.set_exception(error)

    async def _read_loop(self) -> None:
        assert self._stream is not None
        try:
            while True:
                data = await self._stream.read()
                self._last_rx = self._clock()
                for line in self._decoder.feed(data):
                    self._apply(self._host.feed(line, self._clock()))
                self._host.heard(self._last_rx, line_in_progress=self._decoder.pending)
        except NotConnected as exc:
            self._failure = NotConnected(f"the gantry on {self.port} disconnected: {exc}")
            self._fail_waiter(self._failure)
