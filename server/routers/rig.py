"""The rigs: their state, the object presets, the 3D view, and the emergency stop.

``GET /rig/{kind}/status`` is the rig panel's detail: each device's connection, the
latest pressures of a running trial, the recent events and the last error.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel, Field

from server.deps import MUTATION, SupervisorDep
from server.models import ErrorOut, EstopOut, RigEventOut, RigName, RigOut, RigsOut
from server.steps import PRESSURE_COLUMNS
from server.trial_runner import object_presets

router = APIRouter(tags=["rig"])
EVENTS = 20


class DeviceOut(BaseModel):
    name: str = Field(description="gantry or regulator")
    port: str | None
    connected: bool


class RigStatusOut(BaseModel):
    kind: RigName
    connected: bool
    devices: list[DeviceOut] = Field(description="empty for the sim rig and between virtual trials")
    running_trial_id: int | None
    queued_trial_ids: list[int]
    pressures_psig: dict[str, float] | None = Field(
        description="muscle, jaw1..3 at the running trial's latest logged step (null when idle)"
    )
    pressures_t: float | None = Field(description="rig time of those pressures")
    last_error: str | None
    recent_events: list[RigEventOut] = Field(description="latest first")


def _devices(rig: Any) -> list[DeviceOut]:
    """The drivers of a serial rig (duck-typed: the sim rig has none)."""
    out = []
    for name in ("gantry", "regulator"):
        driver = getattr(rig, name, None)
        if driver is not None:
            out.append(
                DeviceOut(name=name, port=getattr(driver, "port", None), connected=driver.connected)
            )
    return out


@router.get("/rig")
async def get_rigs(sup: SupervisorDep) -> RigsOut:
    """Every rig this server runs, whether it is connected and what it is doing."""
    rigs = []
    for session in sup.sessions.values():
        running, queued = session.state()
        d = session.description
        rigs.append(
            RigOut(
                kind=session.kind,  # type: ignore[arg-type]
                name=d.name,
                connected=session.connected,
                running_trial_id=running,
                queued_trial_ids=queued,
                control_period_s=d.control_period_s,
                workspace_lower=d.workspace.lower,
                workspace_upper=d.workspace.upper,
                details=dict(d.details),
                last_error=session.last_error,
                recent_events=[
                    RigEventOut.model_validate(e) for e in sup.store.events(session.kind, 5)
                ],
            )
        )
    presets = {name: asdict(spec) for name, spec in object_presets().items()}
    return RigsOut(rigs=rigs, presets=presets, viewer_url=sup.viewer.url if sup.viewer else None)


@router.post("/rig/estop", dependencies=MUTATION)
async def emergency_stop(sup: SupervisorDep, rig: RigName | None = None) -> EstopOut:
    """Stop now: abort running and queued trials, stop the gantry, vent the muscle, hold the jaws.

    Without ``rig`` every rig is stopped. Works in any state, also when nothing runs.
    """
    kinds, aborted, failures = await sup.estop(rig)
    detail = f"stopped {', '.join(kinds)}; aborted trials: {aborted or 'none'}"
    if failures:
        detail += "; NOT SAFE: " + "; ".join(f"{k}: {why}" for k, why in failures.items())
    return EstopOut(
        rigs=kinds,  # type: ignore[arg-type]
        aborted_trial_ids=aborted,
        failures=failures,
        detail=detail,
    )


@router.post(
    "/rig/{kind}/reconnect",
    dependencies=MUTATION,
    responses={409: {"model": ErrorOut, "description": "busy, or the rig did not reconnect"}},
)
async def reconnect_rig(kind: RigName, sup: SupervisorDep) -> RigStatusOut:
    """Reopen a rig that failed (at start-up or after a fault) without restarting the server.

    Runs as a job of the rig's session, so it is refused (409) while a trial or another job
    runs; the hardware rig then re-homes and prepares its jaws as at start-up.
    """
    await sup.reconnect(kind)
    return get_rig_status(kind, sup)


@router.get(
    "/rig/{kind}/status",
    responses={422: {"model": ErrorOut, "description": "rig not configured on this server"}},
)
def get_rig_status(kind: RigName, sup: SupervisorDep) -> RigStatusOut:
    """Connection of each device, live pressures of a running trial, events and errors."""
    session = sup.session(kind)
    running, queued = session.state()
    pressures, at = None, None
    if running is not None:
        count = sup.store.step_count(running)
        last = sup.store.steps(running, after_seq=count - 2, limit=1) if count else []
        if last:
            pressures = {c.removeprefix("p_"): float(last[0][c]) for c in PRESSURE_COLUMNS}
            at = float(last[0]["t"])
    return RigStatusOut(
        kind=kind,
        connected=session.connected,
        devices=_devices(session.status.current if session.status else None),
        running_trial_id=running,
        queued_trial_ids=queued,
        pressures_psig=pressures,
        pressures_t=at,
        last_error=session.last_error,
        recent_events=[RigEventOut.model_validate(e) for e in sup.store.events(kind, EVENTS)],
    )
