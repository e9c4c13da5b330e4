"""A virtual Marlin gantry (CR-10 S5) answering on a pseudo-terminal like the real board.

Behaviour, as Marlin has it (SPEC section 5): it resets when the host opens the port and
prints ``start`` and a banner; numbered lines with checksums are checked on receipt
(``Error:...`` + ``Resend: n`` + ``ok``, and the rest of the receive buffer is flushed);
``G1`` answers ``ok`` once planned, ``M400``/``G28`` once motion is over, with
``echo:busy: processing`` every ``busy_interval_s``; ``M114`` reports the commanded target
and the stepper counts (where the carriage is now, as the stepper interrupt counts it);
``M503`` the settings (steps per mm among them); the emergency parser acts on
``M112``/``M410`` on receipt and the queued copy answers a no-op ``ok``; ``M112`` halts the
board until the next reset.

It speaks one of the ``DIALECTS`` of ``virtual_settings`` (where M114's position goes,
the Count form, the resend request's form, text after ``ok``, idle ``wait`` lines, line
endings).

A reset (the DTR pulse of an open, or the ``board_reset`` fault) is what a real board's
reboot is: the carriage stays where it physically is but the firmware believes it is at
0, 0, 0 (M114 reports that, and moves are relative to it) until ``G28``; the planner,
the command queue and the line numbers are empty; bytes that arrive while it boots are
lost (the bootloader runs, not Marlin); then it prints ``start`` and its banner.

Faults (``faults.inject(name, value)``): ``drop_ok`` (count: the next oks are not sent),
``resend`` (count: the next numbered lines fail their checksum), ``garbage`` (count: noise
bursts in the output), ``busy_stall`` (count: the next command stalls ``stall_s``, reporting busy),
``board_reset`` and ``disconnect`` (act at the next tick); persistent ``silent`` (nothing
more is sent, as a dead board's TX line; commands are still received and executed),
``busy_forever`` (the running command never ends, reporting busy) and ``drip`` (every
output byte goes out alone, ``value`` milliseconds apart).
"""

from __future__ import annotations

import random
import re
from collections import deque
from dataclasses import dataclass, field

from devices.marlin.lines import checksum, format_position
from devices.marlin.planner import Planner
from devices.marlin.virtual_settings import (
    VirtualMarlinSettings,
    banner_lines,
    capability_lines,
    settings_lines,
)
from devices.serial.pty import FaultSwitches, PtyEndpoint
from devices.world import VirtualWorld

Vec3 = tuple[float, float, float]
EMERGENCY = ("M108", "M112", "M410")


@dataclass(frozen=True, slots=True)
class ExecutedCommand:
    line_number: int | None
    command: str
    t: float


@dataclass(slots=True)
class _Running:
    line_number: int | None
    command: str
    ready_at: float
    stall_until: float = 0.0
    started_motion: bool = False
    last_busy: float = 0.0
    lines: list[str] = field(default_factory=list)


