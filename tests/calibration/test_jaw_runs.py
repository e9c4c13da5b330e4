"""The jaw indentation run through the API on a real server: the simulated load tester on the
sim rig, the operator-guided run on the virtual rig (the regulator holds each pressure, the
test types the load tester's readings), and the controls of both."""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterator
from typing import Any

import httpx
import pytest
from websockets.sync.client import connect

from devices.calibration import JawCalibration
from harness.server_process import ServerProcess

pytestmark = pytest.mark.slow
RUNS = "/calibrations/jaw/runs"
PRESSURES = [0.0, 0.5, 1.0, 2.5]
PAPER = JawCalibration()
FINAL = ("finished", "aborted", "failed")


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    proc = ServerProcess(tmp_path_factory.mktemp("jaw_runs") / "log.sqlite", "--rig", "virtual")
    yield proc.start()
    proc.stop()


@pytest.fixture
def client(server: ServerProcess) -> Iterator[httpx.Client]:
    with server.client() as c:
        yield c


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


def _until(
    c: httpx.Client, run_id: int, done: Callable[[dict[str, Any]], bool], timeout: float = 60.0
) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while not done(state := c.get(f"{RUNS}/{run_id}").json()):
        assert state["status"] not in FINAL, (state["status"], state["message"], state["step"])
        assert time.monotonic() < deadline, f"the run never got there: {state}"
        time.sleep(0.05)
    return state


def _fitted(c: httpx.Client, profile_id: str) -> JawCalibration:
    profile = c.get(f"/calibrations/{profile_id}").json()
    assert not profile["active"]
    coefficients = profile["fit"]["coefficients"]
    return JawCalibration(*(coefficients[f"c{k}"] for k in range(1, 7)))


def test_a_sim_run_measures_the_active_jaw_and_stores_a_profile(
    server: ServerProcess, client: httpx.Client
) -> None:
    started = client.post(RUNS, json={"pressures_psig": PRESSURES, "noise_n": 0.01})
    assert started.status_code == 201, started.text
    assert started.json()["source"] == "probe" and started.json()["steps"] == 40
    assert client.post("/trials", json={"realtime": False}).status_code == 409
    states = _states(server, started.json()["id"])
    final = states[-1]
    assert final["status"] == "finished", final
    assert final["jaw_profile"] == "paper-eq7"
    counts = [len(state["readings"]) for state in states]  # the stream polls the run:
    assert counts == sorted(counts) and len(set(counts)) > 2  # its readings as they came
    progress = [state["progress"] for state in states]
    assert progress == sorted(progress) and progress[-1] == 1.0
    fitted = _fitted(client, final["profile_id"])
    for p in PRESSURES:
        for depth in (1.0, 2.5, 4.0):
            expected = PAPER.force(p, depth)  # within the load-cell noise or 1 %
            assert fitted.force(p, depth) == pytest.approx(expected, rel=0.01, abs=0.02)


def test_a_sim_run_pauses_resumes_and_redoes_a_pressure_and_a_point(client: httpx.Client) -> None:
    run_id = client.post(RUNS, json={"pressures_psig": [0.0, 1.0, 2.5]}).json()["id"]
    _until(client, run_id, lambda s: s["progress"] >= 0.3)
    assert client.post(f"{RUNS}/{run_id}/pause").json()["paused"]
    held = _until(client, run_id, lambda s: s["status"] == "paused")
    time.sleep(0.6)
    still = client.get(f"{RUNS}/{run_id}").json()
    assert still["status"] == "paused" and still["point_readings"] == held["point_readings"]
    bad = client.post(f"{RUNS}/{run_id}/redo", json={"pressure_psig": 0.7})
    assert bad.status_code == 422 and "0.7 psig is not in the run" in bad.json()["message"]
    assert client.post(f"{RUNS}/{run_id}/redo", json={}).status_code == 422
    again = client.post(f"{RUNS}/{run_id}/redo", json={"pressure_psig": 0.0}).json()
    assert again["point_readings"][:10] == [None] * 10
    client.post(f"{RUNS}/{run_id}/redo", json={"point": 29})
    typed = client.post(f"{RUNS}/{run_id}/readings", json={"forces_n": [1.0]})
    assert typed.status_code == 422 and "simulated load tester" in typed.json()["message"]
    client.post(f"{RUNS}/{run_id}/resume")
    final = _until(client, run_id, lambda s: s["status"] == "finished", timeout=120)
    assert all(r is not None for r in final["point_readings"])
    assert {r["pressure_psig"] for r in final["readings"]} == {0.0, 1.0, 2.5}
    redone = final["point_readings"][29]  # point 29 (2.5 psig, 5 mm) measured again
    assert redone is not None and redone[0]["pressure_psig"] == 2.5


