"""Experiments: start, list, inspect, page episodes, abort, resume, CSV, live progress, and
the options a new one can take.

An experiment runs in a process of its own (``experiments.background``), never on a rig's
thread or this event loop; one at a time per server. Reads are small SQLite queries on
the loop (as for trials); the CSV export streams from its own connection in the thread
pool. ``WS /experiments/{id}/progress`` sends ``{"type": "progress", "experiment": ...,
"rate_per_s": r, "eta_s": t}`` whenever the count of stored episodes changes, then
``{"type": "end", "experiment": ...}`` once it is no longer running.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Iterator
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from controllers.grasp_modes import GRASP_MODES
from controllers.versions import list_versions
from experiments import ExperimentConfig, ExperimentError, ExperimentStore
from experiments.background import BackgroundRuns
from experiments.errors import EngineUnavailable, ExperimentNotFound, InvalidExperiment
from experiments.export import csv_chunks
from experiments.grasp_settings import MODE_PARAMETERS
from experiments.runner import ENGINES
from experiments.store import FINAL_STATUSES
from server.auth import deny_websocket, websocket_access
from server.deps import MUTATION
from server.errors import (
    ExperimentBusy,
    ExperimentEngineUnavailable,
    ExperimentMissing,
    InvalidExperimentRequest,
)
from server.models import ErrorOut
from sim.rig import FORCE_SENSING

router = APIRouter(tags=["experiments"])
ExperimentId = Annotated[int, Path(ge=1, le=2**62, description="experiment id")]
Outcome = Literal["success", "failure", "error"]
RESPONSES: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such experiment"},
    409: {"model": ErrorOut, "description": "another experiment runs, or nothing to do"},
}
ABORT_WAIT_S = 15.0
POLL_S = 0.25


class ExperimentRequest(BaseModel):
    model_config = ConfigDict(extra="forbid")

    episodes: int = Field(ge=1, le=1_000_000, description="number of random episodes")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="seed of the episodes' tasks")
    ranges: dict[str, Any] = Field(
        default_factory=dict,
        description="mass_kg, friction, platform_z_m, pedestal_m: [low, high]; shapes: names",
    )
    pneumatics: bool = True
    max_time_s: float = Field(120.0, gt=0.0, le=3600.0, allow_inf_nan=False)
    grasp_mode: str | dict[str, Any] = Field(
        "original",
        description="a grasp mode name, or {name, inhibit_gain, closing_speed_mm_s, ...}",
    )
    force_sensing: str = Field(
        "contact", max_length=32, description="the jaw force the controller reads: contact, proxy"
    )
    controller: str | dict[str, Any] = Field(
        "grasper", description="controller version name or .npz path (or {name, sha256})"
    )
    crush_force_n: tuple[float, float] | None = Field(
        None, description="[low, high] N: every object fragile, its crush force drawn from it"
    )
    yield_force_n: float | None = Field(None, description="N: every object dents above it")
    engine: Literal["local", "ray"] = "local"
    workers: int = Field(1, ge=1, le=256, description="processes (local) or Ray CPUs")
    address: str | None = Field(None, max_length=256, description="Ray cluster HOST:PORT")


class ExperimentOut(BaseModel):
    id: int
    status: str
    reason: str | None
    created_at: str
    finished_at: str | None
    config: dict[str, Any]
    provenance: dict[str, Any]
    engine: str
    workers: int
    address: str | None
    episodes_done: int
    successes: int
    success_rate: float | None
    crushed: int
    crushed_rate: float | None
    retried: int
    failures: dict[str, int]


class ExperimentPage(BaseModel):
    items: list[ExperimentOut]
    total: int
    limit: int
    offset: int


class EpisodePage(BaseModel):
    experiment_id: int
    items: list[dict[str, Any]]
    total: int
    limit: int
    offset: int


def _runs(app: Any) -> BackgroundRuns:
    runs: BackgroundRuns | None = getattr(app.state, "experiment_runs", None)
    if runs is None:
        runs = BackgroundRuns(app.state.settings.db)
        app.state.experiment_runs = runs
    return runs


def _out(runs: BackgroundRuns, experiment_id: int) -> ExperimentOut:
    try:
        row = runs.store.get(experiment_id)
    except ExperimentNotFound as exc:
        raise ExperimentMissing(str(exc), experiment_id=experiment_id) from None
    return ExperimentOut(**row.to_dict(), failures=runs.store.failures(experiment_id))


def _mapped(exc: ExperimentError) -> Exception:
    if isinstance(exc, InvalidExperiment):
        return InvalidExperimentRequest(exc.field, exc.reason)
    if isinstance(exc, ExperimentNotFound):
        return ExperimentMissing(str(exc), experiment_id=exc.experiment_id)
    if isinstance(exc, EngineUnavailable):
        return ExperimentEngineUnavailable(str(exc))
    return ExperimentBusy(str(exc))


class ExperimentOptions(BaseModel):
    grasp_modes: list[str]
    mode_parameters: list[str]
    force_sensing: list[str]
    controllers: list[str]
    engines: list[str]


@router.get("/experiments/options")
async def experiment_options() -> ExperimentOptions:
    """What an experiment can be given: grasp modes and their parameters, force sensings,
    the controller versions installed here, engines (the dashboard's form reads this)."""
    versions = await asyncio.to_thread(list_versions)
    return ExperimentOptions(
        grasp_modes=list(GRASP_MODES),
        mode_parameters=list(MODE_PARAMETERS),
        force_sensing=list(FORCE_SENSING),
        controllers=[v.name for v in versions],
        engines=list(ENGINES),
    )


def _check_version_name(controller: Any) -> None:
    """Over HTTP a controller is a version installed here, never a path on the server."""
    name = controller.get("name") if isinstance(controller, dict) else controller
    if isinstance(name, str) and (name.endswith(".npz") or "/" in name or "\\" in name):
        raise InvalidExperimentRequest(
            "controller", f"must be a version name (GET /experiments/options), got {name!r}"
        )


@router.post("/experiments", status_code=201, dependencies=MUTATION, responses=RESPONSES)
async def create_experiment(body: ExperimentRequest, request: Request) -> ExperimentOut:
    """Start an experiment in the background (one at a time); its episodes are stored as
    they finish."""
    runs = _runs(request.app)
    spec = body.model_dump(exclude={"engine", "workers", "address"})
    _check_version_name(spec["controller"])
    try:
        config = ExperimentConfig.from_dict(spec)
        engine = runs.engine(body.engine, body.workers, body.address)
        await asyncio.to_thread(engine.preflight)
        experiment_id = runs.start(config, engine)
    except ExperimentError as exc:
        raise _mapped(exc) from None
    return _out(runs, experiment_id)


@router.get("/experiments")
async def list_experiments(
    request: Request,
    limit: Annotated[int, Query(ge=1, le=500)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**31)] = 0,
    grasp_mode: Annotated[str | None, Query(max_length=64)] = None,
) -> ExperimentPage:
    """Experiments, newest first (``grasp_mode``: only those in that mode)."""
    if grasp_mode is not None and grasp_mode not in GRASP_MODES:
        raise InvalidExperimentRequest(
            "grasp_mode", f"must be one of {', '.join(GRASP_MODES)}, got {grasp_mode!r}"
        )
    runs = _runs(request.app)
    runs.reap()
    rows, total = runs.store.list_experiments(limit=limit, offset=offset, grasp_mode=grasp_mode)
    items = [ExperimentOut(**r.to_dict(), failures=runs.store.failures(r.id)) for r in rows]
    return ExperimentPage(items=items, total=total, limit=limit, offset=offset)


