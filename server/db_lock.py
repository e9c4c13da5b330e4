"""One server per database: an exclusive ``flock`` on ``<db>.lock`` that holds the owner's pid.

The lock is taken before the database is opened and held for the server's life, so crash
recovery (marking a dead server's trials ``interrupted``) only ever runs in the one live
owner. The kernel releases a ``flock`` when its process dies, however it dies, so a
killed server never leaves a stale lock behind; the pid in the file is only for the
message a second server prints.
"""

from __future__ import annotations

import fcntl
import os
import threading
from pathlib import Path

from server.errors import DatabaseInUse, DatabaseRefused

_held: dict[Path, DatabaseLock] = {}
_held_lock = threading.Lock()


def lock_path(db: Path) -> Path:
    return db.with_name(db.name + ".lock")


class DatabaseLock:
    """Reentrant within this process (the CLI takes it first, the supervisor again)."""

    def __init__(self, db: Path, fd: int) -> None:
        self.db = db
        self._fd = fd
        self._users = 1

    @classmethod
    def acquire(cls, db: Path) -> DatabaseLock:
        key = db.resolve()
        with _held_lock:
            held = _held.get(key)
            if held is not None:
                held._users += 1
                return held
            path = lock_path(db)
            try:
                path.parent.mkdir(parents=True, exist_ok=True)
                fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            except OSError as exc:
                raise DatabaseRefused(f"cannot create the lock file {path}: {exc}") from None
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                owner = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise DatabaseInUse(
                    f"the trial log {db} is in use by another grasper serve (pid {owner});"
                    " stop that server first, or give this one another --db",
                    pid=owner,
                ) from None
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
            lock = _held[key] = cls(key, fd)
            return lock

    def release(self) -> None:
        with _held_lock:
            self._users -= 1
            if self._users > 0:
                return
            _held.pop(self.db, None)
            os.ftruncate(self._fd, 0)
            os.close(self._fd)  # closing the only descriptor releases the flock
