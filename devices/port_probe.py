"""What answers on a serial port: a Marlin board, the pressure regulator, or something else.

The probe sends only questions: the regulator's all-IGNORE frame (a read; every port
keeps what it is doing) and ``M115`` (Marlin's firmware report), on a line of its own so
that a Marlin board takes the binary frame for one unknown command. Nothing that moves or
adds air is ever sent. It repeats the questions every ``every_s`` (a Marlin board that the
open reset is deaf while it boots) until an answer is recognised or ``timeout_s`` passes,
then closes the port. Opening the port resets most Marlin boards (DTR): probe a gantry
only while no server drives it.
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Any, Literal

from devices.errors import DeviceError
from devices.marlin.lines import LineDecoder, parse_capabilities
from devices.regulator.protocol import ReplyDecoder, TextFrame, encode_command, make_command
from devices.serial.stream import SerialStream

Answer = Literal["marlin", "regulator", "silent", "unknown", "unavailable"]
QUESTION = encode_command(make_command({})) + b"\nM115\n"


@dataclass(frozen=True, slots=True)
class ProbeResult:
    answer: Answer
    detail: str

    def as_dict(self) -> dict[str, Any]:
        return {"answer": self.answer, "detail": self.detail}


async def probe_port(
    spec: str, *, timeout_s: float = 4.0, every_s: float = 0.5, baudrate: int = 115200
) -> ProbeResult:
    """Open ``spec``, ask, and say what answered (bounded by ``timeout_s`` after the open)."""
    try:
        stream = await SerialStream.open(spec, baudrate=baudrate, name="probed")
    except DeviceError as exc:
        return ProbeResult("unavailable", str(exc))
    try:
        return await _ask(stream, timeout_s, every_s)
    finally:
        await stream.close()


async def probe_ports(specs: list[str], **options: Any) -> list[ProbeResult]:
    """Probe every port at once (the slowest bounds the whole)."""
    return list(await asyncio.gather(*(probe_port(s, **options) for s in specs)))


async def _ask(stream: SerialStream, timeout_s: float, every_s: float) -> ProbeResult:
    loop = asyncio.get_running_loop()
    lines, frames = LineDecoder(), ReplyDecoder()
    report: list[str] | None = None
    """M115's lines, from FIRMWARE_NAME on, until its ``ok`` (the Cap: lines follow it)."""
    deadline = loop.time() + timeout_s
    next_question = loop.time()
    while (now := loop.time()) < deadline:
        if now >= next_question and report is None:
            stream.write(QUESTION)
            next_question = now + every_s
        try:
            data = await asyncio.wait_for(stream.read(), min(deadline, next_question) - now)
        except TimeoutError:
            continue
        except DeviceError as exc:
            return ProbeResult("unavailable", f"{exc}; {stream.seen()}")
        for frame in frames.feed(data):
            what = f"text frame {frame.text!r}" if isinstance(frame, TextFrame) else "status frame"
            return ProbeResult("regulator", f"answered with a regulator {what}")
        for line in lines.feed(data):
            if report is None and line.startswith("FIRMWARE_NAME:"):
                report, deadline = [], min(deadline, now + 1.0)
            if report is not None:
                report.append(line)
                if line.startswith("ok"):
                    return _marlin(report)
    if report is not None:
        return _marlin(report)
    if not stream.received:
        return ProbeResult("silent", f"no answer within {timeout_s:.1f} s")
    return ProbeResult("unknown", f"neither Marlin nor the regulator: {stream.seen()}")


def _marlin(report: list[str]) -> ProbeResult:
    firmware, flags = parse_capabilities(report)
    caps = " ".join(sorted(name for name, on in flags.items() if on))
    return ProbeResult("marlin", f"{firmware}; capabilities: {caps or 'none reported'}")