def test_abort_ends_a_sim_run_and_frees_the_rig(client: httpx.Client) -> None:
    run_id = client.post(RUNS, json={}).json()["id"]
    _until(client, run_id, lambda s: s["readings"])
    aborted = client.post(f"{RUNS}/{run_id}/abort").json()
    assert aborted["status"] == "aborted" and aborted["profile_id"] is None
    assert client.post(f"{RUNS}/{run_id}/pause").status_code == 422  # it is over
    assert client.post("/trials", json={"realtime": False}).status_code == 201  # the rig is free
    assert client.get(f"{RUNS}/999").status_code == 404
    assert len(aborted["readings"]) < aborted["steps"]


OPERATOR_PLAN = {
    "rig": "virtual",
    "pressures_psig": [0.0, 0.5, 1.0, 1.8, 2.5],
    "depth_mm": 4.0,
    "step_mm": 1.0,
    "repeats": 2,
    "settle_s": 1.0,
}


def _asked(c: httpx.Client, run_id: int, point: int) -> dict[str, Any]:
    """Wait until the run asks for the force at ``point``, the jaws held at its pressure."""
    state = _until(
        c,
        run_id,
        lambda s: s["status"] == "waiting_for_readings" and s["step"] == point,
    )
    assert state["point_readings"][point] is None
    # The set-point goes out in 12/255 psig steps (1 psig: 0.988); the jaws settle on it.
    setpoint = round(state["setpoint_psig"] * 255 / 12) * 12 / 255
    assert state["held_psig"] == pytest.approx(setpoint, abs=0.02)
    return state


def _type_readings(c: httpx.Client, run_id: int, point: int) -> None:
    """The load tester's two readings at this point: Eq. 7 at the held pressure."""
    state = _asked(c, run_id, point)
    force = PAPER.force(state["held_psig"], state["depth_mm"])
    typed = c.post(f"{RUNS}/{run_id}/readings", json={"forces_n": [force, force]})
    assert typed.status_code == 200, typed.text


def test_an_operator_run_on_the_virtual_rig_recovers_eq7(client: httpx.Client) -> None:
    started = client.post(RUNS, json=OPERATOR_PLAN)
    assert started.status_code == 201, started.text
    run_id = started.json()["id"]
    assert started.json()["source"] == "operator" and started.json()["steps"] == 20
    assert client.post("/trials", json={"rig": "virtual"}).status_code == 409  # one job at a time
    _asked(client, run_id, 0)
    wrong = client.post(f"{RUNS}/{run_id}/readings", json={"forces_n": [1.0]})
    assert wrong.status_code == 422 and "the run takes 2" in wrong.json()["message"]
    for point in range(5):
        _type_readings(client, run_id, point)
    _asked(client, run_id, 5)
    assert client.post(f"{RUNS}/{run_id}/pause").json()["paused"]
    _type_readings(client, run_id, 5)  # the readings of the point under way are taken
    paused = _until(client, run_id, lambda s: s["status"] == "paused")
    assert paused["step"] == 5 and paused["live_pressure_psig"] == pytest.approx(0.5, abs=0.06)
    client.post(f"{RUNS}/{run_id}/resume")
    for point in range(6, 9):
        _type_readings(client, run_id, point)
    client.post(f"{RUNS}/{run_id}/redo", json={"pressure_psig": 0.5})  # back to 0.5 psig
    for point in range(4, 8):
        _type_readings(client, run_id, point)
    client.post(f"{RUNS}/{run_id}/redo", json={"point": 1})
    _type_readings(client, run_id, 1)
    for point in range(9, 20):
        _type_readings(client, run_id, point)
    final = _until(client, run_id, lambda s: s["status"] == "finished", timeout=60)
    assert len(final["readings"]) == 40
    fitted = _fitted(client, final["profile_id"])
    for p in OPERATOR_PLAN["pressures_psig"]:
        for depth in (0.5, 2.0, 4.0):
            assert fitted.force(p, depth) == pytest.approx(PAPER.force(p, depth), rel=0.01)


def test_an_operator_run_is_bounded_by_the_drivers_limits_and_its_timeout(
    client: httpx.Client,
) -> None:
    over = {**OPERATOR_PLAN, "pressures_psig": [0.5, 1.0, 3.0]}
    run_id = client.post(RUNS, json=over).json()["id"]
    failed = _until(client, run_id, lambda s: s["status"] in FINAL, timeout=60)
    assert failed["status"] == "failed" and not failed["readings"]  # before any reading
    assert "3 psig above the regulator's 2.5 psig jaw limit" in failed["message"], failed

    quiet = {**OPERATOR_PLAN, "operator_timeout_s": 1.0}
    run_id = client.post(RUNS, json=quiet).json()["id"]
    ended = _until(client, run_id, lambda s: s["status"] in FINAL, timeout=60)
    assert ended["status"] == "aborted" and "no readings for point 0" in ended["message"]

    run_id = client.post(RUNS, json=OPERATOR_PLAN).json()["id"]
    _asked(client, run_id, 0)
    assert client.post("/rig/estop", json={"rig": "virtual"}).status_code == 200
    stopped = client.get(f"{RUNS}/{run_id}").json()
    assert stopped["status"] == "aborted" and "emergency stop" in stopped["message"]
