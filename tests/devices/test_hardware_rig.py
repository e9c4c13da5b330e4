"""``HardwareRig`` over the virtual firmwares: units, limits, and going safe on every failure."""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest

from devices.errors import (
    BoardReset,
    DeviceHalted,
    NotConnected,
    PneumaticFault,
    SafetyLimitExceeded,
)
from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.regulator.protocol import JAWS, Action, Port
from devices.rig import Command, Rig
from devices.virtual_hardware import VirtualHardware
from devices.world import EmptyWorld
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR, FAST_TIMEOUTS, executed


def make_rig(hw: VirtualHardware) -> HardwareRig:
    return HardwareRig.from_ports(
        hw.ports.gantry,
        hw.ports.regulator,
        kind="virtual",
        settings=HardwareRigSettings(jaw_timeout_s=2.0),
        gantry_timeouts=FAST_TIMEOUTS,
        regulator_timeout_s=0.15,
    )


@pytest.fixture
async def rig(hardware: VirtualHardware) -> AsyncIterator[HardwareRig]:
    instance = make_rig(hardware)
    await instance.connect()
    yield instance
    await instance.close()


def is_safe(hw: VirtualHardware) -> bool:
    muscle_vented = hw.regulator.action(Port.MUSCLE) == Action.OPEN
    jaws_held = all(hw.regulator.action(j) == Action.HOLD for j in JAWS)
    return muscle_vented and jaws_held


async def test_connect_homes_prepares_and_describes(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    assert isinstance(rig, Rig)
    assert rig.connected and rig.description.kind == "virtual" and rig.description.realtime
    assert "EMERGENCY_PARSER" in rig.description.details["capabilities"].split()
    assert "G28" in executed(hardware)
    obs = await rig.read()
    assert obs.grasper == pytest.approx((-0.255, -0.255, -0.51))  # Marlin (0, 0, 0) mm
    assert all(abs(p - 12 * 21 / 255) < 0.06 for p in obs.jaw_pressures)
    assert obs.jaw_forces == (0.0, 0.0, 0.0)
    assert obs.radial_contraction_mm == pytest.approx(0.0, abs=0.2)


async def test_send_clips_to_one_step_of_travel_and_returns_it(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.read()
    sent = await rig.send(Command(0.0, 0.0, -0.3, 30.0))
    # one 0.1 s period: 30 mm at 300 mm/s in x and y, 0.5 mm at 5 mm/s in z.
    assert sent.position == pytest.approx((-0.225, -0.225, -0.5095))
    assert sent.radial_contraction_mm == 19.0
    assert executed(hardware, "G1")[-1].startswith("G1 X30.000 Y30.000 Z0.500 F")
    await asyncio.sleep(0.15)
    obs = await rig.read()
    assert obs.grasper == pytest.approx(sent.position)
    assert obs.muscle_pressure > 1.0  # inflating toward Eq. 9's 9.53 psig


async def test_contact_forces_come_back_through_the_pressure_proxy() -> None:
    class Squeezing(EmptyWorld):
        """Nothing touches the jaws while they are prepared; then an object squeezes them."""

        forces = (0.0, 0.0, 0.0)

        def jaw_forces(self) -> tuple[float, float, float]:
            return self.forces

    world = Squeezing()
    with VirtualHardware(world, gantry=FAST_MARLIN, regulator=FAST_REGULATOR) as hw:
        rig = make_rig(hw)
        await rig.connect()
        world.forces = (5.0, 10.0, 0.5)
        await asyncio.sleep(0.01)
        forces = (await rig.read()).jaw_forces
        await rig.close()
    # 5 N/psig above a 0.2 psig rise: 0.5 N (0.1 psig) stays below the threshold.
    assert forces[0] == pytest.approx(5.0, abs=0.1)
    assert forces[1] == pytest.approx(10.0, abs=0.1)
    assert forces[2] == 0.0


async def test_bad_command_makes_the_rig_safe(hardware: VirtualHardware, rig: HardwareRig) -> None:
    await rig.send(Command(0.0, 0.0, -0.5, 10.0))
    with pytest.raises(SafetyLimitExceeded, match="not finite"):
        await rig.send(Command(float("nan"), 0.0, -0.3, 0.0))
    await asyncio.sleep(0.05)
    assert is_safe(hardware)
    assert executed(hardware)[-1] == "M410"  # the queued copy of the out-of-band stop
    with pytest.raises(NotConnected, match="went safe"):
        await rig.read()


async def test_gantry_unplugged_mid_trial_ends_safely(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.send(Command(0.0, 0.0, -0.5, 12.0))
    hardware.inject("gantry.disconnect")
    with pytest.raises(NotConnected, match=r"gantry on .* disconnected"):
        for _ in range(20):
            await rig.read()
            await rig.send(Command(0.0, 0.0, -0.5, 12.0))
    assert is_safe(hardware)
    assert not rig.connected


async def test_regulator_unplugged_mid_trial_stops_the_gantry(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.send(Command(0.0, 0.0, -0.5, 12.0))
    hardware.inject("regulator.disconnect")
    with pytest.raises(NotConnected, match=r"regulator on .* disconnected"):
        for _ in range(20):
            await rig.read()
    await asyncio.sleep(0.05)
    assert executed(hardware)[-1] == "M410"


async def test_board_reset_aborts_the_trial_and_connect_recovers(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.read()
    hardware.inject("gantry.board_reset")
    with pytest.raises(BoardReset):
        for _ in range(20):
            await rig.read()
    assert is_safe(hardware)
    await rig.connect()
    assert rig.connected
    assert executed(hardware).count("G28") == 2
    assert (await rig.read()).grasper == pytest.approx((-0.255, -0.255, -0.51))


async def test_leaking_jaw_is_detected(hardware: VirtualHardware, rig: HardwareRig) -> None:
    hardware.inject("regulator.leak=jaw1")
    with pytest.raises(PneumaticFault, match="JAW1 leaks"):
        for _ in range(40):
            await rig.read()
            await asyncio.sleep(0.05)
    assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN


async def test_stop_and_close_are_safe_and_idempotent(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.send(Command(0.0, 0.0, -0.5, 12.0))
    await rig.stop()
    await asyncio.sleep(0.05)
    assert is_safe(hardware)
    await rig.close()
    await rig.close()
    assert not rig.connected


async def test_connect_after_an_emergency_stop_reopens_and_resets_the_board(
    hardware: VirtualHardware, rig: HardwareRig
) -> None:
    await rig.gantry.emergency_stop()
    with pytest.raises(DeviceHalted):
        await rig.read()
    assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN
    resets = hardware.gantry.resets
    await rig.connect()  # reopening the port resets the board (DTR), as on a real CR-10
    assert hardware.gantry.resets == resets + 1
    assert rig.connected and (await rig.read()).grasper == pytest.approx((-0.255, -0.255, -0.51))
    await rig.close()  # its new reader task ends inside the test (the leak check runs first)
