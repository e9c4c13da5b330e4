"""Start-up refusals: exit code 2 and one line naming the cause, nothing touched."""

from __future__ import annotations

import os
import socket
import sqlite3
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cli.main import app
from harness.server_process import (
    ServerProcess,
    file_digest,
    free_port,
    refused_start,
    run_serve,
    wait_status,
)
from server.db import APPLICATION_ID
from server.trial_store import TrialStore

LEFT_OVER_FSIZE = 60_000
"""Bytes per file: SQLite's 32 KiB shared-memory file fits, marking 40 trials does not."""


@pytest.mark.parametrize(
    "schema",
    [
        "CREATE TABLE notes (id INTEGER PRIMARY KEY, text TEXT); INSERT INTO notes VALUES (1, 'x')",
        "CREATE TABLE trials (id INTEGER PRIMARY KEY, n TEXT); INSERT INTO trials VALUES (1, 'a')",
        "PRAGMA application_id = 1234; CREATE TABLE trials (id INTEGER PRIMARY KEY)",
    ],
)
def test_a_database_that_is_not_ours_is_refused_untouched(tmp_path: Path, schema: str) -> None:
    db = tmp_path / "other.sqlite"
    with sqlite3.connect(db) as conn:
        conn.executescript(schema)
    conn.close()
    before = file_digest(db)
    stderr = refused_start("--db", str(db))
    assert str(db) in stderr and "refusing to touch it" in stderr
    assert file_digest(db) == before
    assert [p.name for p in tmp_path.iterdir()] == ["other.sqlite"]


def test_new_databases_are_marked_ours(tmp_path: Path) -> None:
    db = tmp_path / "new.sqlite"
    ServerProcess(db).start().stop()
    with sqlite3.connect(db) as conn:
        assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    conn.close()


def test_a_second_server_on_the_same_database_is_refused_and_touches_nothing(
    tmp_path: Path,
) -> None:
    db = tmp_path / "log.sqlite"
    first = ServerProcess(db).start()
    try:
        with first.client() as c:
            trial_id = c.post("/trials", json={"options": {"max_duration_s": 600}}).json()["id"]
            wait_status(c, trial_id, {"running"})
            stderr = refused_start("--db", str(db))
            assert str(db) in stderr and f"pid {first.proc.pid}" in stderr  # type: ignore[union-attr]
            assert c.get(f"/trials/{trial_id}").json()["status"] == "running"
        first.kill()  # the kernel releases a dead server's lock
        second = ServerProcess(db).start()
        with second.client() as c:
            trial = c.get(f"/trials/{trial_id}").json()
            assert trial["status"] == "interrupted"
        second.stop()
    finally:
        first.stop()


def test_a_taken_port_is_named_with_its_owner_before_anything_starts(tmp_path: Path) -> None:
    with socket.socket() as holder:
        holder.bind(("127.0.0.1", 0))
        holder.listen(1)
        port = holder.getsockname()[1]
        result = run_serve("--port", str(port), "--no-viewer", "--db", str(tmp_path / "x.sqlite"))
    assert result.returncode == 2
    assert f"port {port} on 127.0.0.1 is already in use by pid {os.getpid()}" in result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.sqlite").exists()


def test_help_shows_every_default_and_the_viewer_port() -> None:
    text = CliRunner().invoke(app, ["serve", "--help"], env={"COLUMNS": "200"}).output
    for default in ("127.0.0.1", "8000", "data/grasper.sqlite", "8080", "sim"):
        assert f"[default: ({default})]" in text, default
    assert "--viewer-port" in text and "--token-file" in text and "--allowed-host" in text


@pytest.mark.parametrize("token", ["        ", "  padded-token  ", "two words here"])
def test_tokens_a_header_cannot_carry_arerefused_start(tmp_path: Path, token: str) -> None:
    stderr = refused_start("--token", token, "--db", str(tmp_path / "x.sqlite"))
    assert "without spaces" in stderr


def test_the_token_can_come_from_a_file(tmp_path: Path) -> None:
    secret = tmp_path / "token"
    secret.write_text("file-token-123\n")
    server = ServerProcess(tmp_path / "log.sqlite", "--token-file", str(secret)).start()
    try:
        with server.client() as c:
            assert c.post("/rig/estop").status_code == 401
            ok = c.post("/rig/estop", headers={"Authorization": "Bearer file-token-123"})
            assert ok.status_code == 200
    finally:
        server.stop()
    assert "file-token-123" not in " ".join(server.args)


def test_off_loopback_the_3d_view_stays_on_loopback_and_addresses_are_hosts(tmp_path: Path) -> None:
    server = ServerProcess(
        tmp_path / "log.sqlite",
        "--host",
        "0.0.0.0",
        "--token",
        "open-token-123",
        "--viewer-port",
        str(free_port()),
        viewer=True,
    ).start()
    try:
        with server.client() as c:
            url = c.get("/rig").json()["viewer_url"]
            port = server.port
            assert c.get("/health", headers={"Host": f"192.168.1.20:{port}"}).status_code == 200
            assert c.get("/health", headers={"Host": f"evil.example:{port}"}).status_code == 421
    finally:
        server.stop()
    assert url.startswith("http://127.0.0.1:")


def test_a_path_that_cannot_be_a_trial_log_is_named_with_the_cause(tmp_path: Path) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("not a database\n" * 100)
    assert "file is not a database" in refused_start("--db", str(text))
    assert text.read_text() == "not a database\n" * 100
    assert "is not a regular file" in refused_start("--db", str(tmp_path))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_a_config_file_that_is_not_toml_is_named(tmp_path: Path) -> None:
    config = tmp_path / "lab.toml"
    config.write_text("port = [\n")
    stderr = refused_start("--config", str(config), "--db", str(tmp_path / "x.sqlite"))
    assert f"the config file {config} is not valid TOML" in stderr


def test_a_full_disk_while_marking_left_over_trials_is_one_line_and_exit_2(tmp_path: Path) -> None:
    db = tmp_path / "log.sqlite"
    store = TrialStore(db)
    padding = "x" * 3000  # the update of 40 such rows needs more WAL than the limit allows
    for _ in range(40):
        store.set_running(store.create("sim", {"request": {}, "padding": padding}).id)
    store.close()
    stderr = refused_start("--db", str(db), file_size_limit=LEFT_OVER_FSIZE)
    line = stderr.strip().splitlines()[-1]
    assert line.startswith("grasper serve: cannot start: the trial log"), stderr
    assert str(db) in line and "cannot be written" in line, stderr
    statuses = {
        t.status for t in TrialStore(db).list_trials(status=None, rig=None, limit=50, offset=0)[0]
    }
    assert statuses == {"running"}
