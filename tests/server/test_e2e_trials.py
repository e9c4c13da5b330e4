"""End to end against a real uvicorn process: trials over REST and WebSocket, on the sim rig."""

from __future__ import annotations

import time

import pytest

from harness.server_process import ServerProcess, check_csv_matches_json, follow, wait_status

pytestmark = pytest.mark.slow


def test_sim_trial_streams_to_success_and_csv_matches_json(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        created = c.post("/trials", json={"realtime": False, "seed": 3})
        assert created.status_code == 201, created.text
        trial_id = created.json()["id"]
        header, streamed, end = follow(sim_server, trial_id)
        assert end["trial"]["status"] == "succeeded", end["trial"]["reason"]
        summary = end["trial"]["summary"]
        assert summary["success"] and summary["final_phase"] == 9
        assert [p["phase"] for p in summary["phases"]] == list(range(1, 10))
        assert max(summary["max_forces_n"]) > 15.0
        assert [s["seq"] for s in streamed] == list(range(summary["steps"]))
        names = header["neuron_names"]
        assert header["command_neurons"] and set(header["command_neurons"]) <= set(names)
        config = end["trial"]["config"]
        assert len(config["controller"]["weights_sha256"]) == 64
        assert config["controller"]["version"] == "grasper"
        assert config["calibration_profiles"] == {"jaw": "paper-eq7", "muscle": "paper-eq9"}
        assert config["rig"]["kind"] == "sim" and config["software_version"]

        json_steps = check_csv_matches_json(c, trial_id, names, streamed)
        window = c.get(f"/trials/{trial_id}/steps", params={"t_from": 5.0, "t_to": 6.0}).json()
        assert [s["t"] for s in window["steps"]] == [
            s["t"] for s in json_steps if 5.0 <= s["t"] <= 6.0
        ]
        detail = c.get(f"/trials/{trial_id}").json()
        assert detail["steps"] == len(json_steps)
        listed = c.get("/trials", params={"status": "succeeded", "rig": "sim"}).json()
        assert trial_id in [t["id"] for t in listed["items"]]


def test_busy_rig_409_queueing_abort_and_estop(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        first = c.post("/trials", json={"realtime": True}).json()
        assert first["status"] == "running"
        busy = c.post("/trials", json={"realtime": True})
        assert busy.status_code == 409
        assert busy.json()["detail"]["running_trial_id"] == first["id"]
        total_before = c.get("/trials").json()["total"]
        queued = c.post("/trials", json={"realtime": True, "queue": True})
        assert queued.status_code == 201 and queued.json()["status"] == "queued"
        assert c.get("/trials").json()["total"] == total_before + 1
        rig = c.get("/rig").json()["rigs"][0]
        assert rig["running_trial_id"] == first["id"]
        assert rig["queued_trial_ids"] == [queued.json()["id"]]
        time.sleep(1.5)
        aborted = c.post(f"/trials/{first['id']}/abort").json()
        assert aborted["status"] == "aborted" and "aborted on request" in aborted["reason"]
        assert aborted["summary"]["steps"] > 5
        second = wait_status(c, queued.json()["id"], {"running"})
        time.sleep(0.5)
        stop = c.post("/rig/estop")
        assert stop.status_code == 200, stop.text
        assert stop.json()["aborted_trial_ids"] == [second["id"]]
        final = c.get(f"/trials/{second['id']}").json()
        assert final["status"] == "aborted" and final["reason"].startswith("emergency stop")
        assert c.get("/rig").json()["rigs"][0]["running_trial_id"] is None
        events = c.get("/rig").json()["rigs"][0]["recent_events"]
        assert events[0]["kind"] == "estop" and events[0]["trial_id"] == second["id"]
        idle_stop = c.post("/rig/estop").json()
        assert idle_stop["aborted_trial_ids"] == [] and idle_stop["rigs"] == ["sim"]
        again = c.post(f"/trials/{first['id']}/abort").json()
        assert again["status"] == "aborted"


def test_a_trial_running_flat_out_still_aborts_at_once(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        trial = c.post("/trials", json={"realtime": False}).json()
        aborted = c.post(f"/trials/{trial['id']}/abort").json()
        assert aborted["status"] == "aborted"
        assert aborted["summary"]["steps"] < 200  # a whole run is ~280 steps


@pytest.mark.parametrize(
    ("body", "field"),
    [
        ({"object_position": [0.4, 0.0, -0.315]}, "object_position"),
        ({"target_position": [0.0, 0.9, -0.335]}, "target_position"),
        ({"object": "anvil"}, "object"),
        (
            {"object": {"shape": "box", "size": [0.04, 0.04, 0.035], "mass_kg": 900}},
            "object.mass_kg",
        ),
        ({"object": {"shape": "box", "size": [0.4, 0.4, 0.035], "mass_kg": 0.2}}, "object"),
        ({"object_position": [0.0, 0.0]}, "object_position"),
        ({"seed": -1}, "seed"),
        ({"rig": "hardware"}, "rig"),
        ({"realtime": "sometimes"}, "realtime"),
        ({"colour": "red"}, "colour"),
        ({"controller": "nope"}, "controller"),
    ],
)
def test_bad_requests_are_422_with_field_and_leave_nothing(
    sim_server: ServerProcess, body: dict[str, object], field: str
) -> None:
    with sim_server.client() as c:
        before = c.get("/trials").json()["total"]
        response = c.post("/trials", json=body)
        assert response.status_code == 422, response.text
        error = response.json()
        assert error["error"] == "validation_error"
        fields = [d["field"] for d in error["detail"]]
        assert any(f == field or f.startswith(f"{field}.") for f in fields), error
        assert all(d["reason"] for d in error["detail"])
        assert c.get("/trials").json()["total"] == before


def test_malformed_json_and_unknown_ids_get_clear_json_errors(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        bad = c.post(
            "/trials", content=b'{"seed": 1,', headers={"content-type": "application/json"}
        )
        assert bad.status_code == 422 and bad.json()["error"] == "validation_error"
        missing = c.get("/trials/999999")
        assert missing.status_code == 404
        assert missing.json() == {
            "error": "trial_not_found",
            "message": "no trial with id 999999",
            "detail": {"trial_id": 999999},
        }
        assert c.get("/trials/999999/steps.csv").status_code == 404
        assert c.post("/trials/999999/abort").status_code == 404
        cross = c.post("/rig/estop", headers={"origin": "http://evil.example"})
        assert cross.status_code == 403
