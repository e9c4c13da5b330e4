"""The idle rig's reading (``GET /rig/{kind}/reading``) and the virtual rig's bring-up rig,
kept open between controls: a real server, the virtual firmwares on pseudo-terminals."""

from __future__ import annotations

import asyncio
from collections.abc import Iterator

import pytest

from harness.server_process import ServerProcess, wait_status
from server import rig_providers
from server.rig_providers import VirtualProvider

pytestmark = pytest.mark.slow
TOKEN = "reading-token"
AUTH = {"Authorization": f"Bearer {TOKEN}"}


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[ServerProcess]:
    db = tmp_path_factory.mktemp("reading") / "log.sqlite"
    server = ServerProcess(db, "--rig", "virtual", "--token", TOKEN).start()
    try:
        yield server
    finally:
        server.stop()


def test_a_reading_needs_no_token_sends_nothing_and_sees_the_kept_rigs_jogs(
    server: ServerProcess,
) -> None:
    with server.client() as anonymous, server.client(headers=AUTH) as c:
        first = anonymous.get("/rig/virtual/reading")
        assert first.status_code == 200, first.text
        out = first.json()
        assert out["action"] == "read" and out["sent"] == []
        assert set(out["pressures_psig"]) == {"muscle", "jaw1", "jaw2", "jaw3"}
        x0, y0, z0 = out["position_mm"]
        for k in (1, 2):
            jog = c.post("/rig/virtual/bringup", json={"action": "jog", "axis": "z", "step_mm": -1})
            assert jog.json()["position_mm"] == pytest.approx([x0, y0, z0 - k], abs=0.01)
        again = anonymous.get("/rig/virtual/reading").json()
        assert again["position_mm"] == pytest.approx([x0, y0, z0 - 2], abs=0.01)
        status = anonymous.get("/rig/virtual/status").json()
        assert [d["name"] for d in status["devices"]] == ["gantry", "regulator"]
        sim = anonymous.get("/rig/sim/reading")
        assert sim.status_code == 409 and "virtual or hardware" in sim.json()["message"]


def test_a_reading_is_refused_while_a_trial_runs_and_the_trial_takes_the_rig(
    server: ServerProcess,
) -> None:
    with server.client(headers=AUTH) as c:
        c.post("/rig/virtual/bringup", json={"action": "jog", "axis": "x", "step_mm": 5})
        trial = c.post("/trials", json={"rig": "virtual", "options": {"max_duration_s": 60}})
        assert trial.status_code == 201, trial.text
        trial_id = trial.json()["id"]
        wait_status(c, trial_id, {"running"})
        busy = c.get("/rig/virtual/reading")
        assert busy.status_code == 409 and busy.json()["error"] == "rig_busy"
        c.post(f"/trials/{trial_id}/abort")
        wait_status(c, trial_id, {"aborted", "failed", "succeeded"})
        after = c.get("/rig/virtual/reading")  # a new bring-up rig: from its home again
        assert after.status_code == 200, after.text


def test_the_kept_virtual_rig_is_closed_after_its_idle_time(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(rig_providers, "BRINGUP_IDLE_S", 0.3)

    async def scenario() -> None:
        provider = VirtualProvider()
        rig = await provider.bringup_rig()
        provider.keep()
        assert await provider.bringup_rig() is rig  # reused while kept
        provider.keep()
        await asyncio.sleep(1.0)
        assert provider.current is None and not rig.connected
        await provider.close()

    asyncio.run(scenario())
