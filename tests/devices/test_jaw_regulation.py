"""Jaws regulated at a calibration pressure (``HardwareRig.regulate_jaws``) and the leak
watchdog: a regulated approach to a lower set-point is not a leak, a held jaw losing air is.

A jaw run lowers the jaws from their 1 psig preparation to its first pressure (0.5 psig).
``prepare_jaws`` returns once they read within its tolerance of the set-point, still coming
down; the regulator then brings them the rest of the way. Judged against the reading of
that moment, the rest of the approach looked like a leak (CI: "JAW3 leaks: 0.521 psig while
held at 0.571 psig, falling 0.11 psi/s"). With the default 0.05 psig tolerance, equal to
the leak band, that false alarm hung on sensor noise; a noise-free regulator and a 0.2
psig tolerance make the same approach cross the band while still falling fast, every time.
"""

from __future__ import annotations

import asyncio
from collections.abc import AsyncIterator

import pytest

from devices.errors import PneumaticFault
from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.regulator.protocol import JAWS, Action, Port, setpoint_byte, setpoint_psi
from devices.regulator.virtual import VirtualRegulatorSettings
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_MARLIN, FAST_TIMEOUTS

QUIET_REGULATOR = VirtualRegulatorSettings(latency_s=0.002, noise_psig=0.0)
"""The production jaw response (tau 0.2 s) without sensor noise."""
CALIBRATION_PSIG = 0.5
SENT_PSIG = setpoint_psi(setpoint_byte(CALIBRATION_PSIG))
"""0.5 psig goes out as 11/255 of 12 psig: 0.518 psig."""


@pytest.fixture
async def quiet_rig() -> AsyncIterator[tuple[HardwareRig, VirtualHardware]]:
    with VirtualHardware(gantry=FAST_MARLIN, regulator=QUIET_REGULATOR) as hw:
        rig = HardwareRig.from_ports(
            hw.ports.gantry,
            hw.ports.regulator,
            kind="virtual",
            settings=HardwareRigSettings(jaw_tolerance_psig=0.2, jaw_timeout_s=5.0),
            gantry_timeouts=FAST_TIMEOUTS,
            regulator_timeout_s=0.15,
        )
        await rig.connect()  # the jaws prepared at 1 psig and held
        try:
            yield rig, hw
        finally:
            await rig.close()


async def read_for(rig: HardwareRig, seconds: float) -> list[float]:
    """JAW1's readings, one per control period, as the jaw run's settling loop reads."""
    readings = []
    for _ in range(round(seconds / rig.settings.control_period_s)):
        await asyncio.sleep(rig.settings.control_period_s)
        readings.append((await rig.read()).jaw_pressures[0])
    return readings


async def test_jaws_regulated_down_to_a_calibration_pressure_do_not_leak(
    quiet_rig: tuple[HardwareRig, VirtualHardware],
) -> None:
    rig, hw = quiet_rig
    returned = await rig.regulate_jaws(CALIBRATION_PSIG)
    assert all(SENT_PSIG < p <= SENT_PSIG + 0.2 for p in returned)  # still coming down
    readings = await read_for(rig, 1.5)
    # They fell past the leak band, at up to (hand-over - set-point) / tau = 1 psi/s
    assert returned[0] - readings[-1] > rig.settings.watchdogs.leak_band_psig
    assert readings[-1] == pytest.approx(SENT_PSIG, abs=0.005)
    assert all(hw.regulator.action(j) == Action.INFLATE_AND_MODULATE for j in JAWS)


async def test_a_jaw_held_after_the_run_that_leaks_is_caught_below_the_set_point(
    quiet_rig: tuple[HardwareRig, VirtualHardware],
) -> None:
    rig, hw = quiet_rig
    await rig.regulate_jaws(CALIBRATION_PSIG)
    await read_for(rig, 1.5)
    await rig.stop()  # the run's end: muscle vented, jaws held at the calibration pressure
    assert hw.regulator.action(Port.JAW2) == Action.HOLD
    hw.inject("regulator.leak=jaw2")  # 0.518 psig lost with tau 2 s: 0.26 psi/s
    with pytest.raises(PneumaticFault, match=rf"JAW2 leaks: .* held at {SENT_PSIG:.3f} psig"):
        await read_for(rig, 1.5)
    assert rig.failure is not None