class VirtualMarlin:
    def __init__(
        self, settings: VirtualMarlinSettings | None = None, world: VirtualWorld | None = None
    ) -> None:
        self.settings = settings or VirtualMarlinSettings()
        self.world = world
        self.endpoint = PtyEndpoint()
        self.faults = FaultSwitches(
            counted=("drop_ok", "resend", "garbage", "busy_stall", "board_reset", "disconnect"),
            persistent=("silent", "busy_forever", "drip"),
        )
        self.executed: list[ExecutedCommand] = []
        """Every command the firmware executed, in order (what tests assert on)."""
        self.rejected: list[str] = []
        """Every received line the firmware refused (checksum, line number)."""
        self.resets = 0
        self._rng = random.Random(self.settings.seed)
        self._planner = Planner(
            self.settings.start_mm,
            blocks=self.settings.planner_blocks,
            kinematics=self.settings.kinematics,
        )
        self._target: Vec3 = self.settings.start_mm
        """Where the firmware believes the carriage goes (its logical position, M114)."""
        self._offset: Vec3 = (0.0, 0.0, 0.0)
        """Physical minus logical position: non-zero after a reset, until G28."""
        self._rx = bytearray()
        self._queue: deque[tuple[int | None, str]] = deque()
        self._running: _Running | None = None
        self._last_n = 0
        self._feed_mm_s = 50.0
        self._relative = False
        self._halted = False
        self.homed = False
        self._boot_at: float | None = None
        self._next_report = 0.0
        self._now = 0.0
        self._ok_text = ""
        """What the next ``ok`` carries after it (the dialect's M114 position on the ok)."""
        self._next_wait = 0.0
        self._outbox = bytearray()
        """Output held back by the ``drip`` fault, sent a byte at a time."""
        self._next_drip = 0.0

    @property
    def path(self) -> str:
        return self.endpoint.path

    def carriage_mm(self, now: float) -> Vec3:
        return self._planner.position(now)

    # --- runner interface -------------------------------------------------------------

    def tick(self, now: float) -> None:
        self._now = now
        if not self.endpoint.plugged:
            return
        if self.faults.take("disconnect"):
            self.endpoint.unplug()
            return
        self.endpoint.poll_host()
        data = self.endpoint.read()
        if self.endpoint.take_open() and self.settings.reset_on_open:
            self._reset(now)
        if self.faults.take("board_reset"):
            self._reset(now)
        if self._boot_at is not None:
            if now < self._boot_at:
                return  # what arrives while the bootloader runs is lost
            self._boot_at = None
            self._emit(banner_lines(self.settings))
            data = b""
        if data:
            self._receive(data, now)
        if not self._halted:
            self._process(now)
            self._chatter(now)
        self._drip(now)
        if self.world is not None:
            self.world.set_carriage_mm(self._planner.position(now))

    def next_wake(self, now: float) -> float:
        times = [now + 0.02]
        if self._outbox:
            times.append(self._next_drip)
        if self._boot_at is not None:
            times.append(self._boot_at)
        run = self._running
        if run is not None:
            times.append(max(run.ready_at, run.stall_until))
            times.append(run.last_busy + self.settings.busy_interval_s)
            planner_event = self._planner.next_event(now)
            if planner_event is not None:
                times.append(planner_event)
        elif self._queue:
            times.append(now)
        return min(times)

    # --- receiving ----------------------------------------------------------------------

    def _receive(self, data: bytes, now: float) -> None:
        self._rx.extend(data)
        while (end := self._rx.find(b"\n")) >= 0:
            raw = self._rx[:end].decode("ascii", errors="replace").strip()
            del self._rx[: end + 1]
            if raw and not self._halted:
                self._accept(raw, now)

    def _accept(self, raw: str, now: float) -> None:
        number: int | None = None
        command = raw
        if raw.startswith("N"):
            if "*" not in raw:
                self._line_error("No Checksum with line number", raw)
                return
            body, _, cs = raw.rpartition("*")
            match = re.match(r"N(-?\d+)\s*(.*)$", body)
            if match is None or not cs.strip().isdigit() or checksum(body) != int(cs):
                self._line_error("checksum mismatch", raw)
                return
            if self.faults.take("resend"):
                self._line_error("checksum mismatch", raw)
                return
            number, command = int(match.group(1)), match.group(2).strip()
            if command.startswith("M110"):
                param = re.search(r"N(-?\d+)", command)
                self._last_n = int(param.group(1)) if param else number
            elif number != self._last_n + 1:
                self._line_error("Line Number is not Last Line Number+1", raw)
                return
            else:
                self._last_n = number
        elif "*" in raw:
            self._line_error("No Line Number with checksum", raw)
            return
        word = command.split()[0].upper() if command else ""
        if self.settings.emergency_parser and word in EMERGENCY:
            self._emergency(word, now)
            if self._halted:
                return
        self._queue.append((number, command))

    def _line_error(self, message: str, raw: str) -> None:
        self.rejected.append(raw)
        self._rx.clear()
        resend = self.settings.dialect.resend_form.format(n=self._last_n + 1)
        self._emit([f"Error:{message}, Last Line: {self._last_n}", resend])
        self._ok()

    def _emergency(self, word: str, now: float) -> None:
        if word == "M112":
            self._halt()
        elif word == "M410":
            self._quick_stop(now)

    # --- executing ----------------------------------------------------------------------

    def _process(self, now: float) -> None:
        while True:
            if self._running is None:
                if not self._queue:
                    return
                number, command = self._queue.popleft()
                self.executed.append(ExecutedCommand(number, command, now))
                stall = now + self.settings.stall_s if self.faults.take("busy_stall") else 0.0
                self._running = _Running(
                    number, command, now + self.settings.latency_s, stall, last_busy=now
                )
            run = self._running
            if not self._step(run, now):
                if self._running is run and now - run.last_busy >= self.settings.busy_interval_s:
                    run.last_busy = now
                    self._emit(["echo:busy: processing"])
                return
            self._running = None
            self._emit(run.lines)
            self._ok()

    def _step(self, run: _Running, now: float) -> bool:
        """Advance the running command; True once it is done (its ``ok`` may go out)."""
        if now < run.ready_at or now < run.stall_until or self.faults.get("busy_forever"):
            return False
        word, *_ = run.command.split() or [""]
        word = word.upper()
        args = _parse_args(run.command)
        if word in ("G0", "G1"):
            if self._planner.free_blocks(now) <= 0:
                return False
            self._plan_move(args, now)
        elif word == "G28":
            if not run.started_motion:
                run.started_motion = True
                home, feed = self.settings.home_mm, self.settings.homing_feed_mm_s
                self._planner.add(home, 1e9, now, max_feed=feed)
                self._target = self.settings.home_mm
                self._offset = (0.0, 0.0, 0.0)
                return False
            if not self._planner.empty(now):
                return False
            self.homed = True
        elif word == "M400":
            if not self._planner.empty(now):
                return False
        elif word == "M114":
            position = format_position(
                self._target, self._counts(now), self.settings.dialect.count_form
            )
            if self.settings.dialect.position_on_ok:
                self._ok_text = " " + position
            else:
                run.lines.append(position)
        elif word == "M115" and self.settings.firmware_name:
            run.lines.extend(capability_lines(self.settings))
        elif word == "M503" and self.settings.report_settings:
            run.lines.extend(settings_lines(self.settings))
        elif word == "M105":
            run.lines.append("T:25.00 /0.00 B:24.90 /0.00 @:0 B@:0")
        elif word in ("G90", "G91"):
            self._relative = word == "G91"
        elif word in ("M110", "M82", "M83", "M108", "M17", "M18", "M84"):
            pass
        elif word == "M410":
            if not self.settings.emergency_parser:
                self._quick_stop(now)
        elif word == "M112":
            self._halt()
            return False
        else:
            run.lines.append(f'echo:Unknown command: "{run.command}"')
        return True

    def _plan_move(self, args: dict[str, float], now: float) -> None:
        if "F" in args and args["F"] > 0:
            self._feed_mm_s = args["F"] / 60.0
        target = list(self._target)
        for i, axis in enumerate("XYZ"):
            if axis in args:
                value = target[i] + args[axis] if self._relative else args[axis]
                # Software endstops bound the logical position; the frame bounds the carriage.
                value = min(max(value, 0.0), self.settings.bed_mm[i])
                physical = min(max(value + self._offset[i], 0.0), self.settings.bed_mm[i])
                target[i] = physical - self._offset[i]
        end = (target[0], target[1], target[2])
        self._planner.add(self._physical(end), self._feed_mm_s, now)
        self._target = end

    def _physical(self, logical: Vec3) -> Vec3:
        x, y, z = (v + o for v, o in zip(logical, self._offset, strict=True))
        return (x, y, z)

    def _logical(self, physical: Vec3) -> Vec3:
        x, y, z = (v - o for v, o in zip(physical, self._offset, strict=True))
        return (x, y, z)

    def _quick_stop(self, now: float) -> None:
        self._target = self._logical(self._planner.stop(now))
        self.homed = False

    def _halt(self) -> None:
        self._halted = True
        self._queue.clear()
        self._running = None
        self._emit(["Error:Printer halted. kill() called!"])

    def _reset(self, now: float) -> None:
        self.resets += 1
        self._offset = self._planner.stop(now)  # the carriage stays; the firmware thinks 0, 0, 0
        self._target = (0.0, 0.0, 0.0)
        self._queue.clear()
        self._rx.clear()
        self._running = None
        self._outbox.clear()
        self._last_n = 0
        self._relative = False
        self._halted = False
        self.homed = False
        self._boot_at = now + self.settings.boot_s

    # --- output -------------------------------------------------------------------------

    def _ok(self) -> None:
        text, self._ok_text = self._ok_text or self.settings.dialect.ok_suffix, ""
        if self.faults.take("drop_ok"):
            return
        if self.settings.advanced_ok:
            free = self._planner.free_blocks(self._now)
            self._emit([f"ok N{self._last_n} P{free} B{3 - min(len(self._queue), 3)}{text}"])
        else:
            self._emit([f"ok{text}"])

    def _emit(self, lines: list[str]) -> None:
        if not lines:
            return
        newline = self.settings.dialect.newline
        data = "".join(f"{line}{newline}" for line in lines).encode("ascii")
        if self.faults.take("garbage"):
            noise = bytes(self._rng.randrange(0x80, 0x100) for _ in range(self._rng.randint(3, 24)))
            cut = self._rng.randrange(len(data))
            data = data[:cut] + noise + (b"\n" if self._rng.random() < 0.5 else b"") + data[cut:]
        if self.faults.get("silent"):
            return
        if self._outbox or self.faults.get("drip"):
            self._outbox += data
            return
        self.endpoint.write(data)

    def _drip(self, now: float) -> None:
        """Send held-back output one byte per ``drip`` interval (all at once once cleared)."""
        if not self._outbox or now < self._next_drip:
            return
        interval = self.faults.get("drip")
        if not interval:
            self.endpoint.write(bytes(self._outbox))
            self._outbox.clear()
            return
        self.endpoint.write(bytes(self._outbox[:1]))
        del self._outbox[:1]
        self._next_drip = now + float(interval) / 1000.0  # type: ignore[arg-type]

    def _chatter(self, now: float) -> None:
        wait_s = self.settings.dialect.idle_wait_s
        if wait_s > 0 and self._running is None and not self._queue and now >= self._next_wait:
            self._next_wait = now + wait_s
            self._emit(["wait"])
        period = self.settings.temperature_report_s
        if period <= 0 or now < self._next_report:
            return
        self._next_report = now + period
        self._emit([" T:25.00 /0.00 B:24.90 /0.00 @:0 B@:0", "//action:notification idle"])

    def _counts(self, now: float) -> tuple[int, int, int]:
        """The stepper counts now (native: the logical position less the workspace offset)."""
        logical = self._logical(self._planner.position(now))
        s = self.settings
        x, y, z = (
            round((p - o) * k)
            for p, o, k in zip(logical, s.workspace_offset_mm, s.steps_per_mm, strict=True)
        )
        return (x, y, z)


def _parse_args(command: str) -> dict[str, float]:
    args: dict[str, float] = {}
    for word in command.split()[1:]:
        if len(word) >= 2 and word[0].isalpha():
            try:
                args[word[0].upper()] = float(word[1:])
            except ValueError:
                continue
    return args
