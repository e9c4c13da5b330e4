"""The virtual hardware's own surface: fault specs, ADVANCED_OK mode (the planner: test_planner)."""

from __future__ import annotations

import pytest

from devices.errors import ConfigurationError
from devices.marlin.driver import MarlinGantry
from devices.marlin.virtual import VirtualMarlinSettings
from devices.virtual_hardware import VirtualHardware
from tests.devices.conftest import FAST_TIMEOUTS


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("printer.drop_ok", "unknown device"),
        ("gantry.melt", "unknown fault"),
        ("gantry.drop_ok=many", "integer count"),
        ("regulator.leak", "needs a port"),
        ("regulator.leak=jaw7", "unknown port"),
    ],
)
def test_bad_fault_specs_are_refused(spec: str, message: str) -> None:
    hardware = VirtualHardware()
    with pytest.raises(ConfigurationError, match=message):
        hardware.inject(spec)
    hardware.stop()


def test_fault_specs_arm_and_clear() -> None:
    hardware = VirtualHardware()
    hardware.inject("gantry.drop_ok=3")
    hardware.inject("regulator.stuck_valve=JAW2")
    assert hardware.gantry.faults.pending() == {"drop_ok": 3}
    assert hardware.regulator.faults.pending() == {"stuck_valve": "jaw2"}
    hardware.inject("clear")
    assert hardware.gantry.faults.pending() == {} == hardware.regulator.faults.pending()
    hardware.stop()


async def test_advanced_ok_firmware_with_faults() -> None:
    settings = VirtualMarlinSettings(advanced_ok=True, boot_s=0.02, latency_s=0.003)
    with VirtualHardware(gantry=settings) as hw:
        driver = MarlinGantry(hw.ports.gantry, timeouts=FAST_TIMEOUTS)
        await driver.connect()
        await driver.home()
        hw.inject("gantry.drop_ok=1")
        hw.inject("gantry.resend=1")
        for x in (1.0, 2.0, 3.0):
            await driver.move(x, 0.0, 0.0)
        assert await driver.settled_position() == (3.0, 0.0, 0.0)
        await driver.close()
    moves = [c.command.split()[1] for c in hw.gantry.executed if c.command.startswith("G1")]
    assert moves == ["X1.000", "X2.000", "X3.000"]
