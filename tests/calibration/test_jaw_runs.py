"""The simulated jaw indentation run through the API: it measures the active jaw model."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from websockets.sync.client import connect

from devices.calibration import JawCalibration
from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
RUNS = "/calibrations/jaw/runs"
PRESSURES = [0.0, 0.5, 1.0, 2.5]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    proc = ServerProcess(tmp_path_factory.mktemp("jaw_runs") / "log.sqlite").start()
    yield proc
    proc.stop()


def _states(server: ServerProcess, run_id: int) -> list[dict[str, Any]]:
    states = []
    with connect(f"{server.ws_url}{RUNS}/{run_id}/stream", open_timeout=10) as ws:
        deadline = time.monotonic() + 180
        while time.monotonic() < deadline:
            try:
                states.append(json.loads(ws.recv(timeout=60))["run"])
            except Exception:  # the server closes the stream when the run ends
                break
    return states


def test_a_run_measures_the_active_jaw_and_stores_a_profile(server: ServerProcess) -> None:
    with server.client() as c:
        started = c.post(RUNS, json={"pressures_psig": PRESSURES, "noise_n": 0.01})
        assert started.status_code == 201, started.text
        assert c.post("/trials", json={"realtime": False}).status_code == 409
        states = _states(server, started.json()["id"])
        final = states[-1]
        assert final["status"] == "finished", final
        assert final["jaw_profile"] == "paper-eq7"
        counts = [len(state["readings"]) for state in states]  # the stream polls the run:
        assert counts == sorted(counts) and len(set(counts)) > 2  # its readings as they came
        profile = c.get(f"/calibrations/{final['profile_id']}").json()
    coefficients = profile["fit"]["coefficients"]
    fitted = JawCalibration(*(coefficients[f"c{k}"] for k in range(1, 7)))
    paper = JawCalibration()
    for p in PRESSURES:
        for depth in (1.0, 2.5, 4.0):
            expected = paper.force(p, depth)  # within the load-cell noise or 1 %
            assert fitted.force(p, depth) == pytest.approx(expected, rel=0.01, abs=0.02)
    assert not profile["active"]


def test_abort_ends_a_run_and_other_rigs_are_refused(server: ServerProcess) -> None:
    with server.client() as c:
        run_id = c.post(RUNS, json={}).json()["id"]
        time.sleep(1.0)
        aborted = c.post(f"{RUNS}/{run_id}/abort").json()
        assert aborted["status"] == "aborted" and aborted["profile_id"] is None
        assert c.post("/trials", json={"realtime": False}).status_code == 201  # the rig is free
        refused = c.post(RUNS, json={"rig": "hardware"})
        assert refused.status_code == 422 and "load tester" in refused.json()["message"]
        assert c.get(f"{RUNS}/999").status_code == 404
        readings = np.array([r["indentation_mm"] for r in aborted["readings"]])
        assert readings.size < len(aborted["pressures_psig"]) * len(aborted["depths_mm"])
