"""Marlin's line protocol, pure: framing, tolerant line decoding and reply classification.

Nothing here does I/O, so the host state machine and the virtual firmware share it and it
can be tested byte by byte. Framing is ``N<n> <command>*<checksum>`` where the checksum is
the XOR of every byte before ``*`` (SPEC section 5).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]

MAX_LINE_BYTES = 512
"""A line longer than this is noise (Marlin's longest reply is far shorter): drop it."""


def checksum(text: str) -> int:
    value = 0
    for byte in text.encode("ascii", errors="replace"):
        value ^= byte
    return value


def frame_line(line_number: int, command: str) -> bytes:
    body = f"N{line_number} {command}"
    return f"{body}*{checksum(body)}\n".encode("ascii")


class LineDecoder:
    """Split a byte stream into text lines, surviving garbage.

    Bytes are decoded with ``errors='replace'``; noise characters are dropped so that
    ``<noise>ok`` still reads as ``ok``; an over-long line is discarded and decoding
    resynchronises on the next newline.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self._overflowed = False
        self.discarded_lines = 0

    @property
    def pending(self) -> bool:
        """True while part of a line has arrived and its newline has not."""
        return bool(self._buffer.strip())

    def feed(self, data: bytes) -> list[str]:
        self._buffer.extend(data)
        lines: list[str] = []
        while True:
            end = self._buffer.find(b"\n")
            if end < 0:
                break
            raw = bytes(self._buffer[:end])
            del self._buffer[: end + 1]
            if self._overflowed:
                self._overflowed = False
                self.discarded_lines += 1
                continue
            text = clean_line(raw.decode("ascii", errors="replace"))
            if text:
                lines.append(text)
            elif raw.strip():
                self.discarded_lines += 1
        if len(self._buffer) > MAX_LINE_BYTES:
            self._buffer.clear()
            self._overflowed = True
        return lines


def clean_line(text: str) -> str:
    """Drop every character Marlin never sends (its protocol is printable ASCII), then trim.

    Noise bytes inserted into a line (replacement characters, control bytes) vanish and the
    line reads as sent; a line whose own characters were overwritten still fails to parse
    and the host's deadline recovers it.
    """
    return "".join(ch for ch in text if " " <= ch <= "~").strip()


@dataclass(frozen=True, slots=True)
class Ok:
    """``ok``, optionally with ADVANCED_OK fields ``N<line> P<planner free> B<buffer free>``
    and any other text after it (temperatures, or M114's position in some firmwares)."""

    line_number: int | None = None
    planner_free: int | None = None
    buffer_free: int | None = None
    text: str = field(default="", compare=False)


@dataclass(frozen=True, slots=True)
class ResendRequest:
    line_number: int


@dataclass(frozen=True, slots=True)
class Busy:
    reason: str


@dataclass(frozen=True, slots=True)
class BoardStarted:
    """The ``start`` line a Marlin board prints when it boots."""


@dataclass(frozen=True, slots=True)
class Halted:
    message: str


@dataclass(frozen=True, slots=True)
class FirmwareError:
    message: str


@dataclass(frozen=True, slots=True)
class Garbled:
    """A line that starts like a halt or error (``!!``) but is not of that form: noise."""

    line: str


@dataclass(frozen=True, slots=True)
class Chatter:
    """Unsolicited output the host ignores: ``echo:`` lines, temperatures, ``//action:``."""

    line: str


@dataclass(frozen=True, slots=True)
class Data:
    """Any other line: part of the reply to the command in flight (M114, M115 ...)."""

    line: str


MarlinEvent = (
    Ok | ResendRequest | Busy | BoardStarted | Halted | FirmwareError | Garbled | Chatter | Data
)

_RESEND = re.compile(r"^(?:Resend:\s*|rs\s+N?)(\d+)", re.IGNORECASE)
_OK_FIELD = re.compile(r"\b([NPB])(\d+)\b")
_TEMPERATURE = re.compile(r"^(?:T\d?|B):\s*-?\d")
_HALT_WORDS = r"(?:printer\s+)?(?:halted|killed|kill\(\)|kill\s+called)"
_HALT_ERROR = re.compile(rf"^Error:\s*{_HALT_WORDS}[\w .,:;()!'-]*$", re.IGNORECASE)
_HALT_BANG = re.compile(rf"^!!\s*{_HALT_WORDS}[\w .,:;()!'-]*$", re.IGNORECASE)
_ERROR_TEXT = re.compile(r"^Error:[\w .,:;()!'\"+*/=<>#-]*$")
"""Marlin's error lines are words, numbers and punctuation; anything else is noise."""


def classify(line: str) -> MarlinEvent:
    if line == "ok" or line.startswith("ok "):
        fields = {k: int(v) for k, v in _OK_FIELD.findall(line[2:])}
        return Ok(fields.get("N"), fields.get("P"), fields.get("B"), line[2:].strip())
    match = _RESEND.match(line)
    if match:
        return ResendRequest(int(match.group(1)))
    if line == "start":
        return BoardStarted()
    if line == "wait":
        return Chatter(line)  # some firmwares print it while idle
    lowered = line.lower()
    if "busy:" in lowered and (lowered.startswith("echo:busy") or lowered.startswith("busy")):
        return Busy(line.split("busy:", 1)[1].strip())
    if _HALT_ERROR.match(line) or _HALT_BANG.match(line):
        return Halted(line.removeprefix("Error:").removeprefix("!!").strip())
    if line.startswith("!!") or (line.startswith("Error:") and not _ERROR_TEXT.match(line)):
        return Garbled(line)
    if line.startswith("Error:"):
        return FirmwareError(line.removeprefix("Error:").strip())
    if line.startswith("echo:") or line.startswith("//") or _TEMPERATURE.match(line):
        return Chatter(line)
    return Data(line)


_POSITION = re.compile(
    r"X:\s*(-?\d+(?:\.\d+)?)\s+Y:\s*(-?\d+(?:\.\d+)?)\s+Z:\s*(-?\d+(?:\.\d+)?)\s+E:\s*-?\d"
)


def parse_position(lines: tuple[str, ...] | list[str]) -> Vec3 | None:
    """The commanded position of an M114 reply (the part before ``Count``), or None."""
    for line in lines:
        head = line.split("Count", 1)[0]
        match = _POSITION.search(head)
        if match:
            return (float(match.group(1)), float(match.group(2)), float(match.group(3)))
    return None


def format_position(
    target: Vec3, counts: tuple[int, int, int], count_form: str = "Count X: {x} Y:{y} Z:{z}"
) -> str:
    """M114's reply line: the commanded target, then the stepper counts in ``count_form``."""
    x, y, z = target
    cx, cy, cz = counts
    return f"X:{x:.2f} Y:{y:.2f} Z:{z:.2f} E:0.00 " + count_form.format(x=cx, y=cy, z=cz)


def parse_capabilities(lines: tuple[str, ...] | list[str]) -> tuple[str, dict[str, bool]]:
    """Firmware name and ``Cap:NAME:0|1`` flags of an M115 reply."""
    firmware = ""
    caps: dict[str, bool] = {}
    for line in lines:
        if line.startswith("FIRMWARE_NAME:"):
            firmware = line.removeprefix("FIRMWARE_NAME:").split(" SOURCE_CODE_URL")[0].strip()
        elif line.startswith("Cap:"):
            name, _, flag = line.removeprefix("Cap:").rpartition(":")
            if name:
                caps[name] = flag.strip() == "1"
    return firmware, caps


@dataclass(frozen=True, slots=True)
class FirmwareDialect:
    """What the host makes of M115's FIRMWARE_NAME: the dialect it speaks to the board."""

    firmware: str
    dialect: str
    known: bool

    def describe(self) -> str:
        """One line for the rig's events and the bring-up CLI."""
        if self.known:
            return f"{self.dialect} ({self.firmware})"
        seen = f"FIRMWARE_NAME {self.firmware!r}" if self.firmware else "no FIRMWARE_NAME"
        return f"unknown firmware ({seen} in the M115 reply): falling back to {self.dialect}"


FALLBACK_DIALECT = "Marlin 2.x"
_MARLIN_VERSION = re.compile(r"^Marlin\b\D*(\d+)", re.IGNORECASE)


def identify_firmware(firmware: str) -> FirmwareDialect:
    """Marlin 1.x or 2.x from ``FIRMWARE_NAME``; anything else falls back to Marlin 2.x.

    The reply parser accepts every variant of both (and of the emulators that report a
    Marlin name), so the fallback talks to an unknown board exactly as to Marlin 2.x; the
    emergency parser is used only when the board's ``Cap:`` lines report it.
    """
    match = _MARLIN_VERSION.match(firmware.strip())
    if match is None:
        return FirmwareDialect(firmware.strip(), FALLBACK_DIALECT, known=False)
    major = int(match.group(1))
    dialect = f"Marlin {major}.x" if major in (1, 2) else FALLBACK_DIALECT
    return FirmwareDialect(firmware.strip(), dialect, known=major in (1, 2))
