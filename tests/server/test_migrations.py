"""Numbered migrations: recorded, idempotent, and an old database upgrades without loss."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import sqlite_utils

from migrations import (
    applied_migrations,
    apply_migrations,
    latest_migration,
    migration_files,
    split_statements,
)
from server.db import connect

FIRST = migration_files()[0][0]
SECOND = migration_files()[1][0]


def _fill_first_schema(db: sqlite_utils.Database, trials: int, steps: int) -> None:
    for i in range(trials):
        db.execute(
            "INSERT INTO trials (rig, status, created_at, config, neuron_names, summary)"
            " VALUES (?, ?, ?, ?, ?, ?)",
            [
                "sim",
                "succeeded",
                f"2026-01-0{i + 1}",
                json.dumps({"seed": i}),
                json.dumps(["a", "b"]),
                json.dumps({"success": True}),
            ],
        )
        trial_id = db.execute("SELECT max(id) FROM trials").fetchone()[0]
        rows = [
            (
                trial_id,
                k,
                0.1 * k,
                1 + k % 9,
                *[0.01 * k] * 12,
                json.dumps([k, -k]),
                *[0.2] * 4,
                *[0.3] * 4,
                *[1.0] * 4,
                2.5,
            )
            for k in range(steps)
        ]
        db.conn.executemany(f"INSERT INTO steps VALUES ({', '.join('?' * 30)})", rows)
        db.conn.commit()


def test_migrations_are_numbered_and_distinct() -> None:
    names = [name for name, _ in migration_files()]
    assert names == sorted(names)
    assert [int(n[:4]) for n in names] == list(range(1, len(names) + 1))
    assert latest_migration() == names[-1]


def test_upgrade_from_the_first_migration_keeps_every_row(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    db = sqlite_utils.Database(path)
    assert apply_migrations(db, stop_before=SECOND) == [FIRST]
    _fill_first_schema(db, trials=3, steps=250)
    before_trials = list(db.query("SELECT * FROM trials ORDER BY id"))
    before_steps = list(db.query("SELECT * FROM steps ORDER BY trial_id, seq"))
    db.close()

    upgraded = connect(path, migrate=True)  # what the server does at start-up
    assert applied_migrations(upgraded) == [name for name, _ in migration_files()]
    after_trials = list(upgraded.query("SELECT * FROM trials ORDER BY id"))
    after_steps = list(upgraded.query("SELECT * FROM steps ORDER BY trial_id, seq"))
    assert len(after_steps) == 750
    for old, new in zip(before_trials, after_trials, strict=True):
        assert {k: new[k] for k in old} == old
        assert new["overruns"] == 0
    for old, new in zip(before_steps, after_steps, strict=True):
        assert {k: new[k] for k in old} == old
        assert new["overrun"] == 0 and new["wall_time"] is None
    assert "rig_events" in upgraded.table_names()
    assert upgraded.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_applying_twice_is_a_no_op(tmp_path: Path) -> None:
    db = connect(tmp_path / "t.sqlite", migrate=True)
    schema = db.schema
    assert apply_migrations(db) == []
    assert db.schema == schema
    assert len(applied_migrations(db)) == len(migration_files())


def test_a_failing_migration_leaves_no_trace(tmp_path: Path) -> None:
    from sqlite_utils.migrations import Migrations

    db = sqlite_utils.Database(tmp_path / "t.sqlite")
    broken = Migrations("broken-set")

    @broken(name="0001_half")
    def half(database: sqlite_utils.Database) -> None:
        for statement in split_statements("CREATE TABLE a (x INTEGER);\nCREATE TABLE a (y);"):
            database.execute(statement)

    with pytest.raises(Exception, match="already exists"):
        broken.apply(db)
    assert "a" not in db.table_names()
    assert broken.pending(db)[0].name == "0001_half"


def test_statement_splitter_handles_comments_and_rejects_fragments() -> None:
    sql = "-- a comment; with a semicolon\nCREATE TABLE t (x);\n\nINSERT INTO t VALUES (';');\n"
    assert split_statements(sql) == [
        "-- a comment; with a semicolon\nCREATE TABLE t (x);",
        "INSERT INTO t VALUES (';');",
    ]
    with pytest.raises(ValueError, match="incomplete"):
        split_statements("CREATE TABLE t (x")
