"""Each rig runs in a process of its own: trials run there, and its death is handled.

Real ``grasper serve`` processes on loopback; the rig process is killed or stopped with
real signals.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import pytest

from harness.server_process import ServerProcess, follow, wait_status
from server.rig_protocol import HEARTBEAT_TIMEOUT_S


def _rig(c: httpx.Client, kind: str = "sim") -> dict[str, Any]:
    rig: dict[str, Any] = {r["kind"]: r for r in c.get("/rig").json()["rigs"]}[kind]
    return rig


def _parent_of(pid: int) -> int:
    stat = Path(f"/proc/{pid}/stat").read_text()
    return int(stat.rsplit(")", 1)[1].split()[1])


def _steps(c: httpx.Client, trial_id: int) -> list[int]:
    steps = c.get(f"/trials/{trial_id}/steps", params={"limit": 10000}).json()["steps"]
    return [int(s["seq"]) for s in steps]


def test_a_trial_runs_in_the_rig_process_a_child_of_the_server(
    sim_server: ServerProcess,
) -> None:
    assert sim_server.proc is not None
    with sim_server.client() as c:
        created = c.post("/trials", json={"realtime": False}).json()
        trial = wait_status(c, created["id"], {"succeeded", "failed"}, timeout=120)
        rig = _rig(c)
    ran_in = trial["config"]["rig"]["process_pid"]
    assert ran_in != sim_server.proc.pid
    assert int(rig["details"]["rig_process_pid"]) == ran_in
    assert _parent_of(ran_in) == sim_server.proc.pid


def _follow_in_thread(server: ServerProcess, trial_id: int) -> tuple[threading.Thread, list[Any]]:
    out: list[Any] = []
    thread = threading.Thread(target=lambda: out.append(follow(server, trial_id, timeout=60)))
    thread.start()
    return thread, out


def _lose_the_rig_process(tmp_path: Path, kill: signal.Signals, expected: str) -> None:
    """Run a paced trial, send ``kill`` to its rig process, check the trial, log, reconnect."""
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        with server.client() as c:
            trial_id = c.post("/trials", json={"options": {"max_duration_s": 60}}).json()["id"]
            pid = int(_rig(c)["details"]["rig_process_pid"])
            follower, streamed = _follow_in_thread(server, trial_id)
            deadline = time.monotonic() + 60
            while len(_steps(c, trial_id)) < 10:
                assert time.monotonic() < deadline, "the trial logged no steps"
                time.sleep(0.1)
            os.kill(pid, kill)
            follower.join(60 + HEARTBEAT_TIMEOUT_S)
            assert streamed, "the stream did not end"
            _, steps, end = streamed[0]
            trial = end["trial"]
            assert trial["status"] == "failed"
            assert f"rig process (pid {pid}) {expected}" in trial["reason"]
            stored = _steps(c, trial_id)
            assert stored == list(range(len(stored))) and len(stored) >= 10
            assert [s["seq"] for s in steps] == stored  # every streamed step is in the log

            rig = _rig(c)
            assert not rig["connected"] and expected in rig["last_error"]
            assert c.get("/health").json()["rigs"] == {"sim": False}
            refused = c.post("/trials", json={"realtime": False})
            assert refused.status_code == 409 and "reconnect" in refused.json()["message"]

            back = c.post("/rig/sim/reconnect")
            assert back.status_code == 200, back.text
            assert back.json()["connected"]
            new_pid = int(_rig(c)["details"]["rig_process_pid"])
            assert new_pid != pid and _parent_of(new_pid) == server.proc.pid  # type: ignore[union-attr]
            again = c.post("/trials", json={"realtime": False}).json()
            trial = wait_status(c, again["id"], {"succeeded", "failed"}, timeout=120)
            assert trial["status"] == "succeeded", trial["reason"]
    finally:
        server.stop()
    assert "Traceback" not in server.log.read_text()


@pytest.mark.slow
def test_a_killed_rig_process_fails_its_trial_keeps_its_steps_and_reconnects(
    tmp_path: Path,
) -> None:
    _lose_the_rig_process(tmp_path, signal.SIGKILL, "was killed by SIGKILL")


@pytest.mark.slow
def test_a_hung_rig_process_is_killed_after_its_heartbeat_stops(tmp_path: Path) -> None:
    _lose_the_rig_process(
        tmp_path, signal.SIGSTOP, f"stopped answering for {HEARTBEAT_TIMEOUT_S:g} s"
    )


def _gone(pid: int, timeout: float) -> bool:
    """True once ``pid`` has exited (a zombie waiting for its reaper counts as exited)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except FileNotFoundError:
            return True
        if state in ("Z", "X"):
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize("ending", ["stopped", "killed"])
def test_the_rig_process_never_outlives_the_server(tmp_path: Path, ending: str) -> None:
    server = ServerProcess(tmp_path / "log.sqlite").start()
    try:
        with server.client() as c:
            pid = int(_rig(c)["details"]["rig_process_pid"])
        assert not _gone(pid, 0.5)
        if ending == "killed":  # no shutdown at all: the pipe closes with the server
            server.kill()
        else:
            server.stop()
        assert _gone(pid, 10.0), f"rig process {pid} outlived the server ({ending})"
    finally:
        server.stop()
