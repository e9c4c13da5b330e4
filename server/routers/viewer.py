"""The 3D view's replay: which stored trial it shows and at what time, tied to the dashboard.

``PUT /viewer/replay`` loads a stored trial into the viser scene and moves it to ``t`` (the
dashboard's cursor); ``GET /viewer`` reports what the scene shows, including a time set
from the scene's own slider (``source: "viewer"``), which the dashboard follows.
"""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter
from pydantic import BaseModel, Field

from server.deps import MUTATION, SupervisorDep
from server.errors import RigUnavailable
from server.models import ErrorOut
from server.viewer import GantryViewer

router = APIRouter(tags=["viewer"])
MAX_REPLAY_STEPS = 100_000


class ReplayIn(BaseModel):
    trial_id: int = Field(ge=1, le=2**62)
    t: float = Field(0.0, ge=0.0, le=1e6, allow_inf_nan=False, description="rig seconds")


class ViewerOut(BaseModel):
    url: str
    mode: str = Field(description="idle, live (a trial runs) or replay")
    trial_id: int | None
    t: float | None
    grasper: tuple[float, float, float] | None = Field(description="the muscle ring's position")
    contraction_mm: float | None
    source: str = Field(description="who set the time: dashboard or viewer (its slider)")
    revision: int = Field(description="increases with every change of the scene")
    duration_s: float | None


def _viewer(sup: Any) -> GantryViewer:
    if sup.viewer is None:
        raise RigUnavailable("the 3D view is off on this server (start it with --viewer)")
    viewer: GantryViewer = sup.viewer
    return viewer


@router.get("/viewer", responses={409: {"model": ErrorOut, "description": "no 3D view"}})
async def get_viewer(sup: SupervisorDep) -> ViewerOut:
    viewer = _viewer(sup)
    return ViewerOut(url=viewer.url, **viewer.snapshot())


@router.put(
    "/viewer/replay",
    dependencies=MUTATION,
    responses={404: {"model": ErrorOut}, 409: {"model": ErrorOut, "description": "no 3D view"}},
)
async def put_replay(body: ReplayIn, sup: SupervisorDep) -> ViewerOut:
    """Show stored trial ``trial_id`` at time ``t`` (loaded once, then only moved)."""
    viewer = _viewer(sup)
    row = sup.trial(body.trial_id)
    if viewer.state.mode != "replay" or viewer.state.trial_id != body.trial_id:
        steps = await asyncio.to_thread(sup.store.steps, body.trial_id, limit=MAX_REPLAY_STEPS)
        viewer.load_replay(body.trial_id, steps, row.neuron_names, row.config.get("task", {}))
    await asyncio.to_thread(viewer.seek, body.t)
    return ViewerOut(url=viewer.url, **viewer.snapshot())