@router.get("/experiments/{experiment_id}", responses=RESPONSES)
async def get_experiment(experiment_id: ExperimentId, request: Request) -> ExperimentOut:
    """Configuration, provenance, status, counts and failures by cause."""
    runs = _runs(request.app)
    runs.reap()
    return _out(runs, experiment_id)


@router.get("/experiments/{experiment_id}/episodes", responses=RESPONSES)
async def get_episodes(
    experiment_id: ExperimentId,
    request: Request,
    outcome: Outcome | None = None,
    crushed: bool | None = None,
    limit: Annotated[int, Query(ge=1, le=5000)] = 500,
    offset: Annotated[int, Query(ge=0, le=2**31)] = 0,
) -> EpisodePage:
    """Stored episodes by index (task, outcome, cause, sim time, peak forces, harm,
    attempts), paged; filtered by ``outcome`` and ``crushed`` if given."""
    runs = _runs(request.app)
    _out(runs, experiment_id)
    items, total = runs.store.episodes(
        experiment_id, outcome=outcome, crushed=crushed, limit=limit, offset=offset
    )
    return EpisodePage(
        experiment_id=experiment_id, items=items, total=total, limit=limit, offset=offset
    )


@router.get(
    "/experiments/{experiment_id}/episodes.csv",
    responses={**RESPONSES, 200: {"content": {"text/csv": {}}, "description": "every episode"}},
    response_class=StreamingResponse,
)
def export_episodes_csv(experiment_id: ExperimentId, request: Request) -> StreamingResponse:
    """Every stored episode as CSV, one row each (``task`` as JSON)."""
    store = ExperimentStore(request.app.state.settings.db)
    try:
        store.get(experiment_id)
    except ExperimentNotFound as exc:
        store.close()
        raise _mapped(exc) from None

    def chunks() -> Iterator[str]:
        try:
            yield from csv_chunks(store, experiment_id)
        finally:
            store.close()

    return StreamingResponse(
        chunks(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="experiment-{experiment_id}.csv"'},
    )


@router.post("/experiments/{experiment_id}/abort", dependencies=MUTATION, responses=RESPONSES)
async def abort_experiment(experiment_id: ExperimentId, request: Request) -> ExperimentOut:
    """Stop a running experiment (wherever it runs) and wait for it to end; what finished
    is kept. A stopped experiment is returned as it is."""
    runs = _runs(request.app)
    _out(runs, experiment_id)
    runs.abort(experiment_id)
    deadline = time.monotonic() + ABORT_WAIT_S
    while time.monotonic() < deadline:
        runs.reap()
        out = _out(runs, experiment_id)
        if out.status in FINAL_STATUSES:
            return out
        await asyncio.sleep(POLL_S)
    return _out(runs, experiment_id)


@router.post("/experiments/{experiment_id}/resume", dependencies=MUTATION, responses=RESPONSES)
async def resume_experiment(experiment_id: ExperimentId, request: Request) -> ExperimentOut:
    """Run, in the background, the episodes an aborted or interrupted experiment lacks."""
    runs = _runs(request.app)
    try:
        runs.resume(experiment_id)
    except ExperimentError as exc:
        raise _mapped(exc) from None
    return _out(runs, experiment_id)


@router.websocket("/experiments/{experiment_id}/progress")
async def experiment_progress(websocket: WebSocket, experiment_id: int) -> None:
    runs = _runs(websocket.app)
    refusal, subprotocol = websocket_access(websocket)
    if refusal is not None:
        await deny_websocket(websocket, *refusal)
        return
    try:
        first = _out(runs, experiment_id)
    except ExperimentMissing as exc:
        await deny_websocket(websocket, 404, exc.message)
        return
    await websocket.accept(subprotocol=subprotocol)
    t0, done0, sent = time.monotonic(), first.episodes_done, -1
    try:
        while True:
            runs.reap()
            out = _out(runs, experiment_id)
            if out.status in FINAL_STATUSES:
                await websocket.send_text(
                    json.dumps({"type": "end", "experiment": out.model_dump()})
                )
                await websocket.close(1000)
                return
            if out.episodes_done != sent:
                sent = out.episodes_done
                rate = (sent - done0) / max(time.monotonic() - t0, 1e-9)
                left = out.config["episodes"] - sent
                message = {
                    "type": "progress",
                    "experiment": out.model_dump(),
                    "rate_per_s": round(rate, 4),
                    "eta_s": round(left / rate, 1) if rate > 0 else None,
                }
                await websocket.send_text(json.dumps(message))
            await asyncio.sleep(POLL_S)
    except WebSocketDisconnect:
        return
