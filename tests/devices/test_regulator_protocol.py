"""The regulator's frames, byte-exact, and resynchronisation on corrupt or partial frames."""

from __future__ import annotations

import struct

import pytest

from devices.errors import SafetyLimitExceeded
from devices.regulator.protocol import (
    MAX_TEXT_BYTES,
    Action,
    CommandDecoder,
    Port,
    PressureFrame,
    ReplyDecoder,
    TextFrame,
    encode_command,
    encode_pressures,
    encode_text,
    make_command,
    setpoint_byte,
    setpoint_psi,
)


def test_command_frame_is_byte_exact() -> None:
    command = make_command(
        {
            Port.MUSCLE: Action.INFLATE_AND_MODULATE,
            Port.JAW1: Action.HOLD,
            Port.JAW2: Action.INFLATE_AND_STOP,
            Port.JAW3: Action.OPEN,
        },
        {Port.MUSCLE: 6.0, Port.JAW2: 1.0},
    )
    # port0 = 6 (low nibble), port1 = 0 (high); port2 = 5 (low), port3 = 4 (high);
    # then set-points of ports 0 and 2: round(6 * 255 / 12) = 128, round(255 / 12) = 21.
    assert encode_command(command) == b">!" + bytes([0x06, 0x45, 128, 21]) + b"!<"
    assert command.setpoint(Port.JAW2) == pytest.approx(12 * 21 / 255)


def test_ports_not_named_are_ignored_and_need_no_setpoint() -> None:
    assert encode_command(make_command({})) == b">!\x77\x77!<"


def test_setpoint_encoding_bounds() -> None:
    assert setpoint_byte(12.0) == 255 and setpoint_byte(0.0) == 0
    assert setpoint_psi(255) == 12.0
    with pytest.raises(SafetyLimitExceeded):
        setpoint_byte(12.5)
    with pytest.raises(SafetyLimitExceeded, match="needs a set-point"):
        make_command({Port.JAW1: Action.INFLATE_AND_STOP})


def test_reply_frames_decode_pressures_and_text() -> None:
    frame = encode_pressures((1.0, 0.5, 0.25, 2.0))
    assert frame == b">!\x00\x10" + struct.pack("<4f", 1.0, 0.5, 0.25, 2.0) + b"!<"
    decoder = ReplyDecoder()
    assert decoder.feed(encode_text("ready") + frame) == [
        TextFrame("ready"),
        PressureFrame((1.0, 0.5, 0.25, 2.0)),
    ]


def test_reply_decoder_resyncs_after_noise_and_partial_frames() -> None:
    good = encode_pressures((3.0, 1.0, 1.0, 1.0))
    decoder = ReplyDecoder()
    stream = b"\x13>!\x00\x10\x01\x02" + b">!\x09" + good[:9]
    assert decoder.feed(stream) == []
    assert decoder.feed(good[9:] + good) == [PressureFrame((3.0, 1.0, 1.0, 1.0))] * 2
    assert decoder.skipped_bytes > 0


def test_reply_decoder_handles_byte_by_byte_delivery() -> None:
    decoder = ReplyDecoder()
    frames = []
    for byte in encode_pressures((0.0, 1.0, 2.0, 3.0)):
        frames += decoder.feed(bytes([byte]))
    assert frames == [PressureFrame((0.0, 1.0, 2.0, 3.0))]


def test_command_decoder_roundtrip_and_resync() -> None:
    command = make_command({Port.JAW3: Action.INFLATE_AND_MODULATE}, {Port.JAW3: 2.0})
    decoder = CommandDecoder()
    noisy = b"\xff>!\x06" + b">!\x06\x77\x10XX" + encode_command(command)
    assert decoder.feed(noisy) == [command]


@pytest.mark.parametrize("length", [16, 40, 64, 240])
def test_a_false_text_header_does_not_hide_the_real_frame(length: int) -> None:
    """Noise that looks like a text header announcing ``length`` bytes, then a real reply:
    the reply is decoded at once, not after ``length`` more bytes that never come."""
    good = encode_pressures((3.0, 1.0, 1.0, 1.0))
    decoder = ReplyDecoder()
    assert decoder.feed(b">!\x01" + bytes([length]) + good) == [PressureFrame((3.0, 1.0, 1.0, 1.0))]
    assert decoder.skipped_bytes == 4
    assert decoder.feed(good) == [PressureFrame((3.0, 1.0, 1.0, 1.0))]


def test_a_false_header_split_across_reads_resyncs_once_the_real_frame_completes() -> None:
    good = encode_pressures((0.5, 1.0, 1.5, 2.0))
    decoder = ReplyDecoder()
    assert decoder.feed(b"\x00>!\x01\xf0" + good[:10]) == []
    assert decoder.feed(good[10:]) == [PressureFrame((0.5, 1.0, 1.5, 2.0))]


def test_text_longer_than_the_maximum_is_a_false_header() -> None:
    decoder = ReplyDecoder()
    too_long = b">!\x01" + bytes([MAX_TEXT_BYTES + 1]) + b"x" * (MAX_TEXT_BYTES + 1) + b"!<"
    assert decoder.feed(too_long + encode_text("ok")) == [TextFrame("ok")]
