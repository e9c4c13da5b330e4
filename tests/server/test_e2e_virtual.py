"""End to end over the virtual firmwares: the hardware path (pseudo-terminals, Marlin and
regulator protocols, HardwareRig) against the PyBullet world, paced at 0.1 s in real time."""

from __future__ import annotations

import itertools
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from harness.server_process import ServerProcess, check_csv_matches_json, follow

pytestmark = pytest.mark.slow


def test_virtual_trial_streams_to_success_and_csv_matches_json(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite", "--rig", "virtual").start()
    try:
        with server.client() as c:
            rigs = {r["kind"]: r for r in c.get("/rig").json()["rigs"]}
            assert set(rigs) == {"sim", "virtual"} and rigs["virtual"]["connected"]
            refused = c.post("/trials", json={"rig": "virtual", "realtime": False})
            assert refused.status_code == 422
            assert refused.json()["detail"][0]["field"] == "realtime"
            # The hardware path end to end, on a paper object it grips: the paper's 39 mm
            # cube, at the smallest size the jaws grip, ends pinched between two jaws on
            # this rig (a known failure, docs/benchmarks.md "Randomised sweeps").
            body = {"rig": "virtual", "object": "fig8-ii", "options": {"max_duration_s": 200}}
            created = c.post("/trials", json=body)
            assert created.status_code == 201, created.text
            trial_id = created.json()["id"]
            assert c.post("/trials", json={"rig": "sim", "realtime": False}).status_code == 201
            header, streamed, end = follow(server, trial_id, timeout=60)
            trial = end["trial"]
            assert trial["status"] == "succeeded", trial["reason"]
            assert trial["summary"]["final_phase"] == 9
            assert trial["summary"]["p99_period_error_ms"] is not None
            config = trial["config"]
            assert config["rig"]["kind"] == "virtual" and config["realtime"] is True
            assert config["rig"]["details"]["gantry_port"].startswith("/dev/pts/")
            assert config["calibration_profiles"]["muscle"] == "paper-eq9"
            assert config["calibration_profiles"]["jaw_force"].startswith("proxy 5 N/psi")
            steps = check_csv_matches_json(c, trial_id, header["neuron_names"], streamed)
            periods = [b["wall_time"] - a["wall_time"] for a, b in itertools.pairwise(steps)]
            assert sorted(periods)[len(periods) // 2] == pytest.approx(0.1, abs=0.01)
            assert all(s["obj_x"] is None for s in steps)  # the rig does not see the object
    finally:
        server.stop()


def test_hardware_rig_on_external_firmwares_estops_and_rehomes(tmp_path: Path) -> None:
    """``--rig hardware`` on the ports of ``grasper virtual-rig`` (a separate process, as real
    boards are): the persistent rig connects at start-up, e-stop aborts and makes it safe,
    and the next trial re-homes and runs."""
    firmwares = subprocess.Popen(
        [sys.executable, "-c", "from cli.main import app; app()", "virtual-rig", "--world", "sim"],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert firmwares.stdout is not None
        ports = json.loads(firmwares.stdout.readline())
        server = ServerProcess(
            tmp_path / "log.sqlite",
            "--rig",
            "hardware",
            "--gantry",
            ports["gantry"],
            "--regulator",
            ports["regulator"],
        ).start()
        try:
            with server.client() as c:
                hardware = {r["kind"]: r for r in c.get("/rig").json()["rigs"]}["hardware"]
                assert (
                    hardware["connected"] and hardware["details"]["gantry_port"] == ports["gantry"]
                )
                assert c.get("/health").json()["status"] == "ok"
                first = c.post("/trials", json={"rig": "hardware"}).json()
                assert first["status"] == "running"
                time.sleep(2.0)
                running = c.get(f"/trials/{first['id']}").json()
                assert running["status"] == "running", running["reason"]
                stop = c.post("/rig/estop", params={"rig": "hardware"}).json()
                assert stop["aborted_trial_ids"] == [first["id"]] and stop["rigs"] == ["hardware"]
                aborted = c.get(f"/trials/{first['id']}").json()
                assert aborted["status"] == "aborted" and aborted["steps"] >= 10
                assert aborted["config"]["rig"]["details"]["firmware"]
                second = c.post("/trials", json={"rig": "hardware"}).json()
                deadline = time.monotonic() + 60  # re-homing first: the position was lost
                while c.get(f"/trials/{second['id']}").json()["steps"] < 10:
                    assert time.monotonic() < deadline, "the re-homed rig never ran a trial"
                    time.sleep(0.2)
                ended = c.post(f"/trials/{second['id']}/abort").json()
                assert ended["status"] == "aborted" and ended["summary"]["steps"] >= 10
        finally:
            server.stop()
    finally:
        firmwares.terminate()
        firmwares.wait(10)


def test_unreachable_hardware_leaves_the_server_up_and_says_why(tmp_path: Path) -> None:
    missing = str(tmp_path / "no-such-port")
    server = ServerProcess(
        tmp_path / "log.sqlite", "--rig", "hardware", "--gantry", missing, "--regulator", missing
    ).start()
    try:
        with server.client() as c:
            health = c.get("/health").json()
            assert health["status"] == "degraded" and health["rigs"] == {
                "sim": True,
                "hardware": False,
            }
            hardware = {r["kind"]: r for r in c.get("/rig").json()["rigs"]}["hardware"]
            assert not hardware["connected"] and "no-such-port" in hardware["last_error"]
            refused = c.post("/trials", json={"rig": "hardware"})
            assert refused.status_code == 409 and refused.json()["error"] == "rig_unavailable"
            assert c.get("/trials").json()["total"] == 0
            assert c.post("/trials", json={"realtime": False}).status_code == 201
    finally:
        server.stop()
