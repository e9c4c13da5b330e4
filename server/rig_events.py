"""The rig's own events: which board connected, and the fault that made it go safe.

A ``connected`` event on every start-up connect and every reconnect of a rig with serial
devices says what board the trials after it ran on (M115's FIRMWARE_NAME, the dialect the
driver speaks to it, the enabled ``Cap:`` flags). An unknown firmware is talked to as plain
Marlin 2.x; that fallback is recorded as a ``warning`` event too. A ``fault`` event names
the failure (a pneumatic watchdog, a dropout, a timeout...) that left the rig safe and
disconnected after a job, so ``GET /rig`` and the rig panel show it beside the trial's reason.
"""

from __future__ import annotations

import logging

from devices.marlin.lines import identify_firmware
from devices.rig import RigDescription
from server.errors import LogUnavailable
from server.trial_store import TrialStore

log = logging.getLogger(__name__)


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


def record_fault(store: TrialStore, rig: str, job_id: int, failure: str | None) -> None:
    """Log why the rig went safe during job ``job_id`` (trials have positive ids), if it did."""
    if failure is None:
        return
    try:
        store.record_event(rig, "fault", job_id if job_id > 0 else None, failure)
    except LogUnavailable as exc:  # the log is down: the trial's own reason still names it
        log.error("rig %s: could not record the fault %r: %s", rig, failure, exc)
