"""A server whose trial log cannot be written fails closed: trials fail, new ones get 503."""

from __future__ import annotations

import os
import sqlite3
from pathlib import Path

import httpx
import pytest

from harness.server_process import ServerProcess, file_digest, refused_start, wait_status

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


def damage_steps(db: Path) -> None:
    """Random bytes over the second half of the steps table's pages (past its first), nowhere
    else, once every step is in the main file."""
    with sqlite3.connect(db) as conn:
        conn.execute("PRAGMA wal_checkpoint(TRUNCATE)")
    conn.close()
    steps_pages = "SELECT pageno FROM dbstat WHERE name = 'steps' ORDER BY pageno"
    with sqlite3.connect(db) as conn:
        pages = [p for (p,) in conn.execute(steps_pages)][1:]
        size = conn.execute("PRAGMA page_size").fetchone()[0]
    conn.close()
    with open(db, "r+b") as f:
        for page in pages[len(pages) // 2 :]:
            f.seek((page - 1) * size + 100)
            f.write(os.urandom(size // 2))


def test_a_log_corrupted_while_running_fails_closed_and_is_refused_at_the_next_start(
    tmp_path: Path,
) -> None:
    db = tmp_path / "log.sqlite"
    server = ServerProcess(db).start()
    try:
        with server.client() as c:
            trial_id = c.post("/trials", json={"realtime": False}).json()["id"]
            wait_status(c, trial_id, {"succeeded", "failed"}, timeout=120)
            assert c.get("/health").json()["status"] == "ok"
            damage_steps(db)
            read = c.get(f"/trials/{trial_id}/steps", params={"after_seq": 300, "limit": 1000})
            assert read.status_code == 503, read.text
            assert read.json()["error"] == "log_unavailable"
            assert f"the trial log {db} is corrupt" in read.json()["message"]

            health = c.get("/health").json()
            assert health["status"] == "degraded"
            assert f"the trial log {db} is corrupt" in health["log_problem"]
            assert health["problems"] == [health["log_problem"]]

            refused = c.post("/trials", json={"realtime": False})
            assert refused.status_code == 503
            assert "is corrupt" in refused.json()["message"]
            assert c.get("/trials").json()["total"] == 1
            log = server.log.read_text()
            assert " 500 " not in log and "Traceback" not in log, log[-3000:]
            with (
                pytest.raises(httpx.RemoteProtocolError, match="incomplete chunked read"),
                c.stream("GET", f"/trials/{trial_id}/steps.csv") as export,
            ):
                assert export.status_code == 200
                for _ in export.iter_bytes():
                    pass
    finally:
        server.stop()
    before = file_digest(db)
    stderr = refused_start("--db", str(db))
    assert f"the trial log {db} is" in stderr and "corrupt" in stderr
    assert file_digest(db) == before
