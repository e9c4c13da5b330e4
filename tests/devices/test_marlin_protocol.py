"""The pure Marlin layer: framing, tolerant decoding and the host state machine, byte by byte."""

from __future__ import annotations

import random

import pytest

from devices.errors import BoardReset, DeviceHalted, DeviceTimeout, ProtocolError
from devices.marlin.host import MarlinHost
from devices.marlin.lines import (
    Busy,
    Chatter,
    Data,
    FirmwareError,
    Garbled,
    Halted,
    LineDecoder,
    Ok,
    ResendRequest,
    checksum,
    classify,
    frame_line,
    parse_capabilities,
    parse_position,
)


def test_frame_uses_xor_checksum_of_everything_before_the_star() -> None:
    assert frame_line(0, "M110 N0") == b"N0 M110 N0*125\n"
    body = "N7 G1 X10.000 Y20.000 Z30.000 F600.0"
    expected = 0
    for ch in body:
        expected ^= ord(ch)
    assert checksum(body) == expected
    assert frame_line(7, "G1 X10.000 Y20.000 Z30.000 F600.0") == f"{body}*{expected}\n".encode()


def test_decoder_survives_garbage_and_resyncs_on_newline() -> None:
    decoder = LineDecoder()
    lines = decoder.feed(b"\xff\xfe\x81ok\nX:1.00 Y:2")
    assert lines == ["ok"]
    assert decoder.feed(b".00 Z:3.00 E:0.00 Count X: 80 Y:160 Z:2400\n\x93\x94\n") == [
        "X:1.00 Y:2.00 Z:3.00 E:0.00 Count X: 80 Y:160 Z:2400"
    ]
    assert decoder.discarded_lines == 1
    assert decoder.feed(b"\x00" * 600) == []
    assert decoder.feed(b"tail of the noise\nok\n") == ["ok"]


@pytest.mark.parametrize(
    ("line", "event"),
    [
        ("ok", Ok()),
        ("ok N12 P15 B3", Ok(12, 15, 3)),
        ("ok T:25.00 /0.00", Ok()),
        ("Resend: 5", ResendRequest(5)),
        ("rs N9", ResendRequest(9)),
        ("echo:busy: processing", Busy("processing")),
        ("T:25.00 /0.00 B:24.90 /0.00 @:0 B@:0", Chatter("T:25.00 /0.00 B:24.90 /0.00 @:0 B@:0")),
        ("//action:notification idle", Chatter("//action:notification idle")),
        ("echo:Unknown command", Chatter("echo:Unknown command")),
        ("Cap:EMERGENCY_PARSER:1", Data("Cap:EMERGENCY_PARSER:1")),
    ],
)
def test_classify(line: str, event: object) -> None:
    assert classify(line) == event


def test_parse_m114_and_m115() -> None:
    line = "X:0.00 Y:127.00 Z:145.00 E:0.00 Count X: 0 Y:10160 Z:116000"
    assert parse_position(["echo:junk", line]) == (0.0, 127.0, 145.0)
    assert parse_position(["X:1.0 Y:"]) is None
    firmware, caps = parse_capabilities(
        ["FIRMWARE_NAME:Marlin 2.0.9.3 SOURCE_CODE_URL:x", "Cap:EMERGENCY_PARSER:1", "Cap:EEPROM:0"]
    )
    assert firmware == "Marlin 2.0.9.3"
    assert caps == {"EMERGENCY_PARSER": True, "EEPROM": False}


def started(host: MarlinHost, command: str = "G1 X1") -> bytes:
    return host.start(command, now=0.0, timeout_s=1.0)


def test_plain_ok_completes_with_payload_lines() -> None:
    host = MarlinHost()
    assert started(host, "M114").startswith(b"N0 M114*")
    assert host.feed("X:1.00 Y:2.00 Z:3.00 E:0.00 Count X: 1 Y:2 Z:3", 0.1).reply is None
    assert host.feed("T:25.00 /0.00 B:24.90 /0.00", 0.1).reply is None
    reply = host.feed("ok", 0.1).reply
    assert reply is not None and reply.lines == ("X:1.00 Y:2.00 Z:3.00 E:0.00 Count X: 1 Y:2 Z:3",)
    assert not host.busy and host.next_line_number == 1


