"""Pneumatic faults through the server: ``grasper serve --rig hardware`` on the ports of
``grasper virtual-rig`` (its own process), each fault armed at run time during a trial.

The trial ends with the fault named in its reason, ``GET /rig`` shows the rig disconnected
with a ``fault`` event naming it, every step logged before the fault is in the export, and
the rig reconnects for the next fault."""

from __future__ import annotations

import csv
import io
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from harness.server_process import ServerProcess, wait_status
from tests.server.hardware_process import Firmwares, first_steps, hardware_server

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def served(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Firmwares, ServerProcess]]:
    firmwares = Firmwares("--world", "sim")
    server = hardware_server(tmp_path_factory.mktemp("pneumatic"), firmwares.ports)
    try:
        yield firmwares, server
    finally:
        server.stop()
        firmwares.stop()


def hardware_rig(c: httpx.Client) -> dict[str, Any]:
    return {r["kind"]: r for r in c.get("/rig").json()["rigs"]}["hardware"]


def fault_ends_the_trial(
    served: tuple[Firmwares, ServerProcess], fault: str, after_steps: int
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Run a trial, arm ``fault`` after ``after_steps`` steps; the ended trial and the rig."""
    firmwares, server = served
    with server.client() as c:
        if not hardware_rig(c)["connected"]:
            assert c.post("/rig/hardware/reconnect", timeout=60).status_code == 200
        trial = c.post("/trials", json={"rig": "hardware"}).json()
        first_steps(c, trial["id"], after_steps)
        firmwares.arm(fault)
        try:
            ended = wait_status(c, trial["id"], {"succeeded", "failed", "aborted"}, timeout=30)
        finally:
            firmwares.arm("clear")
        rig = hardware_rig(c)
        logged = c.get(f"/trials/{trial['id']}/steps", params={"limit": 5000}).json()["steps"]
        export = c.get(f"/trials/{trial['id']}/steps.csv")
    rows = list(csv.DictReader(io.StringIO(export.text)))
    # A fault felt by the very next read (a silent regulator) ends the trial with exactly
    # the steps logged before it was armed; none of them may be missing from the export.
    assert len(rows) == len(logged) == ended["summary"]["steps"] >= after_steps
    assert ended["status"] == "failed", ended
    assert not rig["connected"]
    fault_events = [e for e in rig["recent_events"] if e["kind"] == "fault"]
    assert fault_events[0]["trial_id"] == trial["id"]
    assert fault_events[0]["detail"] in ended["reason"]
    return ended, rig


def test_a_muscle_reading_above_its_limit_ends_the_trial(
    served: tuple[Firmwares, ServerProcess],
) -> None:
    ended, _ = fault_ends_the_trial(served, "regulator.over_pressure=muscle", 5)
    assert "PneumaticFault: MUSCLE over-pressure: read 20.00 psig" in ended["reason"]


def test_a_leaking_jaw_ends_the_trial_with_its_decay_rate(
    served: tuple[Firmwares, ServerProcess],
) -> None:
    ended, _ = fault_ends_the_trial(served, "regulator.leak=jaw2", 5)
    assert "PneumaticFault: JAW2 leaks" in ended["reason"]
    assert "psi/s" in ended["reason"], ended["reason"]


def test_a_stuck_muscle_valve_ends_the_trial(served: tuple[Firmwares, ServerProcess]) -> None:
    # Armed during the approach: the muscle then ignores the grasp's inflation (~12 s in).
    ended, _ = fault_ends_the_trial(served, "regulator.stuck_valve=muscle", 5)
    assert "PneumaticFault: MUSCLE valve stuck" in ended["reason"], ended["reason"]


def test_a_regulator_dropout_ends_the_trial(served: tuple[Firmwares, ServerProcess]) -> None:
    t0 = time.monotonic()
    ended, rig = fault_ends_the_trial(served, "regulator.silent", 5)
    # The step limit (period + 1 s) ends the step before the driver's own 2 s dropout.
    port = rig["details"]["regulator_port"]
    assert f"DeviceTimeout: the regulator on {port} did not answer within 1.10 s" in ended["reason"]
    assert time.monotonic() - t0 < 30


def test_every_connect_is_logged_with_the_dialect(served: tuple[Firmwares, ServerProcess]) -> None:
    firmwares, server = served
    with server.client() as c:
        if not hardware_rig(c)["connected"]:  # after the faults above: one more reconnect
            assert c.post("/rig/hardware/reconnect", timeout=60).status_code == 200
        events = c.get("/rig/hardware/status").json()["recent_events"]
    connects = [e["detail"] for e in events if e["kind"] == "connected"]
    assert len(connects) >= 2  # the start-up connect and at least one reconnect
    for detail in connects:
        assert detail.startswith(f"gantry on {firmwares.ports['gantry']}: Marlin 2.x (Marlin 2.0")
        assert "EMERGENCY_PARSER" in detail
    assert not [e for e in events if e["kind"] == "warning"]


def test_an_unknown_firmware_is_served_with_a_warning(tmp_path: Path) -> None:
    firmwares = Firmwares("--firmware-name", "Smoothieware edge-3c7b")
    server = hardware_server(tmp_path, firmwares.ports)
    try:
        with server.client() as c:
            rig = c.get("/rig/hardware/status").json()
    finally:
        server.stop()
        firmwares.stop()
    assert rig["connected"], rig["last_error"]
    kinds = [e["kind"] for e in rig["recent_events"]]
    assert kinds == ["warning", "connected"]
    warning = rig["recent_events"][0]["detail"]
    assert "unknown firmware (FIRMWARE_NAME 'Smoothieware edge-3c7b'" in warning
    assert "falling back to Marlin 2.x" in warning and firmwares.ports["gantry"] in warning
