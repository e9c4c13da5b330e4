"""Fixtures: virtual hardware on real pseudo-terminals and drivers connected to it.

Timings are shortened (boot, busy interval, deadlines) so that fault tests stay fast; the
protocol and the byte paths are the production ones.
"""

from __future__ import annotations

import math
from collections.abc import AsyncIterator, Iterator

import pytest

from devices.marlin.driver import MarlinGantry
from devices.marlin.settings import MarlinTimeouts
from devices.marlin.virtual import VirtualMarlinSettings
from devices.regulator.chamber import LagParameters
from devices.regulator.driver import PneumaticRegulator
from devices.regulator.virtual import VirtualRegulatorSettings
from devices.virtual_hardware import VirtualHardware

FAST_MARLIN = VirtualMarlinSettings(
    boot_s=0.02, latency_s=0.003, busy_interval_s=0.15, stall_s=1.0, temperature_report_s=0.1
)
FAST_REGULATOR = VirtualRegulatorSettings(
    latency_s=0.002,
    jaw_lag=LagParameters(0.05, 0.05, math.inf),
    muscle_lag=LagParameters(0.1, 0.1, math.inf),
)
FAST_TIMEOUTS = MarlinTimeouts(
    ack_s=0.4, keepalive_s=0.5, busy_cap_s=3.0, banner_s=0.5, banner_quiet_s=0.05
)


@pytest.fixture
def hardware() -> Iterator[VirtualHardware]:
    with VirtualHardware(gantry=FAST_MARLIN, regulator=FAST_REGULATOR) as hw:
        yield hw


@pytest.fixture
async def gantry(hardware: VirtualHardware) -> AsyncIterator[MarlinGantry]:
    driver = MarlinGantry(hardware.ports.gantry, timeouts=FAST_TIMEOUTS)
    await driver.connect()
    await driver.home()  # opening the port reset the board: it moves only once homed
    yield driver
    await driver.close()


@pytest.fixture
async def regulator(hardware: VirtualHardware) -> AsyncIterator[PneumaticRegulator]:
    driver = PneumaticRegulator(hardware.ports.regulator, reply_timeout_s=0.15)
    await driver.connect(banner_s=0.1)
    yield driver
    await driver.close()


def executed(hardware: VirtualHardware, prefix: str = "") -> list[str]:
    """Commands the virtual gantry executed, after the connect handshake."""
    commands = [c.command for c in hardware.gantry.executed]
    return [c for c in commands if c.startswith(prefix)]
