"""What the calibration runs ask of the rigs: a muscle pressure commanded directly (clipped to
the limits), and the jaws held at a calibration pressure through the regulator driver."""

from __future__ import annotations

import math

import pytest

from devices.errors import SafetyLimitExceeded
from devices.hardware_rig import HardwareRig
from devices.regulator.protocol import JAWS, Action, Port
from devices.rig import Command
from devices.virtual_hardware import VirtualHardware
from sim.rig import SimRig


async def test_the_sim_rig_takes_a_muscle_pressure_beyond_the_profiles_range() -> None:
    rig = SimRig()
    await rig.connect()
    try:
        start = await rig.read()
        sent = await rig.send(Command(*start.grasper, 0.0, muscle_pressure_psig=11.0))
        assert sent.muscle_pressure_psig == 11.0
        for _ in range(200):
            await rig.advance(0.1)
        assert (await rig.read()).muscle_pressure == pytest.approx(11.0, abs=0.1)
        clipped = await rig.send(Command(*start.grasper, 0.0, muscle_pressure_psig=20.0))
        assert clipped.muscle_pressure_psig == 12.0
        assert (await rig.send(Command(*start.grasper, 5.0))).muscle_pressure_psig is None
        with pytest.raises(SafetyLimitExceeded):
            await rig.send(Command(*start.grasper, 0.0, muscle_pressure_psig=math.nan))
    finally:
        await rig.close()


async def test_the_hardware_rig_sends_the_pressure_clipped_to_the_drivers_limit(
    rig: HardwareRig, hardware: VirtualHardware
) -> None:
    here = (await rig.read()).grasper
    sent = await rig.send(Command(*here, 0.0, muscle_pressure_psig=11.0))
    assert sent.muscle_pressure_psig == pytest.approx(11.0, abs=12 / 255)
    assert sent.radial_contraction_mm == pytest.approx(19.0)  # beyond paper-eq9's range
    assert hardware.regulator.action(Port.MUSCLE) == Action.INFLATE_AND_MODULATE
    clipped = await rig.send(Command(*here, 0.0, muscle_pressure_psig=30.0))
    assert clipped.muscle_pressure_psig == 12.0  # the regulator driver's muscle limit


async def test_regulate_jaws_holds_them_at_a_calibration_pressure(
    rig: HardwareRig, hardware: VirtualHardware
) -> None:
    held = await rig.regulate_jaws(2.0)
    assert all(p == pytest.approx(2.0, abs=0.1) for p in held)
    assert all(hardware.regulator.action(j) == Action.INFLATE_AND_MODULATE for j in JAWS)
    obs = await rig.read()  # the watchdogs judge the jaws against the new pressure
    assert all(p == pytest.approx(2.0, abs=0.1) for p in obs.jaw_pressures), (held, obs)
    lower = await rig.regulate_jaws(0.0)  # down again: no leak is reported
    assert all(abs(p) < 0.1 for p in lower)
    await rig.read()
    with pytest.raises(SafetyLimitExceeded, match=r"outside 0\.\.2\.5 psig"):
        await rig.regulate_jaws(3.0)
    assert hardware.regulator.action(Port.MUSCLE) == Action.OPEN  # it went safe