def test_resend_request_retransmits_on_the_following_ok() -> None:
    host = MarlinHost()
    first = started(host)
    assert host.feed("Error:checksum mismatch, Last Line: -1", 0.1).write == []
    assert host.feed("Resend: 0", 0.1).write == []
    out = host.feed("ok", 0.1)
    assert out.write == [first] and out.reply is None
    reply = host.feed("ok", 0.2).reply
    assert reply is not None and reply.retransmissions == 1
    assert reply.errors == ("checksum mismatch, Last Line: -1",)


def test_lost_ok_recovers_by_retransmission_without_executing_twice() -> None:
    host = MarlinHost()
    first = started(host)
    assert host.expire(0.5).write == []
    assert host.expire(1.0).write == [first]
    # The firmware had executed line 0: it refuses the copy and asks for line 1.
    host.feed("Error:Line Number is not Last Line Number+1, Last Line: 0", 1.1)
    host.feed("Resend: 1", 1.1)
    out = host.feed("ok", 1.1)
    assert out.write == [] and out.reply is not None and out.reply.line_number == 0


def test_busy_extends_the_deadline() -> None:
    host = MarlinHost(keepalive_s=2.0)
    started(host, "M400")
    host.feed("echo:busy: processing", 0.9)
    assert host.deadline == pytest.approx(2.9)
    assert host.expire(1.5).write == []


def test_consecutive_resends_are_capped() -> None:
    host = MarlinHost(max_resends=2)
    started(host)
    for _ in range(2):
        host.feed("Resend: 0", 0.1)
        assert host.feed("ok", 0.1).write
    host.feed("Resend: 0", 0.1)
    error = host.feed("ok", 0.1).error
    assert isinstance(error, ProtocolError) and "2 consecutive" in str(error)


def test_timeouts_are_capped_as_device_timeout() -> None:
    host = MarlinHost(max_timeouts=1, retry_s=0.5)
    started(host)
    assert host.expire(1.0).write
    assert host.expire(1.4).error is None  # a retransmission has the short retry deadline
    error = host.expire(1.5).error
    assert isinstance(error, DeviceTimeout) and "did not answer 'G1 X1'" in str(error)


def test_resend_of_an_older_line_replays_from_there() -> None:
    host = MarlinHost()
    line0 = started(host)
    host.feed("ok", 0.1)
    line1 = host.start("G1 X2", now=0.2, timeout_s=1.0)
    host.feed("Resend: 0", 0.3)
    assert host.feed("ok", 0.3).write == [line0]
    assert host.feed("ok", 0.4).write == [line1]
    reply = host.feed("ok", 0.5).reply
    assert reply is not None and reply.line_number == 1


def test_out_of_band_commands_swallow_their_stray_ok() -> None:
    host = MarlinHost()
    started(host, "M400")
    assert host.out_of_band("M410") == b"M410\n"
    assert host.feed("ok", 0.1).reply is not None
    started(host, "M114")
    assert host.feed("ok", 0.2).reply is None  # the queued no-op M410 answering
    assert host.feed("ok", 0.3).reply is not None


def test_advanced_ok_for_an_earlier_line_is_stale() -> None:
    host = MarlinHost()
    started(host)
    host.feed("ok N0 P15 B3", 0.1)
    host.start("G1 X2", now=0.2, timeout_s=1.0)
    assert host.feed("ok N0 P15 B3", 0.3).reply is None
    assert host.feed("ok N1 P15 B3", 0.3).reply is not None


def test_start_and_halt_are_typed() -> None:
    host = MarlinHost()
    started(host)
    assert isinstance(host.feed("start", 0.1).error, BoardReset)
    assert host.next_line_number == 0 and not host.busy
    started(host)
    assert isinstance(host.feed("Error:Printer halted. kill() called!", 0.1).error, DeviceHalted)


def test_resend_for_an_unknown_line_is_a_protocol_error() -> None:
    host = MarlinHost()
    started(host)
    assert isinstance(host.feed("Resend: 40", 0.1).error, ProtocolError)


