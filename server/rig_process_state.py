"""What the API reads of a rig session: its rig process's last snapshot, and why not.

The rig process sends a ``RigSnapshot`` with every heartbeat and after every job and
stop; the session keeps the last one. A rig whose process is not running is not
connected, whatever its last snapshot said, and its failure is why the process ended.
"""

from __future__ import annotations

from devices.rig import RigDescription
from server import rig_protocol as p
from server.rig_link import RigLink


class RigProcessState:
    def __init__(self, kind: str) -> None:
        self.kind = kind
        self.last_error: str | None = None
        self._link: RigLink | None = None
        self._snapshot: p.RigSnapshot | None = None
        self._exit_reason: str | None = None

    @property
    def status(self) -> p.RigSnapshot | None:
        """The rig process's last snapshot (None before its first)."""
        return self._snapshot

    @property
    def alive(self) -> bool:
        return self._link is not None and self._link.alive

    @property
    def description(self) -> RigDescription:
        if self._snapshot is not None:
            return self._snapshot.description
        name = f"{self.kind} rig (its process did not start)"
        return RigDescription(kind=self.kind, name=name)  # type: ignore[arg-type]

    @property
    def connected(self) -> bool:
        return self.alive and self._snapshot is not None and self._snapshot.connected

    @property
    def failure(self) -> str | None:
        """Why the rig went safe (or its process ended), until it is reconnected."""
        if not self.alive:
            return self._exit_reason
        return None if self._snapshot is None else self._snapshot.failure
