"""POST /trials chooses the simulated rig's force sensing (a real uvicorn process)."""

from __future__ import annotations

import pytest

from devices.rig import RigDescription
from harness.server_process import ServerProcess, follow
from server.errors import InvalidTrial
from server.models import TrialRequest
from server.trial_runner import prepare_trial


def test_the_contact_force_is_refused_for_rigs_that_only_have_the_proxy() -> None:
    request = TrialRequest.model_validate(
        {"rig": "virtual", "options": {"force_sensing": "contact"}}
    )
    with pytest.raises(InvalidTrial, match="reads the pressure proxy only") as caught:
        prepare_trial(request, RigDescription(kind="virtual", name="v"), None)  # type: ignore[arg-type]
    assert caught.value.field == "options.force_sensing"


@pytest.mark.slow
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
