"""Grasp modes and harmful objects through POST /trials on a real uvicorn process."""

from __future__ import annotations

import pytest

from harness.server_process import ServerProcess, follow, wait_status

pytestmark = pytest.mark.slow

FRAGILE_CUBE = {"shape": "box", "size": [0.039, 0.039, 0.0345], "mass_kg": 1.0,
                "crush_force_n": 20.0}  # fmt: skip


def test_a_mode_is_run_recorded_and_its_neurons_logged(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        body = {"realtime": False, "object": "egg", "grasp_mode": "force-inhibit",
                "options": {"inhibit_gain": 3.0}}  # fmt: skip
        created = c.post("/trials", json=body)
        assert created.status_code == 201, created.text
        header, _, end = follow(sim_server, created.json()["id"])
        assert end["trial"]["status"] == "succeeded", end["trial"]["reason"]
        assert {"F_squeeze", "squeeze_brake"} <= set(header["neuron_names"])
        config = end["trial"]["config"]
        assert config["grasp_mode"] == {"name": "force-inhibit", "inhibit_gain": 3.0}


def test_a_crushed_object_fails_the_trial(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        created = c.post("/trials", json={"realtime": False, "object": FRAGILE_CUBE})
        assert created.status_code == 201, created.text
        trial = wait_status(c, created.json()["id"], {"failed", "succeeded"}, timeout=120)
        assert trial["status"] == "failed"
        assert trial["reason"].startswith("crushed in phase III (close_grasper)")
        assert trial["config"]["task"]["object"]["crush_force_n"] == 20.0
        assert trial["config"]["grasp_mode"] == {"name": "original"}
        summary = c.get(f"/trials/{trial['id']}").json()["summary"]
        assert summary["crushed"] is True and summary["attempts"] == 1
        assert summary["deformation_mm"] == 0.0


def test_regrasp_is_recorded_with_its_parameters_and_counts_attempts(
    sim_server: ServerProcess,
) -> None:
    with sim_server.client() as c:
        body = {"realtime": False, "grasp_mode": "regrasp", "options": {"max_attempts": 2}}
        created = c.post("/trials", json=body)
        assert created.status_code == 201, created.text
        header, _, end = follow(sim_server, created.json()["id"])
        assert {"retry_1", "slip_done", "stall_done", "touched"} <= set(header["neuron_names"])
        trial = end["trial"]
        assert trial["config"]["grasp_mode"] == {
            "name": "regrasp", "closing_speed_mm_s": 2.0, "squeeze_speed_mm_s": 0.5,
            "max_attempts": 2, "first_grip_n": 3.0, "grip_step_n": 3.0, "close_time_s": 10.0,
            "centring_gain_mm_n_s": 1.0,
        }  # fmt: skip
        summary = c.get(f"/trials/{trial['id']}").json()["summary"]
        assert summary["attempts"] in (1, 2) and summary["crushed"] is False


BAD = [
    ({"grasp_mode": "squeeze"}, "grasp_mode", "force-cap"),
    ({"options": {"inhibit_gain": 9}}, "options.inhibit_gain", "4"),
    ({"options": {"closing_speed_mm_s": 0}}, "options.closing_speed_mm_s", "0.5"),
    ({"options": {"max_attempts": 7}}, "options.max_attempts", "6"),
    ({"options": {"max_attempts": 2.5}}, "options.max_attempts", "integer"),
    ({"options": {"first_grip_n": 0.5}}, "options.first_grip_n", "1"),
    ({"options": {"centring_gain_mm_n_s": 3}}, "options.centring_gain_mm_n_s", "2"),
    ({"object": {**FRAGILE_CUBE, "crush_force_n": -1}}, "object.crush_force_n", "0"),
    ({"object": {**FRAGILE_CUBE, "yield_force_n": "soft"}}, "object.yield_force_n", "number"),
]


def test_bad_modes_and_harm_parameters_are_422_naming_field_and_bound(
    sim_server: ServerProcess,
) -> None:
    with sim_server.client() as c:
        before = c.get("/trials").json()["total"]
        for body, field, bound in BAD:
            response = c.post("/trials", json=body)
            assert response.status_code == 422, response.text
            detail = {d["field"]: d["reason"] for d in response.json()["detail"]}
            assert field in detail and bound in detail[field], (body, detail)
        assert c.get("/trials").json()["total"] == before
