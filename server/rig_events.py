"""The rig's connection events: which firmware answered, in which dialect, with what.

Recorded on every start-up connect and every reconnect of a rig with serial devices, so
that the rig's events say what board the trials after them ran on (M115's FIRMWARE_NAME,
the dialect the driver speaks to it, the enabled ``Cap:`` flags). An unknown firmware is
talked to as plain Marlin 2.x; that fallback is recorded as a ``warning`` event too.
"""

from __future__ import annotations

from devices.marlin.lines import identify_firmware
from devices.rig import RigDescription
from server.trial_store import TrialStore


def connection_events(description: RigDescription) -> list[tuple[str, str]]:
    """``(event kind, detail)`` for a freshly connected rig; none for rigs without a gantry port."""
    details = description.details
    port = details.get("gantry_port")
    if not port:
        return []
    dialect = identify_firmware(str(details.get("firmware", "")))
    caps = details.get("capabilities") or "none"
    detail = (
        f"gantry on {port}: {dialect.describe()}; capabilities: {caps};"
        f" regulator on {details.get('regulator_port', '?')}"
    )
    events = [("connected", detail)]
    if not dialect.known:
        events.append(("warning", f"gantry on {port}: {dialect.describe()}"))
    return events


def record_connection(store: TrialStore, rig: str, description: RigDescription) -> None:
    """Log the connection events of ``rig`` (call after each successful connect)."""
    for kind, detail in connection_events(description):
        store.record_event(rig, kind, None, detail)
