"""Opening the trial-log database: one SQLite file in WAL mode, migrated to the latest schema.

Before anything is written, an existing file is inspected through a read-only connection:
it must pass ``PRAGMA quick_check`` and be ours, that is carry our ``application_id``, or
be an empty database, or be a trial log made before the mark existed (application id 0
with our migration record). Anything else is refused untouched, with the file's name.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

import sqlite_utils

from migrations import MIGRATION_SET, apply_migrations
from server.errors import DatabaseRefused

APPLICATION_ID = 0x534E5347
"""``PRAGMA application_id`` of every trial log ("SNSG"), set when the file is created."""
_checked: dict[Path, str] = {}
"""What this process found when it checked a file (the check reads the whole file)."""
CORRUPTION_CODES = frozenset({sqlite3.SQLITE_CORRUPT, sqlite3.SQLITE_NOTADB})


def is_corruption(exc: BaseException) -> bool:
    """True for SQLite's "database disk image is malformed" and "file is not a database"."""
    if not isinstance(exc, sqlite3.DatabaseError):
        return False
    code = getattr(exc, "sqlite_errorcode", None)
    return (code is not None and code & 0xFF in CORRUPTION_CODES) or "malformed" in str(exc)


def check(path: Path) -> str:
    """``"new"`` (absent or empty), ``"ours"`` or ``"legacy"``; raise if it must be refused.

    Only reads, through a read-only connection; the verdict is remembered for ``connect``.
    """
    resolved = path.resolve()
    if resolved not in _checked:
        _checked[resolved] = _existing_kind(path)
    return _checked[resolved]


def _existing_kind(path: Path) -> str:
    if path.exists() and not path.is_file():
        raise DatabaseRefused(f"the trial log {path} is not a regular file")
    if not path.exists() or path.stat().st_size == 0:
        return "new"
    try:
        conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    except sqlite3.Error as exc:
        raise DatabaseRefused(f"cannot open the trial log {path}: {exc}") from None
    try:
        verdict = conn.execute("PRAGMA quick_check").fetchall()
        if verdict != [("ok",)]:
            problems = "; ".join(str(r[0]) for r in verdict[:3])
            raise DatabaseRefused(f"the trial log {path} is corrupt (quick_check: {problems})")
        app_id = conn.execute("PRAGMA application_id").fetchone()[0]
        if app_id == APPLICATION_ID:
            return "ours"
        if app_id != 0:
            raise DatabaseRefused(
                f"{path} belongs to another application (application_id {app_id:#x});"
                " refusing to touch it: give the server another --db"
            )
        tables = {
            r[0]
            for r in conn.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'"
            )
        }
        if not tables:
            return "new"
        if (
            "_sqlite_migrations" in tables
            and conn.execute(
                "SELECT count(*) FROM _sqlite_migrations WHERE migration_set = ?", [MIGRATION_SET]
            ).fetchone()[0]
        ):
            return "legacy"
        raise DatabaseRefused(
            f"{path} is an SQLite database of something else (tables: {', '.join(sorted(tables))});"
            " refusing to touch it: give the server another --db"
        )
    except sqlite3.DatabaseError as exc:
        raise DatabaseRefused(f"the trial log {path} is unreadable or corrupt: {exc}") from None
    finally:
        conn.close()


def connect(path: Path | str, *, migrate: bool = False) -> sqlite_utils.Database:
    """A connection usable from any one thread at a time (callers serialise access).

    ``migrate`` (the server's start-up) first checks the file as described above, then
    marks a new file as ours and applies pending migrations. WAL lets the step writer
    commit while API readers read; ``busy_timeout`` makes a writer wait for another
    writer's short transaction instead of failing.
    """
    memory = str(path) == ":memory:"
    kind = "new"
    if migrate and not memory:
        kind = check(Path(path))
        try:
            Path(path).parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise DatabaseRefused(
                f"cannot create the folder of the trial log {path}: {exc}"
            ) from None
    conn = sqlite3.connect(str(path), check_same_thread=False, timeout=10.0)
    conn.execute("PRAGMA busy_timeout = 10000")
    conn.execute("PRAGMA foreign_keys = ON")
    db = sqlite_utils.Database(conn)
    if migrate:
        try:
            if kind != "ours":
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
            db.enable_wal()
            conn.execute("PRAGMA synchronous = NORMAL")
            apply_migrations(db)
        except sqlite3.Error as exc:
            conn.close()
            raise DatabaseRefused(f"cannot use {path} as the trial log: {exc}") from None
        if not memory:
            _checked[Path(path).resolve()] = "ours"
    else:
        conn.execute("PRAGMA synchronous = NORMAL")
    return db
