"""``GET /health``: is the service up, are its rigs connected, is the step log writing."""

from __future__ import annotations

import time

from fastapi import APIRouter

from server.deps import SupervisorDep
from server.models import HealthOut

router = APIRouter(tags=["health"])


@router.get("/health")
async def health(sup: SupervisorDep) -> HealthOut:
    rigs = {kind: s.connected for kind, s in sup.sessions.items()}
    writer_ok = sup.writer.failed is None
    ok = writer_ok and all(rigs.values())
    return HealthOut(
        status="ok" if ok else "degraded",
        version=sup.version,
        rigs=rigs,
        step_writer_ok=writer_ok,
        steps_logged=sup.writer.rows_written,
        uptime_s=time.monotonic() - sup.started_monotonic,
        auth_required=sup.settings.token is not None,
    )
