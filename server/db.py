"""Opening the trial-log database: one SQLite file in WAL mode, migrated to the latest schema."""

from __future__ import annotations

import sqlite3
from pathlib import Path

import sqlite_utils

from migrations import apply_migrations


def connect(path: Path | str, *, migrate: bool = False) -> sqlite_utils.Database:
    """A connection usable from any one thread at a time (callers serialise access).

    WAL lets the step writer commit while API readers read; ``busy_timeout`` makes a
    writer wait for another writer's short transaction instead of failing.
    """
    if str(path) != ":memory:":
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    conn = sqlite3.connect(str(path), check_same_thread=False, timeout=10.0)
    conn.execute("PRAGMA busy_timeout = 10000")
    conn.execute("PRAGMA foreign_keys = ON")
    db = sqlite_utils.Database(conn)
    if migrate:
        db.enable_wal()
        conn.execute("PRAGMA synchronous = NORMAL")
        apply_migrations(db)
    else:
        conn.execute("PRAGMA synchronous = NORMAL")
    return db
