"""Bring-up controls on a real server with the virtual rig: the drivers, over pseudo-terminals
to the virtual firmwares, move the gantry and set pressures; limits refuse before sending."""

from __future__ import annotations

import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor

import httpx
import pytest

from harness.server_process import ServerProcess, wait_status

pytestmark = pytest.mark.slow
TOKEN = "bring-up-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def client(tmp_path_factory: pytest.TempPathFactory) -> Iterator[httpx.Client]:
    db = tmp_path_factory.mktemp("bringup") / "log.sqlite"
    server = ServerProcess(db, "--rig", "virtual", "--token", TOKEN).start()
    try:
        with httpx.Client(base_url=server.url, headers=AUTH, timeout=120.0) as c:
            yield c
    finally:
        server.stop()


def bringup(c: httpx.Client, body: dict[str, object], rig: str = "virtual") -> httpx.Response:
    return c.post(f"/rig/{rig}/bringup", json=body)


def test_home_then_jog_sends_one_move_and_reports_the_new_position(client: httpx.Client) -> None:
    home = bringup(client, {"action": "home"})
    assert home.status_code == 200, home.text
    assert home.json()["sent"] == ["G28"]
    x0, y0, z0 = home.json()["position_mm"]

    jog = bringup(client, {"action": "jog", "axis": "x", "step_mm": 12.5})
    assert jog.status_code == 200, jog.text
    out = jog.json()
    assert out["rig"] == "virtual" and out["action"] == "jog"
    assert len(out["sent"]) == 1 and out["sent"][0].startswith(f"G1 X{x0 + 12.5:.3f} Y{y0:.3f}")
    assert out["position_mm"] == pytest.approx([x0 + 12.5, y0, z0], abs=0.01)
    assert out["position_m"][0] == pytest.approx((x0 + 12.5 - 255.0) / 1000.0, abs=1e-5)
    assert set(out["pressures_psig"]) == {"muscle", "jaw1", "jaw2", "jaw3"}


def test_goto_and_a_pressure_within_the_limits_are_sent(client: httpx.Client) -> None:
    x0, y0, z0 = bringup(client, {"action": "home"}).json()["position_mm"]
    target = {"x_mm": x0 - 40.0, "y_mm": y0 + 20.0, "z_mm": z0 - 2.0}
    goto = bringup(client, {"action": "goto", **target})
    assert goto.status_code == 200, goto.text
    assert goto.json()["position_mm"] == pytest.approx(list(target.values()), abs=0.01)
    muscle = bringup(client, {"action": "pressure", "port": "muscle", "psig": 4.0})
    assert muscle.status_code == 200, muscle.text
    assert "set-points: muscle 4.0" in muscle.json()["sent"][0]  # quantised to 12/255 psi
    vent = bringup(client, {"action": "vent", "ports": ["muscle"]})
    assert vent.status_code == 200 and vent.json()["sent"][0].startswith("regulator frame")
    jaws = bringup(client, {"action": "prepare_jaws"})
    assert jaws.status_code == 200, jaws.text
    assert all(abs(jaws.json()["pressures_psig"][j] - 1.0) < 0.1 for j in ("jaw1", "jaw2", "jaw3"))


@pytest.mark.parametrize(
    ("body", "limit"),
    [
        ({"action": "pressure", "port": "muscle", "psig": 12.5}, "MUSCLE set-point 12.5 psig"),
        ({"action": "pressure", "port": "jaw2", "psig": 3.0}, "outside 0..2.5 psig"),
        ({"action": "goto", "x_mm": 600.0, "y_mm": 255.0, "z_mm": 10.0}, "outside the rig's"),
        ({"action": "jog", "axis": "z", "step_mm": 900.0}, "workspace"),
    ],
)
def test_a_target_beyond_a_limit_is_422_naming_it_and_nothing_is_sent(
    client: httpx.Client, body: dict[str, object], limit: str
) -> None:
    refused = bringup(client, body)
    assert refused.status_code == 422, refused.text
    assert refused.json()["error"] == "bringup_refused"
    assert limit in refused.json()["message"] and "nothing was sent" in refused.json()["message"]


def test_refusals_sim_rig_token_and_running_trial(client: httpx.Client) -> None:
    sim = bringup(client, {"action": "home"}, rig="sim")
    assert sim.status_code == 409
    assert "need the virtual or hardware rig" in sim.json()["message"]
    anonymous = httpx.post(f"{client.base_url}/rig/virtual/bringup", json={"action": "home"})
    assert anonymous.status_code == 401
    created = client.post("/trials", json={"rig": "virtual", "options": {"max_duration_s": 60}})
    assert created.status_code == 201, created.text
    trial_id = created.json()["id"]
    try:
        wait_status(client, trial_id, {"running"})
        busy = bringup(client, {"action": "jog", "axis": "y", "step_mm": 1.0})
        assert busy.status_code == 409 and busy.json()["error"] == "rig_busy"
    finally:
        client.post(f"/trials/{trial_id}/abort")
    wait_status(client, trial_id, {"aborted", "failed", "succeeded"})
    assert bringup(client, {"action": "home"}).status_code == 200


def test_estop_ends_a_running_control(client: httpx.Client) -> None:
    """A 60 mm Z move (12 s at the 5 mm/s Z limit) is ended by e-stop within seconds."""
    x0, y0, z0 = bringup(client, {"action": "home"}).json()["position_mm"]
    with ThreadPoolExecutor(1) as pool:
        move = pool.submit(
            bringup, client, {"action": "goto", "x_mm": x0, "y_mm": y0, "z_mm": z0 + 60}
        )
        deadline = time.monotonic() + 30.0
        while client.get("/rig/virtual/status").json()["running_trial_id"] is None:
            assert time.monotonic() < deadline and not move.done(), "the control never started"
            time.sleep(0.05)
        time.sleep(3.0)  # connect, home and jaw preparation of the per-control rig
        started = time.monotonic()
        assert client.post("/rig/estop", params={"rig": "virtual"}).status_code == 200
        ended = move.result(timeout=30.0)
    assert ended.status_code == 409, ended.text
    assert ended.json()["error"] == "bringup_failed"
    assert time.monotonic() - started < 8.0
