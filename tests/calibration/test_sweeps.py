"""Muscle sweeps through the API on a real server: rig readings, operator readings, controls."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from typing import Any

import httpx
import numpy as np
import pytest
from websockets.sync.client import connect

from devices.calibration import MuscleCalibration
from harness.server_process import ServerProcess
from tests.calibration.synthetic import DEFLATED_DIAMETER_MM

PAPER = MuscleCalibration()
SWEEPS = "/calibrations/muscle/sweeps"


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    proc = ServerProcess(tmp_path_factory.mktemp("sweep") / "log.sqlite", "--rig", "virtual")
    yield proc.start()
    proc.stop()


@pytest.fixture
def client(server: ServerProcess) -> Iterator[httpx.Client]:
    with server.client() as c:
        yield c


def _follow(server: ServerProcess, sweep_id: int, timeout: float = 120.0) -> list[dict[str, Any]]:
    """Every state the sweep's WebSocket sends, to its end."""
    states = []
    with connect(f"{server.ws_url}{SWEEPS}/{sweep_id}/stream", open_timeout=10) as ws:
        deadline = time.monotonic() + timeout
        while True:
            try:
                message = json.loads(ws.recv(timeout=max(deadline - time.monotonic(), 0.1)))
            except Exception:  # the server closed the stream at the end
                return states
            states.append(message["sweep"])


def _wait(c: httpx.Client, sweep_id: int, status: str, timeout: float = 60.0) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while (state := c.get(f"{SWEEPS}/{sweep_id}").json())["status"] != status:
        assert state["status"] not in ("finished", "aborted", "failed"), state
        assert time.monotonic() < deadline, f"sweep never reached {status}: {state}"
        time.sleep(0.05)
    return state


def _recovers_paper(c: httpx.Client, profile_id: str, tolerance_psig: float) -> None:
    profile = c.get(f"/calibrations/{profile_id}").json()
    coefficients = profile["fit"]["coefficients"]
    fitted = np.array([coefficients[f"c{k}"] for k in range(6, 0, -1)] + [0.0])
    grid = np.linspace(1.0, 17.0, 33)
    paper = np.array([PAPER.pressure_for(g) for g in grid])
    assert np.max(np.abs(np.polyval(fitted, grid) - paper)) < tolerance_psig


def _reaches_12_psig(c: httpx.Client, states: list[dict[str, Any]]) -> None:
    """The sweep commanded the pressure itself: beyond paper-eq9's 9.53 psig, up to 12."""
    reached = states[-1]["reached_psig"]
    assert reached[-1] == pytest.approx(12.0, abs=0.1), reached
    profile = c.get(f"/calibrations/{states[-1]['profile_id']}").json()
    plots = profile["statistics"]["plots"]
    assert max(plots["steps"]["pressure_psig"]) == 12.0
    assert max(plots["monotone"]["pressure_psig"]) == pytest.approx(12.0)
    # Past the muscle's 19 mm travel (about 9.5 psig) the steps contract no further: they
    # stay in the data and the monotone fit, the polynomial leaves them out and says so.
    assert plots["steps"]["in_fit"][-5:] == [False] * 5 and all(plots["steps"]["in_fit"][:-5])
    assert any("10..12 psig contract no further" in w for w in profile["statistics"]["warnings"])


def test_a_sim_sweep_recovers_the_sims_muscle_model(
    server: ServerProcess, client: httpx.Client
) -> None:
    started = client.post(SWEEPS, json={"rig": "sim", "seed": 4, "settle_s": 5.0})
    assert started.status_code == 201, started.text
    sweep = started.json()
    states = _follow(server, sweep["id"])
    final = states[-1]
    assert final["status"] == "finished", final
    assert final["steps"] == 25 and final["setpoints_psig"][-1] == 12.0
    assert [len(r) for r in final["readings_mm"]] == [3] * 25
    progress = [s["progress"] for s in states]
    assert progress == sorted(progress) and progress[-1] == 1.0
    assert any(s["status"] == "settling" and s["live_pressure_psig"] for s in states)
    _reaches_12_psig(client, states)
    _recovers_paper(client, final["profile_id"], tolerance_psig=0.35)
    assert client.get("/calibrations/active").json()["muscle"]["id"] == "paper-eq9"


@pytest.mark.slow
def test_a_virtual_rig_sweep_recovers_its_muscle_model(
    server: ServerProcess, client: httpx.Client
) -> None:
    plan = {"rig": "virtual", "settle_s": 4.0, "readings": 2, "noise_mm": 0.2}
    sweep = client.post(SWEEPS, json=plan).json()
    assert client.post("/trials", json={"rig": "virtual"}).status_code == 409  # one job at a time
    states = _follow(server, sweep["id"], timeout=240)
    assert states[-1]["status"] == "finished", states[-1]
    _reaches_12_psig(client, states)
    _recovers_paper(client, states[-1]["profile_id"], tolerance_psig=0.35)


def _operator_reading(pressure: float) -> list[float]:
    return [DEFLATED_DIAMETER_MM - 2 * PAPER.contraction_for(pressure)] * 2