@pytest.mark.parametrize(
    "line",
    [
        "Error:Printer halted. kill() called!",
        "Error: Printer halted. kill() called!",
        "!! Printer halted",
        "!!halted",
        "!! killed by M112",
    ],
)
def test_well_formed_halt_lines_halt(line: str) -> None:
    assert isinstance(classify(line), Halted)


@pytest.mark.parametrize("line", ["!!", "!!x#Q7", "!!~{halted", "Error:\x7fkill"[:7] + "{}|~"])
def test_garbage_that_looks_like_a_halt_is_garbled(line: str) -> None:
    assert classify(line) == Garbled(line)


def test_firmware_errors_stay_errors() -> None:
    line = "Error:Line Number is not Last Line Number+1, Last Line: 4"
    assert classify(line) == FirmwareError("Line Number is not Last Line Number+1, Last Line: 4")


@pytest.mark.parametrize("seed", range(10))
def test_random_floods_never_read_as_a_halt(seed: int) -> None:
    """1 MB of random bytes, with ``!!`` at line starts made likely: never a halt, never a
    board reset; the host skips and counts the garbled lines."""
    rng = random.Random(seed)
    flood = bytearray(rng.randbytes(1_000_000))
    for i in range(0, len(flood) - 3, 997):
        flood[i : i + 3] = b"\n!!"
    decoder, host = LineDecoder(), MarlinHost()
    host.start("M400", now=0.0, timeout_s=1e9)
    events = [host.feed(line, 0.0) for line in decoder.feed(bytes(flood))]
    assert not [e.error for e in events if isinstance(e.error, DeviceHalted)]
    assert host.busy and host.stats["garbled_lines"] > 900


def test_a_board_busy_forever_is_given_up_on() -> None:
    host = MarlinHost(keepalive_s=2.0, busy_cap_s=10.0)
    started(host, "M400")  # deadline 1 s
    for k in range(1, 11):
        host.feed("echo:busy: processing", float(k))
        assert host.expire(float(k)).error is None
    assert host.deadline == pytest.approx(11.0)  # capped at its deadline + busy_cap_s
    error = host.expire(11.0).error
    assert isinstance(error, DeviceTimeout) and "gave up" in str(error)


def test_silence_after_keepalives_is_late_whatever_the_deadline() -> None:
    host = MarlinHost(keepalive_s=2.0, retry_s=0.5)
    line = host.start("G28", now=0.0, timeout_s=200.0)
    host.feed("echo:busy: processing", 1.0)
    assert host.deadline == pytest.approx(3.0)  # 2 s of silence after the last keep-alive
    assert host.expire(3.0).write == [line]
    assert host.expire(3.5).write == [line]  # retransmissions wait retry_s each
    error = host.expire(4.0).error
    assert isinstance(error, DeviceTimeout) and "after 2 retransmissions" in str(error)


def test_without_required_keepalives_a_long_command_waits_its_deadline() -> None:
    host = MarlinHost(keepalive_s=2.0, keepalive_required=False)
    host.start("G28", now=0.0, timeout_s=200.0)
    assert host.deadline == pytest.approx(200.0)


def test_a_reply_still_arriving_extends_the_deadline_and_is_kept() -> None:
    host = MarlinHost(retry_s=0.5)
    started(host, "M115")  # deadline 1 s
    for k, line in enumerate(["FIRMWARE_NAME:Marlin", "Cap:EEPROM:1", "Cap:EMERGENCY_PARSER:1"]):
        host.feed(line, 0.8 + 0.4 * k)
    host.heard(2.0, line_in_progress=True)  # half of the next line has arrived
    assert host.expire(2.4).write == []
    reply = host.feed("ok", 2.45).reply
    assert reply is not None and len(reply.lines) == 3 and reply.retransmissions == 0


def test_chatter_does_not_extend_the_deadline_of_a_lost_ok() -> None:
    host = MarlinHost(retry_s=0.5)
    line = started(host, "M114")
    host.feed("T:25.00 /0.00 B:24.90 /0.00", 0.9)
    host.heard(0.9, line_in_progress=False)
    assert host.expire(1.0).write == [line]
