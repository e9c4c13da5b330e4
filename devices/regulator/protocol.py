"""The pressure regulator's binary frames (SPEC section 6), byte-exact, both directions. Pure.

Host -> regulator: ``>!``, two action bytes (port 0 in the low nibble of byte 0, port 1 in
its high nibble, ports 2 and 3 likewise in byte 1), one set-point byte per port whose
action is 5 or 6 (in port order, psi = 12 * byte / 255), ``!<``.

Regulator -> host, after every valid command: ``>!``, a type byte (0: four little-endian
float32 pressures in psi; 1: ASCII text), a length byte, the payload, ``!<``.

Both decoders resynchronise: a header that does not lead to a well-formed frame (bad type,
bad length, wrong trailer) costs one byte and the search for ``>!`` resumes.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

from devices.errors import SafetyLimitExceeded

HEADER = b">!"
TRAILER = b"!<"
SETPOINT_FULL_SCALE_PSI = 12.0
PORT_COUNT = 4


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


def encode_pressures(psi: tuple[float, float, float, float]) -> bytes:
    payload = struct.pack("<4f", *psi)
    return HEADER + bytes([0, len(payload)]) + payload + TRAILER


def encode_text(text: str) -> bytes:
    payload = text.encode("ascii", errors="replace")[:255]
    return HEADER + bytes([1, len(payload)]) + payload + TRAILER


class _FrameBuffer:
    def __init__(self) -> None:
        self.buffer = bytearray()
        self.skipped_bytes = 0

    def _seek_header(self) -> bool:
        start = self.buffer.find(HEADER)
        if start < 0:
            keep = 1 if self.buffer.endswith(HEADER[:1]) else 0
            self.skipped_bytes += len(self.buffer) - keep
            del self.buffer[: len(self.buffer) - keep]
            return False
        self.skipped_bytes += start
        del self.buffer[:start]
        return True

    def _reject(self) -> None:
        self.skipped_bytes += 1
        del self.buffer[:1]


class ReplyDecoder(_FrameBuffer):
    """Regulator -> host frames from a byte stream."""

    def feed(self, data: bytes) -> list[ReplyFrame]:
        self.buffer.extend(data)
        frames: list[ReplyFrame] = []
        while self._seek_header():
            if len(self.buffer) < 4:
                break
            kind, length = self.buffer[2], self.buffer[3]
            if kind not in (0, 1) or (kind == 0 and length != 16):
                self._reject()
                continue
            end = 4 + length
            if len(self.buffer) < end + 2:
                break
            if self.buffer[end : end + 2] != TRAILER:
                self._reject()
                continue
            payload = bytes(self.buffer[4:end])
            del self.buffer[: end + 2]
            if kind == 0:
                a, b, c, d = struct.unpack("<4f", payload)
                frames.append(PressureFrame((a, b, c, d)))
            else:
                frames.append(TextFrame(payload.decode("ascii", errors="replace")))
        return frames


class CommandDecoder(_FrameBuffer):
    """Host -> regulator frames from a byte stream (the virtual regulator's side)."""

    def feed(self, data: bytes) -> list[RegulatorCommand]:
        self.buffer.extend(data)
        commands: list[RegulatorCommand] = []
        while self._seek_header():
            if len(self.buffer) < 4:
                break
            b0, b1 = self.buffer[2], self.buffer[3]
            codes = (b0 & 0xF, b0 >> 4, b1 & 0xF, b1 >> 4)
            if any(code > Action.IGNORE for code in codes):
                self._reject()
                continue
            actions = tuple(Action(code) for code in codes)
            count = sum(a.takes_setpoint for a in actions)
            end = 4 + count
            if len(self.buffer) < end + 2:
                break
            if self.buffer[end : end + 2] != TRAILER:
                self._reject()
                continue
            values = iter(self.buffer[4:end])
            setpoints = tuple(next(values) if a.takes_setpoint else None for a in actions)
            del self.buffer[: end + 2]
            commands.append(
                RegulatorCommand(
                    (actions[0], actions[1], actions[2], actions[3]),
                    (setpoints[0], setpoints[1], setpoints[2], setpoints[3]),
                )
            )
        return commands
