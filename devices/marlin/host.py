"""The Marlin host state machine, pure: lines and clock ticks in, bytes and outcomes out.

One command is in flight at a time. Each is framed with a line number and checksum and
kept in a resend buffer. The rules (SPEC section 5, and how Marlin actually behaves):

* ``ok`` completes the command on the wire; any text after it (temperatures, or M114's
  position in firmwares that put it there) ends the reply's lines; ``echo:`` lines that
  arrive meanwhile are kept apart (``Reply.echoes``: M503's report is made of them).
  ADVANCED_OK's ``N`` field lets a stale ``ok`` (one that acknowledges an earlier line) be
  recognised and ignored.
* ``Resend: n`` (or ``rs N<n>``) is always followed by an ``ok`` that belongs to the
  error, not to a command; the host acts on that ``ok``: it retransmits line ``n``, or, when
  ``n`` is the line after the one in flight, concludes the firmware already executed it
  (its ``ok`` was lost) and completes it without sending it twice. Line numbers make
  execution exactly-once: Marlin refuses a line that is not last + 1.
* Each command gets its own deadline (the driver derives it from what the command should
  take). A reply still arriving (its lines, or a line cut mid-way) pushes it to at least
  ``retry_s`` after the last byte (a slow, dripping reply is not a timeout), ``echo:busy``
  to at least ``keepalive_s`` after the keep-alive. With ``keepalive_required`` (Marlin's
  HOST_KEEPALIVE_FEATURE, on by default, reports busy every 2 s) a board silent for
  ``keepalive_s`` is late whatever the deadline.
  Nothing extends a command past ``busy_cap_s`` after its own deadline: a board answering
  busy (or noise) forever is given up on with ``DeviceTimeout``.
* A deadline that passes without ``ok`` retransmits the line on the wire (the answer to a
  dropped ``ok``) with the short ``retry_s`` deadline, at most ``max_timeouts`` times, then
  ``DeviceTimeout``. Every retransmission also counts against ``max_resends`` consecutive
  ones (a resend storm fails with ``ProtocolError``). Lines already received are kept.
* Commands sent out of band (M112/M410 through Marlin's emergency parser) are also queued
  by the firmware as no-ops that answer ``ok`` later; those stray ``ok`` are swallowed.
* ``M110`` is never completed by a resend request (the firmware accepts it whatever its
  number, so the request concerns an older line): it is sent again.
* ``start`` means the board rebooted (BoardReset); a well-formed halt line
  (``Error:Printer halted...``) means it halted (DeviceHalted). Garbled lines (noise that
  looks like neither) are skipped and counted.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from devices.errors import BoardReset, DeviceError, DeviceHalted, DeviceTimeout, ProtocolError
from devices.marlin.lines import (
    BoardStarted,
    Busy,
    Chatter,
    Data,
    FirmwareError,
    Garbled,
    Halted,
    Ok,
    ResendRequest,
    classify,
    frame_line,
)


@dataclass(frozen=True, slots=True)
class Reply:
    """A completed command: its payload lines and how hard it was to get through."""

    command: str
    line_number: int
    lines: tuple[str, ...]
    ok: Ok
    retransmissions: int
    errors: tuple[str, ...] = ()
    echoes: tuple[str, ...] = ()
    """``echo:`` lines that arrived with the reply (M503's settings report is made of them)."""


@dataclass(slots=True)
class Outcome:
    """What the driver must do after feeding the machine: write bytes, finish, or fail."""

    write: list[bytes] = field(default_factory=list)
    reply: Reply | None = None
    error: DeviceError | None = None


@dataclass(slots=True)
class _InFlight:
    command: str
    line_number: int
    wire: int
    timeout_s: float
    deadline: float
    give_up_at: float
    last_heard: float
    timeouts: int = 0
    lines: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)
    echoes: list[str] = field(default_factory=list)
    retransmissions: int = 0
    consecutive: int = 0
    after_ok: int | None = None
    """Line to send on the ``ok`` that follows a resend request (None: no request)."""
    stray_after: int = 0


