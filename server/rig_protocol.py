"""The messages between the server and a rig process, and what they carry.

Messages are tuples ``(tag, *fields)`` pickled over a ``multiprocessing`` pipe. The server
sends commands (``RUN``, ``ABORT``, ``ESTOP``, ``MAKE_SAFE``, ``CALL``, ``LOG_FAILURE``,
``CLOSE``); the rig process sends what the server serves (``STATUS`` snapshots, also its
heartbeat, the trial log's ``RECORD_RUN``/``STEP``/``FINISH``, the live view's
``OPEN_FEED``/``SHOW_TASK``, job ``STATE``) and the ends of jobs and requests (``DONE``,
``REPLY``). Errors cross as ``PackedError`` records, rebuilt as their own type when it is
one of the project's or a builtin one.
"""

from __future__ import annotations

import builtins
import importlib
from dataclasses import dataclass, field
from typing import Any

from devices.rig import RigDescription

# server -> rig process
RUN, ABORT, ESTOP, MAKE_SAFE, CALL, LOG_FAILURE, CLOSE = (
    "run", "abort", "estop", "make_safe", "call", "log_failure", "close"
)  # fmt: skip
# rig process -> server
STATUS, RECORD_RUN, OPEN_FEED, SHOW_TASK, STEP, FINISH, STATE, DONE, REPLY = (
    "status", "record_run", "open_feed", "show_task", "step", "finish", "state", "done", "reply"
)  # fmt: skip

HEARTBEAT_S = 0.5
"""How often the rig process sends its status when nothing else happens."""
HEARTBEAT_TIMEOUT_S = 5.0
"""Silence after which the server takes the rig process for hung (and kills it)."""
START_WAIT_S = 120.0
"""A new rig process imports the simulation and the drivers: slow on a loaded machine."""
MAKE_SAFE_WAIT_S = 3.0
"""Bound of the rig's stop (e-stop, shutdown): the reply comes within it, safe or not."""
ESTOP_TRIAL_WAIT_S = 3.0
"""Bound of the e-stopped trial's end (it still ends by itself within its step deadline)."""
SHUTDOWN_WAIT_S = 5.0
"""Bound of each shutdown stage: the running job's end, then closing the rig."""


@dataclass(frozen=True, slots=True)
class RigSpec:
    """What a rig process needs to build its rig (picklable: no settings object)."""

    kind: str
    db: str
    gantry_port: str | None = None
    regulator_port: str | None = None


@dataclass(frozen=True, slots=True)
class DeviceView:
    port: str | None
    connected: bool


@dataclass(frozen=True, slots=True)
class RigView:
    """The drivers of the live serial rig as ``GET /rig/{kind}/status`` shows them."""

    gantry: DeviceView | None = None
    regulator: DeviceView | None = None


@dataclass(frozen=True, slots=True)
class RigSnapshot:
    """A rig process's state for ``GET /rig`` and admission, sent with every heartbeat."""

    pid: int
    description: RigDescription
    connected: bool
    failure: str | None = None
    current: RigView | None = None


@dataclass(frozen=True, slots=True)
class PackedError:
    module: str
    name: str
    message: str
    detail: dict[str, Any] = field(default_factory=dict)


def pack_error(exc: BaseException) -> PackedError:
    detail = getattr(exc, "detail", None)
    return PackedError(
        type(exc).__module__,
        type(exc).__qualname__,
        str(exc),
        dict(detail) if isinstance(detail, dict) else {},
    )


def unpack_error(packed: PackedError) -> Exception:
    """The error as its own type (project or builtin), else a ``RuntimeError`` naming it."""
    cls: Any = None
    if packed.module == "builtins":
        cls = getattr(builtins, packed.name, None)
    elif packed.module.split(".")[0] in ("server", "devices", "sim", "controllers", "calibration"):
        cls = getattr(importlib.import_module(packed.module), packed.name, None)
    if not (isinstance(cls, type) and issubclass(cls, Exception)):
        return RuntimeError(f"{packed.name}: {packed.message}")
    exc: Any = cls.__new__(cls)
    Exception.__init__(exc, packed.message)
    if packed.module.startswith("server"):
        exc.message = packed.message
        exc.detail = packed.detail
        for key, value in packed.detail.items():
            setattr(exc, key, value)
    return exc
