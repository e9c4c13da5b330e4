"""The operator-guided jaw run on ``--rig hardware`` (the persistent rig), over the ports of
``grasper virtual-rig`` in a process of its own as real boards are: the run holds the jaws
at each pressure, stores its fit, and the rig reconnects (jaws prepared again) before the
next trial."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from devices.calibration import JawCalibration
from harness.server_process import ServerProcess
from tests.calibration.test_jaw_runs import RUNS, _type_readings, _until

pytestmark = pytest.mark.slow
PLAN = {
    "rig": "hardware",
    "pressures_psig": [0.5, 1.0, 2.0],
    "depth_mm": 3.0,
    "step_mm": 1.0,
    "repeats": 2,
    "settle_s": 1.0,
}


def test_an_operator_jaw_run_on_the_hardware_rig_then_a_trial(tmp_path: Path) -> None:
    command = [sys.executable, "-c", "from cli.main import app; app()", "virtual-rig"]
    firmwares = subprocess.Popen(
        [*command, "--world", "sim"], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
    )
    try:
        assert firmwares.stdout is not None
        ports = json.loads(firmwares.stdout.readline())
        args = ("--rig", "hardware", "--gantry", ports["gantry"], "--regulator", ports["regulator"])
        server = ServerProcess(tmp_path / "log.sqlite", *args).start()
        try:
            with server.client() as c:
                started = c.post(RUNS, json=PLAN)
                assert started.status_code == 201, started.text
                run_id = started.json()["id"]
                assert started.json()["source"] == "operator"
                for point in range(9):
                    _type_readings(c, run_id, point)
                final = _until(c, run_id, lambda s: s["status"] == "finished", timeout=60)
                coefficients = c.get(f"/calibrations/{final['profile_id']}").json()["fit"]
                fitted = JawCalibration(
                    *(coefficients["coefficients"][f"c{k}"] for k in range(1, 7))
                )
                for p in PLAN["pressures_psig"]:
                    expected = JawCalibration().force(p, 2.0)
                    assert fitted.force(p, 2.0) == pytest.approx(expected, rel=0.01)
                trial = c.post("/trials", json={"rig": "hardware"}).json()
                deadline = time.monotonic() + 60  # reconnected first: homed, jaws at 1 psig
                while (state := c.get(f"/trials/{trial['id']}").json())["steps"] < 10:
                    assert state["status"] == "running", state["reason"]
                    assert time.monotonic() < deadline, "the rig never ran a trial after the run"
                    time.sleep(0.2)
                c.post(f"/trials/{trial['id']}/abort")
        finally:
            server.stop()
    finally:
        firmwares.terminate()
        firmwares.wait(10)
