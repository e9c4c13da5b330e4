"""The pressure regulator's binary frames (SPEC section 6), byte-exact, both directions. Pure.

Host -> regulator: ``>!``, two action bytes (port 0 in the low nibble of byte 0, port 1 in
its high nibble, ports 2 and 3 likewise in byte 1), one set-point byte per port whose
action is 5 or 6 (in port order, psi = 12 * byte / 255), ``!<``.

Regulator -> host, after every valid command: ``>!``, a type byte (0: four little-endian
float32 pressures in psi; 1: ASCII text), a length byte, the payload, ``!<``.

Both decoders resynchronise: a header that does not lead to a well-formed frame (bad type,
bad length, a text longer than ``MAX_TEXT_BYTES``, wrong trailer) costs one byte and the
search for ``>!`` resumes; so does a header whose frame is still incomplete when a complete
frame starts inside it.
"""

from __future__ import annotations

import struct
from abc import ABC, abstractmethod
from dataclasses import dataclass
from enum import IntEnum
from typing import Generic, TypeVar

from devices.errors import SafetyLimitExceeded

HEADER = b">!"
TRAILER = b"!<"
SETPOINT_FULL_SCALE_PSI = 12.0
PORT_COUNT = 4
MAX_TEXT_BYTES = 64
"""Longest text payload a regulator frame may carry (its banner is 27 bytes); a header
announcing more is a false header."""


class Port(IntEnum):
    MUSCLE = 0
    JAW1 = 1
    JAW2 = 2
    JAW3 = 3


JAWS = (Port.JAW1, Port.JAW2, Port.JAW3)


def port_of(value: object) -> Port:
    """A port from its number or name (``muscle``, ``jaw1`` .. ``jaw3``)."""
    if isinstance(value, Port):
        return value
    text = str(value).strip().upper()
    if text.isdigit():
        return Port(int(text))
    return Port[text]


class Action(IntEnum):
    HOLD = 0
    INFLATE = 1
    VACUUM = 2
    START = 3
    OPEN = 4
    INFLATE_AND_STOP = 5
    INFLATE_AND_MODULATE = 6
    IGNORE = 7

    @property
    def takes_setpoint(self) -> bool:
        return self in (Action.INFLATE_AND_STOP, Action.INFLATE_AND_MODULATE)


def setpoint_byte(psi: float) -> int:
    if not 0.0 <= psi <= SETPOINT_FULL_SCALE_PSI:
        raise SafetyLimitExceeded(
            f"set-point {psi} psi is outside the regulator's 0..{SETPOINT_FULL_SCALE_PSI} psi"
        )
    return round(psi * 255 / SETPOINT_FULL_SCALE_PSI)


def setpoint_psi(byte: int) -> float:
    return SETPOINT_FULL_SCALE_PSI * byte / 255


@dataclass(frozen=True, slots=True)
class RegulatorCommand:
    """Four actions and, for ports whose action takes one, the set-point byte."""

    actions: tuple[Action, Action, Action, Action]
    setpoint_bytes: tuple[int | None, int | None, int | None, int | None]

    def setpoint(self, port: Port) -> float | None:
        value = self.setpoint_bytes[port]
        return None if value is None else setpoint_psi(value)


def make_command(
    actions: dict[Port, Action], setpoints: dict[Port, float] | None = None
) -> RegulatorCommand:
    """Build a command; ports not named are IGNORE. Raises for a missing/extra set-point."""
    setpoints = setpoints or {}
    acts = [actions.get(p, Action.IGNORE) for p in Port]
    values: list[int | None] = []
    for port, action in zip(Port, acts, strict=True):
        if action.takes_setpoint:
            if port not in setpoints:
                raise SafetyLimitExceeded(f"{action.name} on {port.name} needs a set-point")
            values.append(setpoint_byte(setpoints[port]))
        else:
            values.append(None)
    return RegulatorCommand(
        (acts[0], acts[1], acts[2], acts[3]), (values[0], values[1], values[2], values[3])
    )


def encode_command(command: RegulatorCommand) -> bytes:
    a = command.actions
    body = bytes([a[0] | (a[1] << 4), a[2] | (a[3] << 4)])
    body += bytes(b for b in command.setpoint_bytes if b is not None)
    return HEADER + body + TRAILER


@dataclass(frozen=True, slots=True)
class PressureFrame:
    psi: tuple[float, float, float, float]


@dataclass(frozen=True, slots=True)
class TextFrame:
    text: str


ReplyFrame = PressureFrame | TextFrame
F = TypeVar("F")


