"""The rigs: their state, the object presets, the 3D view, and the emergency stop."""

from __future__ import annotations

from dataclasses import asdict

from fastapi import APIRouter

from server.deps import MUTATION, SupervisorDep
from server.models import EstopOut, RigEventOut, RigName, RigOut, RigsOut
from server.trial_runner import object_presets

router = APIRouter(tags=["rig"])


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
