"""The Marlin driver against the virtual Marlin over real pseudo-terminals, fault by fault.

Each fault test asserts what the driver did and, from the firmware's own log of executed
commands, that no command was lost or executed twice.
"""

from __future__ import annotations

import asyncio
import os
import select
import socket
import threading

import pytest

from devices.errors import (
    BoardReset,
    DeviceHalted,
    NotConnected,
    NotHomed,
    SafetyLimitExceeded,
)
from devices.marlin.driver import MarlinGantry
from devices.marlin.virtual import VirtualMarlinSettings
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_TIMEOUTS, executed


async def test_connect_handshake_reads_capabilities(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    assert gantry.capabilities.emergency_parser
    assert gantry.capabilities.firmware.startswith("Marlin")
    assert executed(hardware)[:5] == ["M110 N0", "M115", "G90", "M114", "M503"]
    assert [c.line_number for c in hardware.gantry.executed[:5]] == [0, 1, 2, 3, 4]
    assert gantry.steps_per_mm == (80.0, 80.0, 800.0)  # from M503's M92 line
    assert gantry.stats["chatter"] > 0  # the banner's echo lines were ignored


async def test_moves_take_feedrate_limited_time_and_settle(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.home()
    sent = await gantry.move(30.0, 40.0, 1.0, feed_mm_s=1000.0)
    # 1000 mm/s is clipped so that Z (1 mm of a 50.01 mm path) stays under 5 mm/s.
    assert sent.command == "G1 X30.000 Y40.000 Z1.000 F15002.9"
    loop = asyncio.get_running_loop()
    t0 = loop.time()
    assert await gantry.settled_position() == (30.0, 40.0, 1.0)
    assert loop.time() - t0 == pytest.approx(50.01 / 250.0, abs=0.06)
    assert hardware.gantry.carriage_mm(loop.time()) == pytest.approx((30.0, 40.0, 1.0))


async def test_limits_are_enforced_before_sending(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    before = len(hardware.gantry.executed)
    with pytest.raises(SafetyLimitExceeded, match="outside the workspace"):
        await gantry.move(10.0, 600.0, 0.0)
    with pytest.raises(SafetyLimitExceeded):
        await gantry.move(float("nan"), 0.0, 0.0)
    with pytest.raises(SafetyLimitExceeded):
        await gantry.move(1.0, 0.0, 0.0, feed_mm_s=-5.0)
    assert len(hardware.gantry.executed) == before


async def test_dropped_ok_is_recovered_without_duplicate(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    hardware.inject("gantry.drop_ok=2")
    await gantry.move(10.0, 0.0, 0.0)
    await gantry.move(20.0, 0.0, 0.0)
    assert await gantry.settled_position() == (20.0, 0.0, 0.0)
    assert hardware.gantry.faults.fired["drop_ok"] == 2
    assert gantry.stats["retransmissions"] >= 1
    assert executed(hardware, "G1") == [
        "G1 X10.000 Y0.000 Z0.000 F18000.0",
        "G1 X20.000 Y0.000 Z0.000 F18000.0",
    ]
    assert hardware.gantry.rejected  # the retransmitted copies were refused


async def test_resend_requests_are_answered_from_the_buffer(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    hardware.inject("gantry.resend=3")
    for x in (5.0, 6.0, 7.0):
        await gantry.move(x, 0.0, 0.0)
    assert gantry.stats["resend_requests"] == 3
    assert [c.split()[1] for c in executed(hardware, "G1")] == ["X5.000", "X6.000", "X7.000"]
    numbers = [c.line_number for c in hardware.gantry.executed]
    assert numbers == list(range(len(numbers)))


async def test_garbage_bytes_are_tolerated(hardware: VirtualHardware, gantry: MarlinGantry) -> None:
    hardware.inject("gantry.garbage=12")
    positions = [await gantry.position() for _ in range(12)]
    assert positions == [(0.0, 0.0, 0.0)] * 12
    assert hardware.gantry.faults.fired["garbage"] == 12
    numbers = [c.line_number for c in hardware.gantry.executed]
    assert numbers == list(range(len(numbers)))
    # handshake + homing + 12 queries + re-queries of replies whose line the noise split in two
    assert executed(hardware).count("M114") == 14 + gantry.stats["position_requeries"]


async def test_busy_keeps_a_stalled_command_alive(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    hardware.inject("gantry.busy_stall=1")
    await gantry.move(1.0, 1.0, 0.0)  # stalls 1 s; ack deadline is 0.4 s, busy every 0.15 s
    assert gantry.stats["retransmissions"] == 0
    assert [c[:17] for c in executed(hardware, "G1")] == ["G1 X1.000 Y1.000 "]


async def test_board_reset_aborts_then_reconnects_cleanly(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.home()
    hardware.inject("gantry.board_reset")
    with pytest.raises(BoardReset):
        await gantry.settled_position()
        await asyncio.sleep(0.2)
        await gantry.settled_position()
    assert not gantry.homed
    with pytest.raises(NotHomed, match=r"reset \(it printed 'start'\).*G1 was not sent"):
        await gantry.move(3.0, 0.0, 0.0)  # the board believes it is at 0, 0, 0: not sent
    await gantry.home()
    await gantry.move(3.0, 0.0, 0.0)
    after = [c.command for c in hardware.gantry.executed][-8:]
    assert after[:7] == ["M110 N0", "M115", "G90", "M114", "M503", "G28", "M114"]
    assert after[7].startswith("G1 X3.000")
    assert hardware.gantry.resets == 2


async def test_disconnect_fails_with_a_clear_reason(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    hardware.inject("gantry.disconnect")
    await asyncio.sleep(0.1)
    with pytest.raises(NotConnected, match="disconnected"):
        await gantry.position()
    assert not gantry.connected


async def test_emergency_stop_goes_out_of_band_during_m400(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.move(0.0, 0.0, 4.0)  # 0.8 s at 5 mm/s
    waiting = asyncio.ensure_future(gantry.settled_position())
    await asyncio.sleep(0.2)
    assert await gantry.emergency_stop() == "M112"
    with pytest.raises(DeviceHalted, match="halted"):
        await waiting
    with pytest.raises(DeviceHalted):
        await gantry.position()
    assert executed(hardware)[-1] == "M400"  # M112 acted on receipt, never queued


async def test_quick_stop_aborts_the_move_in_flight(
    hardware: VirtualHardware, gantry: MarlinGantry
) -> None:
    await gantry.move(0.0, 0.0, 5.0)  # 1 s
    waiting = asyncio.ensure_future(gantry.settled_position())
    await asyncio.sleep(0.3)
    await gantry.quick_stop()
    *_, z = await waiting
    assert 0.5 < z < 3.0
    sent = len(hardware.gantry.executed)
    with pytest.raises(NotConnected, match=r"stopped \(quick stop \(M410\)\); G1 was not sent"):
        await gantry.move(0.0, 0.0, 0.0)  # the stop is latched until the next connect
    await asyncio.sleep(0.05)
    assert hardware.gantry.executed[sent:] == []
    await gantry.connect()
    assert await gantry.move(0.0, 0.0, 0.0)  # the stray ok of the queued no-op is swallowed
    assert await gantry.settled_position() == (0.0, 0.0, 0.0)


async def test_board_without_reset_on_open_needs_no_banner() -> None:
    settings = VirtualMarlinSettings(reset_on_open=False, latency_s=0.003)
    with VirtualHardware(gantry=settings) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        assert await driver.position() == (0.0, 0.0, 0.0)
        await driver.close()
        assert hw.gantry.resets == 0


async def test_unopenable_port_is_a_clear_error(tmp_path: os.PathLike[str]) -> None:
    driver = MarlinGantry(os.path.join(tmp_path, "no-such-tty"), timeouts=FAST_TIMEOUTS)
    with pytest.raises(NotConnected, match="cannot open the gantry port"):
        await driver.connect()


def test_fast_settings_keep_marlin_defaults_where_it_matters() -> None:
    assert FAST_MARLIN.max_feed_mm_s == (300.0, 300.0, 5.0)
    assert FAST_MARLIN.emergency_parser


async def test_driver_works_over_a_socket_url(hardware: VirtualHardware) -> None:
    """A ser2net-style TCP bridge to the port: any pyserial URL with a descriptor works."""
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]
    stop = threading.Event()

    def bridge() -> None:
        connection, _ = listener.accept()
        tty_fd = os.open(hardware.ports.gantry, os.O_RDWR | os.O_NOCTTY)
        try:
            while not stop.is_set():
                ready, _, _ = select.select([connection, tty_fd], [], [], 0.05)
                if connection in ready:
                    data = connection.recv(4096)
                    if not data:
                        return
                    os.write(tty_fd, data)
                if tty_fd in ready:
                    connection.sendall(os.read(tty_fd, 4096))
        finally:
            os.close(tty_fd)
            connection.close()

    relay = threading.Thread(target=bridge, daemon=True)
    relay.start()
    driver = MarlinGantry(f"socket://127.0.0.1:{port}", timeouts=FAST_TIMEOUTS)
    try:
        await driver.connect()
        await driver.move(7.0, 8.0, 0.0)
        assert await driver.settled_position() == (7.0, 8.0, 0.0)
    finally:
        await driver.close()
        stop.set()
        relay.join(timeout=2)
        listener.close()