def _at_step(c: httpx.Client, sweep_id: int, step: int) -> dict[str, Any]:
    """Wait until the sweep asks for the readings of ``step``."""
    deadline = time.monotonic() + 30
    while True:
        state = c.get(f"{SWEEPS}/{sweep_id}").json()
        asking = state["status"] == "waiting_for_readings" and not state["readings_mm"][step]
        if asking and state["step"] == step:
            return state
        assert state["status"] not in ("finished", "aborted", "failed"), state
        assert time.monotonic() < deadline, f"the sweep never asked for step {step}: {state}"
        time.sleep(0.05)


def _enter(c: httpx.Client, sweep_id: int, step: int) -> None:
    state = _at_step(c, sweep_id, step)
    diameters = _operator_reading(state["setpoint_psig"])
    entered = c.post(f"{SWEEPS}/{sweep_id}/readings", json={"diameters_mm": diameters})
    assert entered.status_code == 200, entered.text


def test_an_operator_sweep_with_pause_resume_and_redo(client: httpx.Client) -> None:
    plan = {"rig": "sim", "source": "operator", "stop_psig": 3.5, "settle_s": 0.3, "readings": 2}
    sid = client.post(SWEEPS, json=plan).json()["id"]
    _at_step(client, sid, 0)
    bad = client.post(f"{SWEEPS}/{sid}/readings", json={"diameters_mm": [93.0]})
    assert bad.status_code == 422 and "takes 2" in bad.json()["message"]
    assert client.post(f"{SWEEPS}/{sid}/pause").json()["paused"]
    _enter(client, sid, 0)
    time.sleep(0.5)
    held = client.get(f"{SWEEPS}/{sid}").json()
    assert (held["status"], held["step"]) == ("paused", 0)  # paused: holds step 0's pressure
    assert held["live_pressure_psig"] == pytest.approx(0.0, abs=0.1)
    client.post(f"{SWEEPS}/{sid}/resume")
    _enter(client, sid, 1)
    _enter(client, sid, 2)
    _at_step(client, sid, 3)
    redo = client.post(f"{SWEEPS}/{sid}/redo", json={"step": 1})
    assert redo.status_code == 200
    _enter(client, sid, 1)  # measured again; step 2 keeps its readings
    for step in range(3, 8):
        _enter(client, sid, step)
    deadline = time.monotonic() + 30
    while (state := client.get(f"{SWEEPS}/{sid}").json())["status"] != "finished":
        assert state["status"] != "failed" and time.monotonic() < deadline, state
        time.sleep(0.05)
    assert state["steps"] == 8 and state["profile_id"].startswith("muscle-")
    data = client.get(f"/calibrations/{state['profile_id']}").json()["data"]
    assert len(data) == 16


def test_abort_and_estop_end_a_sweep_and_free_the_rig(client: httpx.Client) -> None:
    sid = client.post(SWEEPS, json={"rig": "sim", "source": "operator"}).json()["id"]
    _wait(client, sid, "waiting_for_readings")
    assert client.post("/trials", json={"realtime": False}).status_code == 409
    aborted = client.post(f"{SWEEPS}/{sid}/abort").json()
    assert aborted["status"] == "aborted" and aborted["profile_id"] is None
    assert client.post(f"{SWEEPS}/{sid}/pause").status_code == 422  # it is over
    sid = client.post(SWEEPS, json={"rig": "sim", "source": "operator"}).json()["id"]
    _wait(client, sid, "waiting_for_readings")
    assert client.post("/rig/estop", json={"rig": "sim"}).status_code == 200
    state = client.get(f"{SWEEPS}/{sid}").json()
    assert state["status"] == "aborted" and "emergency stop" in state["message"]
    assert client.get(f"{SWEEPS}/999").status_code == 404


def test_an_operator_who_enters_nothing_ends_the_sweep_vented(client: httpx.Client) -> None:
    plan = {"rig": "sim", "source": "operator", "settle_s": 0.1, "operator_timeout_s": 1.0}
    sid = client.post(SWEEPS, json=plan).json()["id"]
    deadline = time.monotonic() + 30
    while (state := client.get(f"{SWEEPS}/{sid}").json())["status"] not in ("aborted", "failed"):
        assert time.monotonic() < deadline, state
        time.sleep(0.1)
    assert state["status"] == "aborted" and "no readings for step 0 in 1 s" in state["message"]


def test_readings_that_cannot_be_fitted_fail_the_sweep_naming_why(client: httpx.Client) -> None:
    plan = {"rig": "sim", "source": "operator", "stop_psig": 3.0, "settle_s": 0.1, "readings": 1}
    sid = client.post(SWEEPS, json=plan).json()["id"]
    for step in range(7):  # a muscle that grows: the diameter column must be wrong
        _at_step(client, sid, step)
        client.post(f"{SWEEPS}/{sid}/readings", json={"diameters_mm": [90.0 + step]})
    deadline = time.monotonic() + 30
    while (state := client.get(f"{SWEEPS}/{sid}").json())["status"] != "failed":
        assert state["status"] != "finished" and time.monotonic() < deadline, state
        time.sleep(0.1)
    assert "the diameters do not decrease" in state["message"]
    assert [len(r) for r in state["readings_mm"]] == [1] * 7  # the readings are kept
