"""POST /trials chooses the simulated rig's force sensing (a real uvicorn process)."""

from __future__ import annotations

import pytest

from harness.server_process import ServerProcess, follow

pytestmark = pytest.mark.slow


def test_a_sim_trial_on_the_hardwares_force_path(sim_server: ServerProcess) -> None:
    with sim_server.client() as c:
        bad = c.post("/trials", json={"realtime": False, "options": {"force_sensing": "strain"}})
        assert bad.status_code == 422
        assert "force_sensing" in bad.text
        created = c.post("/trials", json={"realtime": False, "options": {"force_sensing": "proxy"}})
        assert created.status_code == 201, created.text
        _, _, end = follow(sim_server, created.json()["id"])
    trial = end["trial"]
    assert trial["status"] == "succeeded", trial["reason"]
    assert trial["config"]["request"]["options"]["force_sensing"] == "proxy"
    assert trial["config"]["rig"]["details"]["force_sensing"] == "proxy"
