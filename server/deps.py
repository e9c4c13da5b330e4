"""``Annotated`` dependencies shared by the routers."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from server.auth import require_mutation_access
from server.supervisor import Supervisor


async def get_supervisor(request: Request) -> Supervisor:
    sup: Supervisor = request.app.state.supervisor
    return sup


SupervisorDep = Annotated[Supervisor, Depends(get_supervisor)]
MUTATION = [Depends(require_mutation_access)]
"""Dependencies of every mutating endpoint: token (when configured) and same origin."""
