"""``GET /health``: is the service up, are its rigs connected, can the trial log be written."""

from __future__ import annotations

import time

from fastapi import APIRouter

from server.deps import SupervisorDep
from server.models import HealthOut

router = APIRouter(tags=["health"])


@router.get("/health")
async def health(sup: SupervisorDep) -> HealthOut:
    rigs = {kind: s.connected for kind, s in sup.sessions.items()}
    log_problem = sup.log_problem()
    writer_ok = sup.writer.failure is None
    ok = log_problem is None and all(rigs.values())
    return HealthOut(
        status="ok" if ok else "degraded",
        version=sup.version,
        rigs=rigs,
        step_writer_ok=writer_ok,
        log_problem=log_problem,
        problems=[
            *([log_problem] if log_problem else []),
            *(f"rig {kind} is not connected" for kind, up in rigs.items() if not up),
        ],
        steps_logged=sup.writer.rows_written,
        steps_lost=sup.writer.rows_lost,
        uptime_s=time.monotonic() - sup.started_monotonic,
        auth_required=sup.settings.token is not None,
    )
