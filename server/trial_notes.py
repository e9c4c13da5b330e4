"""Free-text notes on trials (table ``trial_notes``, migration 0003).

Notes are written by hand and read with the trials list, so each call opens a short-lived
connection of its own (WAL: it never waits for the step writer) and closes it again.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import closing, contextmanager
from pathlib import Path

import sqlite_utils

from server import db as dbmod
from server.trial_store import utc_now

MAX_NOTE_CHARS = 4000


@contextmanager
def _connection(path: Path | str) -> Iterator[sqlite_utils.Database]:
    db = dbmod.connect(path)
    with closing(db.conn):
        yield db


def get_note(path: Path | str, trial_id: int) -> tuple[str, str | None]:
    """``(note, updated_at)``; a trial without a note has the empty note."""
    with _connection(path) as db:
        row = db.execute(
            "SELECT note, updated_at FROM trial_notes WHERE trial_id = ?", [trial_id]
        ).fetchone()
    return (row[0], row[1]) if row else ("", None)


def set_note(path: Path | str, trial_id: int, note: str) -> str | None:
    """Store ``note`` (the empty note deletes it); when it was written, or None if deleted."""
    now = utc_now() if note else None
    with _connection(path) as db, db.conn:
        if note:
            db.execute(
                "INSERT INTO trial_notes (trial_id, note, updated_at) VALUES (?, ?, ?)"
                " ON CONFLICT (trial_id) DO UPDATE SET note = excluded.note,"
                " updated_at = excluded.updated_at",
                [trial_id, note, now],
            )
        else:
            db.execute("DELETE FROM trial_notes WHERE trial_id = ?", [trial_id])
    return now


def all_notes(path: Path | str) -> dict[int, str]:
    with _connection(path) as db:
        rows = db.execute("SELECT trial_id, note FROM trial_notes").fetchall()
    return {int(r[0]): r[1] for r in rows}
