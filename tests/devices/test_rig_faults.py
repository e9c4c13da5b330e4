"""``HardwareRig`` under device faults: bounded steps, one stop that wins every race, the
first fault as the reason, pneumatic watchdogs, and a clock that starts with the trial."""

from __future__ import annotations

import asyncio
import contextlib
import time
from dataclasses import replace

import pytest

from controllers import GrasperController
from devices.errors import DeviceError, DeviceTimeout, NotConnected, PneumaticFault
from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.marlin.settings import MarlinTimeouts
from devices.regulator.driver import SAFE_ACTIONS
from devices.regulator.protocol import JAWS, Action, Port
from devices.regulator.watchdogs import WatchdogSettings
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware
from sim.episode import run_episode
from sim.task import TaskSpec
from tests.devices.conftest import FAST_TIMEOUTS
from tests.devices.test_hardware_rig import is_safe


def rig_on(
    hw: VirtualHardware,
    timeouts: MarlinTimeouts | None = FAST_TIMEOUTS,
    watchdogs: WatchdogSettings | None = None,
) -> HardwareRig:
    settings = HardwareRigSettings(jaw_timeout_s=2.0, watchdogs=watchdogs or WatchdogSettings())
    return HardwareRig.from_ports(
        hw.ports.gantry,
        hw.ports.regulator,
        kind="virtual",
        settings=settings,
        gantry_timeouts=timeouts,
        regulator_timeout_s=0.15,
    )


async def step(rig: HardwareRig, contraction_mm: float = 12.0) -> None:
    obs = await rig.read()
    x, y, z = obs.grasper
    await rig.send(Command(x + 0.01, y, z, contraction_mm))


async def test_a_silent_gantry_ends_the_step_safe_within_its_limit(
    hardware: VirtualHardware,
) -> None:
    rig = rig_on(hardware, timeouts=MarlinTimeouts())  # the real board's deadlines (3 s and up)
    await rig.connect()
    await step(rig)
    hardware.inject("gantry.silent")
    t0 = time.monotonic()
    with pytest.raises(DeviceTimeout, match=r"the gantry on .* did not answer within 1.10 s"):
        for _ in range(20):
            await step(rig)
    assert time.monotonic() - t0 < 1.8  # one period + the 1 s margin, then the stop
    await asyncio.sleep(0.05)
    assert is_safe(hardware)
    await rig.close()


async def test_a_silent_regulator_is_the_reason_and_the_stop_runs_once(
    hardware: VirtualHardware,
) -> None:
    """The episode's own stop after the failure must neither wait again nor replace the
    regulator's timeout by the stop's failure."""
    rig = rig_on(hardware)
    await rig.connect()
    injected: list[float] = []

    def on_step(record: object) -> None:
        if len(injected) == 0 and hardware.regulator.executed:
            hardware.inject("regulator.silent")
            injected.append(time.monotonic())

    frames_before = len(hardware.regulator.executed)
    dropout = r"regulator dropout: the regulator on .* sent no frame"
    with pytest.raises(DeviceTimeout, match=dropout):
        await run_episode(rig, GrasperController.load(), TaskSpec(), on_step=on_step)
    assert time.monotonic() - injected[0] < 3.0  # 1.1 s step limit + a 1 s stop, once
    frames = hardware.regulator.executed[frames_before:]
    vents = [f for f in frames if f.command.actions[Port.MUSCLE] == Action.OPEN]
    # One stop: its frame and the driver's 3 retries (the silent regulator executes them all).
    assert len(vents) == rig.regulator.retries + 1
    assert is_safe(hardware)
    await rig.close()


