"""``/calibrations/jaw/runs``: the jaw indentation run on a rig, point by point, followed live.

On the sim rig the simulated load tester measures each point; on the virtual and hardware
rigs the regulator holds the jaws at each pressure while the operator enters the load
tester's force readings (``.../readings``). Start it, follow it (``GET`` or the WebSocket
``.../stream``: one ``{"type": "run", "run": state}`` message per change), pause, resume,
redo a point or a pressure, abort. It runs as a job of the rig's session, so it never
overlaps a trial, and e-stop ends it. When it finishes its readings are fitted and
stored as a jaw profile (``profile_id`` in the state), not activated.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path, Request, WebSocket
from pydantic import BaseModel, Field, model_validator

from server.calibration_runs import CalibrationRuns, abort_run, find_run, runs_of
from server.calibration_store import CalibrationStore
from server.deps import MUTATION, SupervisorDep
from server.jaw_runs import JawRun
from server.models import ErrorOut
from server.routers.calibration_sweeps import run_command, stream_run
from sim.jaw_probe import PAPER_PRESSURES_PSIG, ProbePlan

router = APIRouter(tags=["calibrations"])
RunId = Annotated[int, Path(ge=1, le=2**31, description="run id")]
NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such run"}
}


class JawRunRequest(BaseModel):
    rig: str = Field("sim", description="sim: the simulated load tester; else the operator's")
    pressures_psig: list[Annotated[float, Field(ge=0.0, le=5.0)]] = Field(
        default_factory=lambda: list(PAPER_PRESSURES_PSIG), min_length=1, max_length=40
    )
    depth_mm: float = Field(5.0, gt=0.0, le=8.0)
    step_mm: float = Field(0.5, ge=0.1, le=5.0)
    repeats: int = Field(1, ge=1, le=10, description="operator: force readings per point")
    settle_s: float = Field(2.0, ge=0.0, le=120.0, description="operator: settling per pressure")
    noise_n: float = Field(0.0, ge=0.0, le=5.0, description="sim: load-cell noise (seeded)")
    seed: int = Field(0, ge=0, le=2**31)
    operator_timeout_s: float = Field(
        1800.0, gt=0.0, le=7200.0, description="no readings (or a pause) this long end the run"
    )
    note: str = Field("", max_length=500)

    @model_validator(mode="after")
    def _one_step_at_least(self) -> JawRunRequest:
        if self.step_mm > self.depth_mm:
            raise ValueError("step_mm must not exceed depth_mm")
        return self


class Forces(BaseModel):
    forces_n: list[Annotated[float, Field(ge=0.0, lt=1000.0)]] = Field(min_length=1)


class Redo(BaseModel):
    point: int | None = Field(None, ge=0, description="a point's index, or")
    pressure_psig: float | None = Field(None, ge=0.0, description="every point of a pressure")

    @model_validator(mode="after")
    def _one_of(self) -> Redo:
        if (self.point is None) == (self.pressure_psig is None):
            raise ValueError("give either point or pressure_psig")
        return self


def _run(request: Request, run_id: int) -> JawRun:
    return find_run(request.app.state, run_id, JawRun, "jaw indentation run")


@router.post("", status_code=201, dependencies=MUTATION, summary="Start a jaw indentation run")
def start(body: JawRunRequest, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    session = sup.session(body.rig)
    plan = ProbePlan(
        pressures_psig=tuple(sorted(set(body.pressures_psig))),
        depth_mm=body.depth_mm,
        step_mm=body.step_mm,
        noise_n=body.noise_n,
        seed=body.seed,
    )
    store = CalibrationStore(request.app.state.settings.db)
    session.admit(queue=False)
    run = runs_of(request.app.state).add(
        lambda run_id: JawRun(
            run_id,
            body.rig,
            plan,
            "probe" if session.kind == "sim" else "operator",
            body.settle_s,
            store=store,
            calibrations=store.active_calibrations,
            note=body.note,
            repeats=body.repeats,
            timeout_s=body.operator_timeout_s,
        )
    )
    session.enqueue(CalibrationRuns.job_id(run.run_id), run)
    return run.state()


@router.get("/{run_id}", responses=NOT_FOUND, summary="A jaw run's state and readings")
def state(run_id: RunId, request: Request) -> dict[str, Any]:
    return _run(request, run_id).state()


@router.post("/{run_id}/readings", dependencies=MUTATION, responses=NOT_FOUND)
def readings(run_id: RunId, body: Forces, request: Request) -> dict[str, Any]:
    """The operator's force reading(s) (N) at the current point."""
    return run_command(_run(request, run_id), "submit", body.forces_n)


@router.post("/{run_id}/pause", dependencies=MUTATION, responses=NOT_FOUND)
def pause(run_id: RunId, request: Request) -> dict[str, Any]:
    """Hold after the current point (the jaws stay at its pressure) until resumed."""
    return run_command(_run(request, run_id), "pause")


@router.post("/{run_id}/resume", dependencies=MUTATION, responses=NOT_FOUND)
def resume(run_id: RunId, request: Request) -> dict[str, Any]:
    return run_command(_run(request, run_id), "resume")


@router.post("/{run_id}/redo", dependencies=MUTATION, responses=NOT_FOUND)
def redo(run_id: RunId, body: Redo, request: Request) -> dict[str, Any]:
    """Discard a point's readings (or a whole pressure's) and measure them again."""
    run = _run(request, run_id)
    if body.point is not None:
        return run_command(run, "redo", body.point)
    return run_command(run, "redo_pressure", body.pressure_psig)


@router.post("/{run_id}/abort", dependencies=MUTATION, responses=NOT_FOUND)
async def abort(run_id: RunId, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    """End the run now (the rig stops: muscle vented, jaws held); nothing is stored."""
    run = _run(request, run_id)
    await abort_run(sup.session(run.rig), run.run_id)
    return run.state()


@router.websocket("/{run_id}/stream")
async def stream(websocket: WebSocket, run_id: int) -> None:
    """One ``{"type": "run", "run": state}`` message per change, until the run ends."""
    await stream_run(websocket, runs_of(websocket.app.state).get(run_id, JawRun))
