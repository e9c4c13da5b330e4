"""A SIGKILL mid-trial loses at most the last second; tokens guard mutations and streams."""

from __future__ import annotations

import time
from pathlib import Path

import httpx
import pytest
from websockets.exceptions import InvalidStatus
from websockets.sync.client import connect

from harness.server_process import ServerProcess, follow

pytestmark = pytest.mark.slow
TOKEN = "lab-token-1234"


def test_killed_server_leaves_the_trial_interrupted_with_its_steps(tmp_path: Path) -> None:
    db = tmp_path / "log.sqlite"
    server = ServerProcess(db).start()
    try:
        with server.client() as c:
            trial_id = c.post("/trials", json={"realtime": True}).json()["id"]
            time.sleep(3.0)
            streamed_before_kill = c.get(f"/trials/{trial_id}/steps", params={"limit": 10000})
            logged = len(streamed_before_kill.json()["steps"])
            server.kill()
    finally:
        server.stop()
    assert logged >= 15
    restarted = ServerProcess(db).start()
    try:
        with restarted.client() as c:
            trial = c.get(f"/trials/{trial_id}").json()
            assert trial["status"] == "interrupted"
            assert "server stopped while this trial was running" in trial["reason"]
            # killed ~3 s in at 10 steps/s; the writer commits every 0.25 s
            assert trial["steps"] >= logged and trial["steps"] >= 25
            steps = c.get(f"/trials/{trial_id}/steps", params={"limit": 10000}).json()["steps"]
            assert [s["seq"] for s in steps] == list(range(trial["steps"]))
            _, replayed, end = follow(restarted, trial_id)
            assert replayed == steps and end["trial"]["status"] == "interrupted"
            assert c.post("/trials", json={"realtime": False}).status_code == 201
    finally:
        restarted.stop()


def test_a_graceful_stop_interrupts_the_running_trial_and_makes_the_rig_safe(
    tmp_path: Path,
) -> None:
    db = tmp_path / "log.sqlite"
    server = ServerProcess(db).start()
    with server.client() as c:
        trial_id = c.post("/trials", json={"realtime": True}).json()["id"]
        queued_id = c.post("/trials", json={"realtime": True, "queue": True}).json()["id"]
        time.sleep(1.0)
    server.stop()
    assert server.proc is not None and server.proc.returncode == 0
    restarted = ServerProcess(db).start()
    try:
        with restarted.client() as c:
            trial = c.get(f"/trials/{trial_id}").json()
            assert trial["status"] == "interrupted"
            assert trial["reason"].startswith("the server shut down during this trial")
            assert trial["summary"]["steps"] == trial["steps"] > 0
            queued = c.get(f"/trials/{queued_id}").json()
            assert queued["status"] == "interrupted" and queued["steps"] == 0
    finally:
        restarted.stop()


def test_token_guards_mutations_and_streams_but_not_reads(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite", "--token", TOKEN).start()
    auth = {"Authorization": f"Bearer {TOKEN}"}
    try:
        with server.client() as c:
            assert c.get("/health").json()["auth_required"] is True
            assert c.get("/trials").status_code == 200
            denied = c.post("/trials", json={"realtime": False})
            assert denied.status_code == 401 and denied.json()["error"] == "http_error"
            assert (
                c.post(
                    "/trials", json={}, headers={"Authorization": "Bearer wrong-token"}
                ).status_code
                == 401
            )
            assert c.post("/rig/estop").status_code == 401
            created = c.post("/trials", json={"realtime": False}, headers=auth)
            assert created.status_code == 201
            trial_id = created.json()["id"]
            assert c.post(f"/trials/{trial_id}/abort").status_code == 401
            with pytest.raises(InvalidStatus) as refused:
                connect(f"{server.ws_url}/trials/{trial_id}/stream", open_timeout=5)
            assert refused.value.response.status_code == 401
            _, steps, end = follow(server, trial_id, headers=auth)
            assert end["trial"]["status"] == "succeeded" and steps
            with connect(
                f"{server.ws_url}/trials/{trial_id}/stream",
                subprotocols=["bearer", TOKEN],
                open_timeout=5,
            ) as ws:  # type: ignore[list-item]
                assert ws.subprotocol == "bearer"
                assert '"type": "trial"' in str(ws.recv(timeout=5))
            assert c.post("/rig/estop", headers=auth).status_code == 200
    finally:
        server.stop()


def test_refuses_to_serve_beyond_loopback_without_a_token(tmp_path: Path) -> None:
    server = ServerProcess(tmp_path / "log.sqlite", "--host", "0.0.0.0")
    with pytest.raises(RuntimeError, match=r"refusing to bind 0\.0\.0\.0"):
        server.start()
    assert not (tmp_path / "log.sqlite").exists()
    with pytest.raises(httpx.TransportError):
        httpx.get(server.url, timeout=1.0)
