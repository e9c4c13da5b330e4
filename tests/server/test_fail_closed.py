"""A server whose trial log cannot be written fails closed: trials fail, new ones get 503."""

from __future__ import annotations

from pathlib import Path

from harness.server_process import ServerProcess, wait_status

FILE_SIZE_LIMIT = 200_000
"""Bytes per file: the schema and a trial's row fit, a trial's steps do not (a full disk)."""


def test_a_full_disk_fails_the_trial_degrades_health_and_refuses_new_trials(
    tmp_path: Path,
) -> None:
    db = tmp_path / "log.sqlite"
    server = ServerProcess(db, file_size_limit=FILE_SIZE_LIMIT).start()
    try:
        with server.client() as c:
            assert c.get("/health").json()["status"] == "ok"
            created = c.post("/trials", json={"realtime": False})
            assert created.status_code == 201
            trial = wait_status(c, created.json()["id"], {"succeeded", "failed"}, timeout=120)
            assert trial["status"] == "failed"
            assert "trial log" in trial["reason"] and str(db) in trial["reason"]

            health = c.get("/health").json()
            assert health["status"] == "degraded"
            assert health["step_writer_ok"] is False
            assert str(db) in health["log_problem"]
            assert health["problems"] == [health["log_problem"]]

            refused = c.post("/trials", json={"realtime": False})
            assert refused.status_code == 503
            body = refused.json()
            assert body["error"] == "log_unavailable"
            assert "cannot be written" in body["message"]
            assert c.get("/trials").json()["total"] == 1
    finally:
        server.stop()
    log = server.log.read_text()
    assert " 500 " not in log and "Traceback" not in log, log[-3000:]