def encode_pressures(psi: tuple[float, float, float, float]) -> bytes:
    payload = struct.pack("<4f", *psi)
    return HEADER + bytes([0, len(payload)]) + payload + TRAILER


def encode_text(text: str) -> bytes:
    payload = text.encode("ascii", errors="replace")[:MAX_TEXT_BYTES]
    return HEADER + bytes([1, len(payload)]) + payload + TRAILER


_INCOMPLETE = "incomplete"
_INVALID = "invalid"


class _FrameBuffer(ABC, Generic[F]):
    """The resynchronising search both decoders share.

    A header that does not lead to a well-formed frame (bad type, bad length, wrong
    trailer) costs one byte. A header whose frame is still incomplete is dropped too as
    soon as a complete, valid frame starts at a later header inside it: a real frame never
    contains another, so the first header was noise (e.g. one announcing 240 bytes).
    """

    def __init__(self) -> None:
        self.buffer = bytearray()
        self.skipped_bytes = 0

    @abstractmethod
    def _frame_at(self, i: int) -> tuple[F, int] | str:
        """The frame starting at ``buffer[i]`` (a header) and its end, or why not."""

    def feed_frames(self, data: bytes) -> list[F]:
        self.buffer.extend(data)
        frames: list[F] = []
        while self._seek_header():
            found = self._frame_at(0)
            if found == _INVALID:
                self._skip(1)
                continue
            if found == _INCOMPLETE:
                later = self._later_frame()
                if later is None:
                    break
                self._skip(later)
                continue
            assert not isinstance(found, str)
            frame, end = found
            del self.buffer[:end]
            frames.append(frame)
        return frames

    def _later_frame(self) -> int | None:
        j = self.buffer.find(HEADER, 1)
        while j >= 0:
            if not isinstance(self._frame_at(j), str):
                return j
            j = self.buffer.find(HEADER, j + 1)
        return None

    def _seek_header(self) -> bool:
        start = self.buffer.find(HEADER)
        if start < 0:
            keep = 1 if self.buffer.endswith(HEADER[:1]) else 0
            self._skip(len(self.buffer) - keep)
            return False
        self._skip(start)
        return True

    def _skip(self, count: int) -> None:
        self.skipped_bytes += count
        del self.buffer[:count]


class ReplyDecoder(_FrameBuffer[ReplyFrame]):
    """Regulator -> host frames from a byte stream."""

    def feed(self, data: bytes) -> list[ReplyFrame]:
        return self.feed_frames(data)

    def _frame_at(self, i: int) -> tuple[ReplyFrame, int] | str:
        buf = self.buffer
        if len(buf) < i + 4:
            return _INCOMPLETE
        kind, length = buf[i + 2], buf[i + 3]
        if kind not in (0, 1) or (kind == 0 and length != 16) or length > MAX_TEXT_BYTES:
            return _INVALID
        end = i + 4 + length
        if len(buf) < end + 2:
            return _INCOMPLETE
        if buf[end : end + 2] != TRAILER:
            return _INVALID
        payload = bytes(buf[i + 4 : end])
        if kind == 0:
            a, b, c, d = struct.unpack("<4f", payload)
            return PressureFrame((a, b, c, d)), end + 2
        return TextFrame(payload.decode("ascii", errors="replace")), end + 2


class CommandDecoder(_FrameBuffer[RegulatorCommand]):
    """Host -> regulator frames from a byte stream (the virtual regulator's side)."""

    def feed(self, data: bytes) -> list[RegulatorCommand]:
        return self.feed_frames(data)

    def _frame_at(self, i: int) -> tuple[RegulatorCommand, int] | str:
        buf = self.buffer
        if len(buf) < i + 4:
            return _INCOMPLETE
        b0, b1 = buf[i + 2], buf[i + 3]
        codes = (b0 & 0xF, b0 >> 4, b1 & 0xF, b1 >> 4)
        if any(code > Action.IGNORE for code in codes):
            return _INVALID
        actions = tuple(Action(code) for code in codes)
        end = i + 4 + sum(a.takes_setpoint for a in actions)
        if len(buf) < end + 2:
            return _INCOMPLETE
        if buf[end : end + 2] != TRAILER:
            return _INVALID
        values = iter(buf[i + 4 : end])
        setpoints = tuple(next(values) if a.takes_setpoint else None for a in actions)
        command = RegulatorCommand(
            (actions[0], actions[1], actions[2], actions[3]),
            (setpoints[0], setpoints[1], setpoints[2], setpoints[3]),
        )
        return command, end + 2
