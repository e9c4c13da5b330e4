"""The rig's connection events from a ``HardwareRig`` connected over ptys, in a real SQLite
log: the firmware, its dialect and capabilities, and a warning for an unknown firmware."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.virtual_hardware import VirtualHardware
from server.rig_events import record_connection
from server.trial_store import TrialStore
from tests.devices.conftest import FAST_MARLIN, FAST_REGULATOR, FAST_TIMEOUTS


async def connected_events(tmp_path: Path, firmware: str) -> list[dict[str, object]]:
    board = replace(FAST_MARLIN, firmware_name=firmware)
    store = TrialStore(tmp_path / "log.sqlite")
    with VirtualHardware(gantry=board, regulator=FAST_REGULATOR) as hw:
        rig = HardwareRig.from_ports(
            hw.ports.gantry,
            hw.ports.regulator,
            settings=HardwareRigSettings(home_on_connect=False, prepare_jaws_on_connect=False),
            gantry_timeouts=FAST_TIMEOUTS,
            regulator_timeout_s=0.15,
        )
        await rig.connect()
        record_connection(store, "hardware", rig.description)
        await rig.close()
        events = store.events("hardware")
    store.close()
    for event in events:
        assert hw.ports.gantry in str(event["detail"])
    return events


async def test_a_marlin_board_is_logged_with_its_dialect_and_capabilities(tmp_path: Path) -> None:
    (event,) = await connected_events(tmp_path, "Marlin 2.0.9.3 (virtual)")
    assert event["kind"] == "connected"
    detail = str(event["detail"])
    assert "Marlin 2.x (Marlin 2.0.9.3 (virtual))" in detail
    assert "capabilities: AUTOREPORT_TEMP EEPROM EMERGENCY_PARSER HOST_ACTION_COMMANDS" in detail


@pytest.mark.parametrize(
    ("firmware", "seen"), [("Smoothieware", "FIRMWARE_NAME 'Smoothieware'"), ("", "no FIRMWARE")]
)
async def test_an_unknown_firmware_is_a_warning_event(
    tmp_path: Path, firmware: str, seen: str
) -> None:
    warning, connected = await connected_events(tmp_path, firmware)  # latest first
    assert (warning["kind"], connected["kind"]) == ("warning", "connected")
    assert seen in str(warning["detail"]) and "falling back to Marlin 2.x" in str(warning["detail"])
    if not firmware:
        assert "capabilities: none" in str(connected["detail"])
