"""``--rig hardware`` on the ports of ``grasper virtual-rig`` (a separate process, as real
boards are), under faults: every trial's clock starts at its own start, an e-stop answers
at once while the gantry is hung, and SIGINT ends the server with a hung gantry."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from harness.server_process import wait_status
from tests.server.hardware_process import Firmwares, first_steps, hardware_server

pytestmark = pytest.mark.slow


@pytest.fixture
def firmwares() -> Iterator[Firmwares]:
    fw = Firmwares("--world", "sim")
    yield fw
    fw.stop()


def test_trial_clock_and_estop_with_a_hung_gantry(tmp_path: Path, firmwares: Firmwares) -> None:
    server = hardware_server(tmp_path, firmwares.ports)
    try:
        with server.client() as c:
            time.sleep(4.0)  # the rig connected and homed at start-up, long before the trial
            body = {"rig": "hardware", "options": {"max_duration_s": 3}}
            first = c.post("/trials", json=body).json()
            ended = wait_status(c, first["id"], {"succeeded", "failed", "aborted"}, timeout=30)
            steps = first_steps(c, first["id"], 20)
            assert steps[0]["t"] < 0.5  # the trial's own clock, not the connection's
            assert ended["status"] == "failed" and "timeout in phase" in ended["reason"]
            assert ended["summary"]["steps"] >= 20  # it ran its 3 s

            second = c.post("/trials", json={"rig": "hardware"}).json()
            first_steps(c, second["id"], 5)  # re-homed (the first trial ended unclean), running
            firmwares.arm("gantry.silent")
            time.sleep(0.3)  # the step in flight now waits on a gantry that never answers
            t0 = time.monotonic()
            stop = c.post("/rig/estop", params={"rig": "hardware"})
            estop_s = time.monotonic() - t0
            assert stop.status_code == 200 and stop.json()["aborted_trial_ids"] == [second["id"]]
            assert estop_s < 3.0, f"e-stop answered after {estop_s:.1f} s"
            aborted = wait_status(c, second["id"], {"aborted"}, timeout=10)
            assert "the gantry on" in aborted["reason"], aborted["reason"]
            rig = {r["kind"]: r for r in c.get("/rig").json()["rigs"]}["hardware"]
            assert not rig["connected"]

            # Until it is reconnected, the failed rig refuses trials and says how to recover.
            refused = c.post("/trials", json={"rig": "hardware"})
            assert refused.status_code == 409, refused.text
            assert "POST /rig/hardware/reconnect" in refused.json()["message"]
            busy_free = c.post("/rig/hardware/reconnect")  # the fault is still armed
            assert busy_free.status_code == 409, busy_free.text
            assert "did not reconnect" in busy_free.json()["message"]
            firmwares.arm("clear")
            back = c.post("/rig/hardware/reconnect", timeout=60)
            assert back.status_code == 200, back.text
            assert back.json()["connected"] and back.json()["last_error"] is None
            third = c.post("/trials", json={"rig": "hardware"})
            assert third.status_code == 201, third.text
            first_steps(c, third.json()["id"], 3)
            c.post(f"/trials/{third.json()['id']}/abort")
    finally:
        server.stop()


def test_sigint_ends_the_server_while_the_gantry_hangs_a_trial(
    tmp_path: Path, firmwares: Firmwares
) -> None:
    server = hardware_server(tmp_path, firmwares.ports)
    try:
        with server.client() as c:
            trial = c.post("/trials", json={"rig": "hardware"}).json()
            first_steps(c, trial["id"], 5)
            firmwares.arm("gantry.silent")
            time.sleep(0.3)
        t0 = time.monotonic()
        server.stop()
        assert server.proc is not None and server.proc.returncode is not None
        assert time.monotonic() - t0 < 10.0, "SIGINT with a hung gantry took too long"
    finally:
        server.stop()
