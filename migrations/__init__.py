"""Numbered schema migrations of the trial log, applied at start-up and recorded in the DB.

Each ``NNNN_name.sql`` file in this package is one migration, applied in number order
inside a transaction together with its record in ``_sqlite_migrations`` (sqlite-utils'
migrations table), so a migration is either wholly applied or not at all, and applying
twice is a no-op. A migration is never edited once released: schema changes add a file.
"""

from __future__ import annotations

import re
import sqlite3
from collections.abc import Callable
from importlib import resources

import sqlite_utils
from sqlite_utils.migrations import Migrations

MIGRATION_SET = "sns-grasper"
_NAME = re.compile(r"^(\d{4})_[a-z0-9_]+\.sql$")


def migration_files() -> list[tuple[str, str]]:
    """``(name, sql)`` of every migration shipped in this package, in number order."""
    files = [f for f in resources.files(__package__).iterdir() if _NAME.match(f.name)]
    numbers = [int(f.name[:4]) for f in files]
    if len(set(numbers)) != len(numbers):
        raise RuntimeError(f"two migrations share a number: {sorted(f.name for f in files)}")
    return [
        (f.name.removesuffix(".sql"), f.read_text()) for f in sorted(files, key=lambda f: f.name)
    ]


def split_statements(sql: str) -> list[str]:
    """Split a script into complete statements (``executescript`` would commit mid-migration)."""
    statements: list[str] = []
    pending = ""
    for line in sql.splitlines(keepends=True):
        pending += line
        if sqlite3.complete_statement(pending):
            if pending.strip():
                statements.append(pending.strip())
            pending = ""
    if pending.strip() and not all(
        ln.strip().startswith("--") or not ln.strip() for ln in pending.splitlines()
    ):
        raise ValueError(f"incomplete SQL statement at the end of a migration: {pending!r}")
    return statements


def _runner(name: str, sql: str) -> Callable[[sqlite_utils.Database], None]:
    def run(db: sqlite_utils.Database) -> None:
        for statement in split_statements(sql):
            db.execute(statement)

    run.__name__ = name
    return run


def build_migrations() -> Migrations:
    migrations = Migrations(MIGRATION_SET)
    for name, sql in migration_files():
        migrations(name=name)(_runner(name, sql))
    return migrations


def apply_migrations(db: sqlite_utils.Database, *, stop_before: str | None = None) -> list[str]:
    """Apply every pending migration (or those before ``stop_before``); return the applied names."""
    migrations = build_migrations()
    before = {m.name for m in migrations.applied(db)}
    migrations.apply(db, stop_before=stop_before)
    return [m.name for m in migrations.applied(db) if m.name not in before]


def applied_migrations(db: sqlite_utils.Database) -> list[str]:
    return [m.name for m in build_migrations().applied(db)]


def latest_migration() -> str:
    return migration_files()[-1][0]
