"""A private PyBullet client per world, opened without PyBullet's chatter on stdout.

PyBullet's C core prints its build banner and ``argv[0]=`` straight to file descriptor 1,
which would corrupt ``grasper sim --json``. Importing and connecting with fd 1 pointed at
stderr keeps stdout clean for the caller. Each world gets its own client so several can
run in one process (the server) or one per worker process (sweeps).
"""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any


@contextmanager
def stdout_to_stderr() -> Iterator[None]:
    """Point file descriptor 1 at stderr while PyBullet might print."""
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        os.dup2(2, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def new_client(gui: bool = False) -> Any:
    """A fresh ``BulletClient`` (DIRECT, or GUI when asked)."""
    with stdout_to_stderr():
        import pybullet
        from pybullet_utils.bullet_client import BulletClient

        return BulletClient(connection_mode=pybullet.GUI if gui else pybullet.DIRECT)