@pytest.mark.parametrize("delay_s", [0.21, 0.227, 0.243, 0.262])
async def test_estop_during_a_step_in_flight_sends_nothing_after_it(
    hardware: VirtualHardware, delay_s: float
) -> None:
    rig = rig_on(hardware)
    await rig.connect()

    async def trial() -> None:
        with contextlib.suppress(DeviceError):
            while True:
                await step(rig, contraction_mm=15.0)

    running = asyncio.ensure_future(trial())
    await asyncio.sleep(delay_s)  # lands at a different point of a step each time
    lines_before = rig.gantry.lines_sent
    frames_before = len(hardware.regulator.executed)
    await rig.stop()
    await asyncio.wait_for(running, timeout=3.0)  # its next send is refused
    await asyncio.sleep(0.2)
    settled = hardware.gantry.carriage_mm(time.monotonic())
    await asyncio.sleep(0.2)
    assert hardware.gantry.carriage_mm(time.monotonic()) == settled  # nothing moves after it
    moves = [c for c in hardware.gantry.executed if c.command.split()[0] in ("G0", "G1", "G28")]
    assert all(c.line_number is not None and c.line_number < lines_before for c in moves)
    frames = hardware.regulator.executed[frames_before:]
    vent = next(i for i, f in enumerate(frames) if f.command.actions[Port.MUSCLE] == Action.OPEN)
    assert all(a in SAFE_ACTIONS for f in frames[vent:] for a in f.command.actions)
    assert is_safe(hardware)
    with pytest.raises(NotConnected):
        await rig.send(Command(0.0, 0.0, -0.3, 10.0))
    await rig.connect()  # a new connection clears the latch
    await step(rig)
    await rig.close()


@pytest.mark.parametrize("port", ["muscle", "jaw2"])
async def test_a_port_reading_above_its_limit_is_vented_and_stops_the_rig(
    hardware: VirtualHardware, port: str
) -> None:
    rig = rig_on(hardware)
    await rig.connect()
    await step(rig, contraction_mm=0.0)  # the muscle's set-point is 0 psig
    hardware.inject(f"regulator.over_pressure={port}")
    t0 = time.monotonic()
    with pytest.raises(PneumaticFault, match=rf"{port.upper()} over-pressure: read 20.00 psig"):
        for _ in range(40):
            await step(rig, contraction_mm=0.0)
    assert 0.3 <= time.monotonic() - t0 < 1.0
    await asyncio.sleep(0.05)
    vented = Port.MUSCLE if port == "muscle" else Port.JAW2
    assert hardware.regulator.action(vented) == Action.OPEN
    assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN
    held = [j for j in JAWS if j != vented]
    assert all(hardware.regulator.action(j) == Action.HOLD for j in held)
    await rig.close()


async def test_a_stuck_muscle_valve_is_a_fault(hardware: VirtualHardware) -> None:
    rig = rig_on(hardware, watchdogs=WatchdogSettings(stuck_valve_s=0.5))
    await rig.connect()
    hardware.inject("regulator.stuck_valve=muscle")  # it stays vented whatever is asked
    t0 = time.monotonic()
    with pytest.raises(PneumaticFault, match=r"MUSCLE valve stuck: -?0.0\d psig against a 8.75"):
        for _ in range(40):
            await step(rig, contraction_mm=15.0)
            await asyncio.sleep(0.05)  # paced: a read no longer waits on the step's move
    assert 0.5 <= time.monotonic() - t0 < 1.2
    await rig.close()


async def test_a_regulating_muscle_is_not_stuck(hardware: VirtualHardware) -> None:
    rig = rig_on(hardware, watchdogs=WatchdogSettings(stuck_valve_s=0.3))
    await rig.connect()
    for k in range(20):
        await step(rig, contraction_mm=[15.0, 5.0][k // 10])
        await asyncio.sleep(0.05)
    assert rig.connected
    await rig.close()


async def test_the_clock_starts_at_the_trial_not_at_connect(hardware: VirtualHardware) -> None:
    rig = rig_on(hardware)
    await rig.connect()
    await asyncio.sleep(1.0)
    assert (await rig.read()).t > 1.0
    rig.start_clock()
    assert (await rig.read()).t < 0.2
    await rig.close()


def test_watchdog_settings_refuse_nonsense() -> None:
    with pytest.raises(ValueError, match="positive"):
        replace(WatchdogSettings(), over_pressure_s=0.0)
