"""``/calibrations/muscle/sweeps``: run a closure-muscle sweep on a rig, step by step.

A sweep is a job of the rig's session (it cannot overlap a trial; e-stop ends it). Start
it, follow its state (``GET`` or the WebSocket ``.../stream``, one JSON state message per
change), pause, resume, redo a step, enter the operator's readings, abort (vents the
muscle). When it finishes its readings are fitted and stored as a muscle profile, whose
id is in the state (``profile_id``); activating it is a separate, deliberate step.
"""

from __future__ import annotations

import asyncio
import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Path, Request, WebSocket, WebSocketDisconnect
from pydantic import BaseModel, Field, model_validator

from server.auth import deny_websocket, websocket_access
from server.calibration_jobs import MuscleSweep, SweepPlan
from server.calibration_run_state import SteppedRun
from server.calibration_runs import FINAL, CalibrationRuns, abort_run, find_run, runs_of
from server.calibration_store import CalibrationStore
from server.deps import MUTATION, SupervisorDep
from server.errors import InvalidCalibration
from server.models import ErrorOut

router = APIRouter(tags=["calibrations"])
SweepId = Annotated[int, Path(ge=1, le=2**31, description="sweep id")]
SIM_SETTLE_S = 2.0
RIG_SETTLE_S = 20.0
STREAM_POLL_S = 0.1
NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such sweep"}
}


class SweepRequest(BaseModel):
    rig: str = Field("sim", description="the rig to sweep on")
    start_psig: float = Field(0.0, ge=0.0, le=12.0)
    stop_psig: float = Field(12.0, gt=0.0, le=12.0, description="at most the regulator's limit")
    step_psig: float = Field(0.5, ge=0.05, le=5.0)
    settle_s: float | None = Field(
        None, ge=0.0, le=120.0, description="default: 20 s, 2 s on the sim rig"
    )
    readings: int = Field(3, ge=1, le=10, description="diameter readings per step")
    source: Literal["rig", "operator"] = Field(
        "rig", description="rig: the rig reports the diameter; operator: entered per step"
    )
    noise_mm: float = Field(0.3, ge=0.0, le=5.0, description="reading noise of rig readings")
    seed: int = Field(0, ge=0, le=2**31)
    operator_timeout_s: float = Field(1800.0, gt=0.0, le=7200.0)
    note: str = Field("", max_length=500)

    @model_validator(mode="after")
    def _ordered(self) -> SweepRequest:
        if self.stop_psig <= self.start_psig:
            raise ValueError("stop_psig must be above start_psig")
        return self


class Readings(BaseModel):
    diameters_mm: list[Annotated[float, Field(gt=0.0, lt=500.0)]] = Field(min_length=1)


class Redo(BaseModel):
    step: int = Field(ge=0)


def _sweep(request: Request, sweep_id: int) -> MuscleSweep:
    return find_run(request.app.state, sweep_id, MuscleSweep, "muscle sweep")


@router.post("", status_code=201, dependencies=MUTATION, summary="Start a muscle sweep")
def start(body: SweepRequest, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    session = sup.session(body.rig)
    if body.source == "rig" and session.kind == "hardware":
        raise InvalidCalibration(
            "the hardware rig measures no diameter: start the sweep with source 'operator'"
        )
    default_settle = RIG_SETTLE_S if session.description.realtime else SIM_SETTLE_S
    fields = body.model_dump(exclude={"rig", "settle_s"})
    plan = SweepPlan(settle_s=default_settle if body.settle_s is None else body.settle_s, **fields)
    store = CalibrationStore(request.app.state.settings.db)
    session.admit(queue=False)
    sweep = runs_of(request.app.state).add(
        lambda run_id: MuscleSweep(
            run_id, body.rig, plan, store=store, calibrations=store.active_calibrations
        )
    )
    session.enqueue(CalibrationRuns.job_id(sweep.run_id), sweep)
    return sweep.state()


@router.get("/{sweep_id}", responses=NOT_FOUND, summary="A sweep's state")
def state(sweep_id: SweepId, request: Request) -> dict[str, Any]:
    return _sweep(request, sweep_id).state()


def run_command(run: SteppedRun, action: str, *args: Any) -> dict[str, Any]:
    """Apply a command to a running sweep or jaw run: 422 naming why when it cannot."""
    if run.status in FINAL:
        raise InvalidCalibration(f"{run.kind} {run.run_id} is {run.status}")
    try:
        run.command(action, *args)
    except ValueError as exc:
        raise InvalidCalibration(str(exc)) from None
    state: dict[str, Any] = run.state()
    return state


def _command(request: Request, sweep_id: int, action: str, *args: Any) -> dict[str, Any]:
    return run_command(_sweep(request, sweep_id), action, *args)


@router.post("/{sweep_id}/readings", dependencies=MUTATION, responses=NOT_FOUND)
def readings(sweep_id: SweepId, body: Readings, request: Request) -> dict[str, Any]:
    """The operator's diameter readings (mm) of the current step."""
    return _command(request, sweep_id, "submit", body.diameters_mm)


@router.post("/{sweep_id}/pause", dependencies=MUTATION, responses=NOT_FOUND)
def pause(sweep_id: SweepId, request: Request) -> dict[str, Any]:
    """Hold the current step's pressure until resumed."""
    return _command(request, sweep_id, "pause")


@router.post("/{sweep_id}/resume", dependencies=MUTATION, responses=NOT_FOUND)
def resume(sweep_id: SweepId, request: Request) -> dict[str, Any]:
    return _command(request, sweep_id, "resume")


@router.post("/{sweep_id}/redo", dependencies=MUTATION, responses=NOT_FOUND)
def redo(sweep_id: SweepId, body: Redo, request: Request) -> dict[str, Any]:
    """Discard a step's readings and measure it again."""
    return _command(request, sweep_id, "redo", body.step)


@router.post("/{sweep_id}/abort", dependencies=MUTATION, responses=NOT_FOUND)
async def abort(sweep_id: SweepId, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    """End the sweep now and vent the muscle; nothing is stored."""
    sweep = _sweep(request, sweep_id)
    await abort_run(sup.session(sweep.rig), sweep.run_id)
    return sweep.state()


async def stream_run(websocket: WebSocket, run: SteppedRun | None) -> None:
    """One ``{"type": kind, kind: state}`` message per change of a run, until it ends."""
    refusal, subprotocol = websocket_access(websocket)
    if refusal is not None:
        await deny_websocket(websocket, *refusal)
        return
    if run is None:
        await deny_websocket(websocket, 404, "no such calibration run")
        return
    await websocket.accept(subprotocol=subprotocol)
    kind = run.kind
    sent = -1
    try:
        while True:
            current = run.state()
            if current["version"] != sent:
                await websocket.send_text(json.dumps({"type": kind, kind: current}))
                sent = current["version"]
            if current["status"] in FINAL:
                await websocket.close(1000)
                return
            await asyncio.sleep(STREAM_POLL_S)
    except WebSocketDisconnect:
        return


@router.websocket("/{sweep_id}/stream")
async def stream(websocket: WebSocket, sweep_id: int) -> None:
    """One ``{"type": "sweep", "sweep": state}`` message per change, until the sweep ends."""
    await stream_run(websocket, runs_of(websocket.app.state).get(sweep_id, MuscleSweep))