class MarlinHost:
    def __init__(
        self,
        *,
        name: str = "the gantry",
        max_resends: int = 5,
        keepalive_s: float = 5.0,
        retry_s: float = 3.0,
        max_timeouts: int = 2,
        busy_cap_s: float = 30.0,
        keepalive_required: bool = True,
        history: int = 32,
    ):
        self.name = name
        self.max_resends = max_resends
        self.keepalive_s = keepalive_s
        self.retry_s = retry_s
        self.max_timeouts = max_timeouts
        self.busy_cap_s = busy_cap_s
        self.keepalive_required = keepalive_required
        self._history = history
        self._buffer: dict[int, bytes] = {}
        self._next = 0
        self._current: _InFlight | None = None
        self._stray_oks = 0
        self.stats = {
            "retransmissions": 0,
            "resend_requests": 0,
            "stale_oks": 0,
            "chatter": 0,
            "garbled_lines": 0,
        }

    @property
    def busy(self) -> bool:
        return self._current is not None

    @property
    def deadline(self) -> float | None:
        return self._effective_deadline(self._current) if self._current else None

    def _effective_deadline(self, current: _InFlight) -> float:
        deadline = current.deadline
        if self.keepalive_required:
            deadline = min(deadline, current.last_heard + self.keepalive_s)
        return min(deadline, current.give_up_at)

    @property
    def in_flight(self) -> str | None:
        return self._current.command if self._current else None

    @property
    def next_line_number(self) -> int:
        return self._next

    def reset_numbering(self) -> None:
        """Forget line numbers (before ``M110 N0``, or after the board rebooted)."""
        self._buffer.clear()
        self._next = 0
        self._current = None
        self._stray_oks = 0

    def start(self, command: str, *, now: float, timeout_s: float) -> bytes:
        if self._current is not None:
            raise ProtocolError(f"{command!r} started while {self._current.command!r} is in flight")
        number = self._next
        data = frame_line(number, command)
        self._buffer[number] = data
        self._buffer.pop(number - self._history, None)
        self._next = number + 1
        self._current = _InFlight(
            command,
            number,
            number,
            timeout_s,
            now + timeout_s,
            give_up_at=now + timeout_s + self.busy_cap_s,
            last_heard=now,
        )
        return data

    def heard(self, now: float, *, line_in_progress: bool) -> None:
        """Bytes arrived: the board is alive. A line still arriving (a slow, dripping reply)
        pushes the deadline out; complete chatter lines do not (a lost ``ok`` stays lost)."""
        current = self._current
        if current is not None:
            current.last_heard = now
            if line_in_progress:
                self._extend(current, now)

    def _extend(self, current: _InFlight, now: float) -> None:
        current.deadline = max(current.deadline, now + self.retry_s)

    def out_of_band(self, command: str) -> bytes:
        """An unnumbered emergency-parser command; its later no-op ``ok`` is swallowed."""
        if self._current is not None:
            self._current.stray_after += 1
        else:
            self._stray_oks += 1
        return f"{command}\n".encode("ascii")

    def abandon(self) -> None:
        """Drop the command in flight (its caller gave up); line numbering carries on.

        Its ``ok`` may still come: it is counted as stray so that it cannot acknowledge the
        next command (if it never comes, the next command's deadline recovers).
        """
        if self._current is not None:
            self._stray_oks += 1 + self._current.stray_after
        self._current = None

    def feed(self, line: str, now: float) -> Outcome:
        event = classify(line)
        current = self._current
        if isinstance(event, BoardStarted):
            self.reset_numbering()
            return Outcome(error=BoardReset(f"{self.name} reset (it printed 'start')"))
        if isinstance(event, Halted):
            self._current = None
            return Outcome(error=DeviceHalted(f"the gantry firmware halted: {event.message}"))
        if isinstance(event, Chatter):
            self.stats["chatter"] += 1
            if current is not None and event.line.startswith("echo:") and self._answering(current):
                current.echoes.append(event.line)
            return Outcome()
        if isinstance(event, Garbled):
            self.stats["garbled_lines"] += 1
            return Outcome()
        if current is None:
            if isinstance(event, Ok):
                if self._stray_oks:
                    self._stray_oks -= 1
                else:
                    self.stats["stale_oks"] += 1
            return Outcome()
        current.last_heard = max(current.last_heard, now)
        if isinstance(event, Busy):
            current.deadline = max(current.deadline, now + self.keepalive_s)
            return Outcome()
        if isinstance(event, FirmwareError):
            current.errors.append(event.message)
            return Outcome()
        if isinstance(event, Data):
            if self._answering(current):
                current.lines.append(event.line)
                self._extend(current, now)  # the reply is arriving: its ok follows
            return Outcome()
        if isinstance(event, ResendRequest):
            return self._on_resend(current, event.line_number)
        return self._on_ok(current, event, now)

    @staticmethod
    def _answering(current: _InFlight) -> bool:
        """Whether lines arriving now answer the command in flight (not a resent older one)."""
        return current.wire == current.line_number and current.after_ok is None

    def expire(self, now: float) -> Outcome:
        """The deadline passed without an ``ok``: act on a pending request or retransmit."""
        current = self._current
        if current is None or now < self._effective_deadline(current):
            return Outcome()
        target = current.after_ok if current.after_ok is not None else current.wire
        current.after_ok = None
        if target > current.line_number:
            return self._complete(current, Ok())
        what = f"{current.command!r} (line {current.line_number})"
        if now >= current.give_up_at:
            return self._fail(
                DeviceTimeout(
                    f"{self.name} gave no 'ok' for {what} within {current.timeout_s:.1f} s and"
                    f" {self.busy_cap_s:.1f} s of keep-alives after it; gave up"
                )
            )
        current.timeouts += 1
        if current.timeouts > self.max_timeouts:
            return self._fail(
                DeviceTimeout(
                    f"{self.name} did not answer {what}: silent for"
                    f" {now - current.last_heard:.1f} s after {self.max_timeouts}"
                    " retransmissions"
                )
            )
        outcome = self._send(current, target, now, timeout_s=self.retry_s)
        if outcome.error is not None:
            outcome.error = DeviceTimeout(
                f"no 'ok' from {self.name} for {what} after"
                f" {current.consecutive - 1} retransmissions"
            )
        return outcome

    def _on_resend(self, current: _InFlight, requested: int) -> Outcome:
        self.stats["resend_requests"] += 1
        if requested not in self._buffer and requested != current.line_number + 1:
            return self._fail(
                ProtocolError(f"the firmware asked for line {requested}, not in the buffer")
            )
        if requested > current.wire + 1:
            return self._fail(
                ProtocolError(
                    f"the firmware asked for line {requested} ahead of line {current.wire}"
                )
            )
        # M110 is accepted whatever its number, so a request can only concern a line sent
        # before it (a reboot's leftovers): send M110 again rather than assume it arrived.
        is_m110 = current.command.startswith("M110")
        current.after_ok = current.line_number if is_m110 else requested
        return Outcome()

    def _on_ok(self, current: _InFlight, ok: Ok, now: float) -> Outcome:
        if current.after_ok is None and self._stray_oks:
            self._stray_oks -= 1
            return Outcome()
        if current.after_ok is not None:
            target = current.after_ok
            current.after_ok = None
            if target <= current.line_number:
                return self._send(current, target, now)
            return self._complete(current, ok)
        if ok.line_number is not None and ok.line_number < current.wire:
            self.stats["stale_oks"] += 1
            return Outcome()
        if current.wire < current.line_number:
            current.consecutive = 0
            return self._send(current, current.wire + 1, now, counts=False)
        return self._complete(current, ok)

    def _send(
        self,
        current: _InFlight,
        number: int,
        now: float,
        counts: bool = True,
        timeout_s: float | None = None,
    ) -> Outcome:
        if counts:
            current.consecutive += 1
            current.retransmissions += 1
            self.stats["retransmissions"] += 1
            if current.consecutive > self.max_resends:
                return self._fail(
                    ProtocolError(
                        f"gave up on {current.command!r} (line {current.line_number}) after"
                        f" {self.max_resends} consecutive retransmissions"
                    )
                )
        current.wire = number
        current.deadline = now + (current.timeout_s if timeout_s is None else timeout_s)
        current.give_up_at = max(current.give_up_at, current.deadline + self.busy_cap_s)
        current.last_heard = now
        return Outcome(write=[self._buffer[number]])

    def _fail(self, error: DeviceError) -> Outcome:
        """The command in flight fails: drop it and report ``error``."""
        self._current = None
        return Outcome(error=error)

    def _complete(self, current: _InFlight, ok: Ok) -> Outcome:
        self._current = None
        self._stray_oks += current.stray_after
        lines = (*current.lines, ok.text) if ok.text else tuple(current.lines)
        reply = Reply(
            current.command,
            current.line_number,
            lines,
            ok,
            current.retransmissions,
            tuple(current.errors),
            tuple(current.echoes),
        )
        return Outcome(reply=reply)
