"""Activated profiles reach the next trial on a real server, never the running one."""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

import httpx
import pytest
from websockets.sync.client import connect

from devices.calibration import JawCalibration
from harness.server_process import ServerProcess, follow
from tests.calibration.synthetic import jaw_csv, jaw_rows

pytestmark = pytest.mark.slow
STIFF = JawCalibration(a=2 * 0.0416, b=2 * 0.505)
"""A jaw that pushes back twice as hard as the paper's at every pressure and indentation."""
SEED = 3
GRIP_N = 5.0


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    proc = ServerProcess(tmp_path_factory.mktemp("cal_e2e") / "log.sqlite").start()
    yield proc
    proc.stop()


def _run(server: ServerProcess, c: httpx.Client) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    created = c.post("/trials", json={"realtime": False, "seed": SEED})
    assert created.status_code == 201, created.text
    _, steps, end = follow(server, created.json()["id"])
    return end["trial"], steps


def _contraction_at_grip(steps: list[dict[str, Any]]) -> float:
    """The muscle's contraction when all three jaws first push back with GRIP_N."""
    return next(s["contraction_mm"] for s in steps if min(s["f1"], s["f2"], s["f3"]) > GRIP_N)


def _phase_duration(trial: dict[str, Any], name: str) -> float:
    return next(p["duration_s"] for p in trial["summary"]["phases"] if p["name"] == name)


def test_an_activated_jaw_profile_changes_the_next_trials_forces(server: ServerProcess) -> None:
    with server.client() as c:
        before, before_steps = _run(server, c)
        assert before["config"]["calibration_profiles"] == {
            "jaw": "paper-eq7",
            "muscle": "paper-eq9",
        }
        created = c.post(
            "/calibrations/jaw?activate=true",
            content=jaw_csv(jaw_rows(STIFF, noise_n=0.02)),
            headers={"Content-Type": "text/csv"},
        )
        assert created.status_code == 201, created.text
        profile = created.json()
        after, after_steps = _run(server, c)
    assert before["status"] == after["status"] == "succeeded"
    assert after["config"]["calibration_profiles"] == {"jaw": profile["id"], "muscle": "paper-eq9"}
    # A stiffer jaw reaches the grip force earlier in the closing stroke.
    assert _contraction_at_grip(after_steps) < _contraction_at_grip(before_steps) - 0.5
    assert _phase_duration(after, "close_grasper") < _phase_duration(before, "close_grasper")


def test_a_running_trial_keeps_the_profiles_it_started_with(server: ServerProcess) -> None:
    with server.client() as c:
        assert c.post("/calibrations/paper-eq7/activate").status_code == 200
        _, reference_steps = _run(server, c)
        running = c.post("/trials", json={"realtime": True, "seed": SEED}).json()
        with connect(f"{server.ws_url}/trials/{running['id']}/stream", open_timeout=10) as ws:
            ws.recv(timeout=30)  # the header: the rig is acquired and the config recorded
        stiff = next(p["id"] for p in c.get("/calibrations?kind=jaw").json() if p["version"] > 0)
        assert c.post(f"/calibrations/{stiff}/activate").status_code == 200
        deadline = time.monotonic() + 60
        while c.get(f"/trials/{running['id']}/steps?after_seq=119&limit=1").json()["steps"] == []:
            assert time.monotonic() < deadline, "the real-time trial did not reach t = 12 s"
            time.sleep(0.5)
        c.post(f"/trials/{running['id']}/abort")
        trial = c.get(f"/trials/{running['id']}").json()
        steps = c.get(f"/trials/{running['id']}/steps?limit=120").json()["steps"]
    assert trial["config"]["calibration_profiles"]["jaw"] == "paper-eq7"
    assert len(steps) == 120
    for ran, ref in zip(steps, reference_steps, strict=False):
        assert (ran["f1"], ran["f2"], ran["f3"]) == (ref["f1"], ref["f2"], ref["f3"]), ran["t"]
    assert max(s["f1"] for s in steps) > GRIP_N  # the jaws were gripping before the abort
