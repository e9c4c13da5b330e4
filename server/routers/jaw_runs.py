"""``/calibrations/jaw/runs``: the simulated jaw indentation run (sim rig), followed live.

Start it, follow its readings (``GET`` or the WebSocket ``.../stream``: one
``{"type": "run", "run": state}`` message per reading), abort it. It runs as a job of the
sim rig's session, so it never overlaps a trial there, and e-stop ends it. When it
finishes its readings are stored as a jaw profile (``profile_id`` in the state).
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path, Request, WebSocket
from pydantic import BaseModel, Field

from server.calibration_runs import CalibrationRuns, abort_run, find_run, runs_of
from server.calibration_store import CalibrationStore
from server.deps import MUTATION, SupervisorDep
from server.errors import InvalidCalibration
from server.jaw_runs import JawRun
from server.models import ErrorOut
from server.routers.calibration_sweeps import stream_run
from sim.jaw_probe import PAPER_PRESSURES_PSIG, ProbePlan

router = APIRouter(tags=["calibrations"])
RunId = Annotated[int, Path(ge=1, le=2**31, description="run id")]
NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such run"}
}


class JawRunRequest(BaseModel):
    rig: str = Field("sim", description="only the sim rig has a simulated load tester")
    pressures_psig: list[Annotated[float, Field(ge=0.0, le=5.0)]] = Field(
        default_factory=lambda: list(PAPER_PRESSURES_PSIG), min_length=1, max_length=40
    )
    depth_mm: float = Field(5.0, gt=0.0, le=8.0)
    step_mm: float = Field(0.5, ge=0.1, le=5.0)
    noise_n: float = Field(0.0, ge=0.0, le=5.0, description="load-cell noise added (seeded)")
    seed: int = Field(0, ge=0, le=2**31)
    note: str = Field("", max_length=500)


def _run(request: Request, run_id: int) -> JawRun:
    return find_run(request.app.state, run_id, JawRun, "jaw indentation run")


@router.post("", status_code=201, dependencies=MUTATION, summary="Start a jaw indentation run")
def start(body: JawRunRequest, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    if body.rig != "sim":
        raise InvalidCalibration(
            f"the {body.rig} rig's jaws are measured on a load tester: fit its CSV with"
            " POST /calibrations/jaw"
        )
    session = sup.session("sim")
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
        lambda run_id: JawRun(run_id, "sim", plan, store, store.active_calibrations, body.note)
    )
    session.enqueue(CalibrationRuns.job_id(run.run_id), run)
    return run.state()


@router.get("/{run_id}", responses=NOT_FOUND, summary="A jaw run's state and readings")
def state(run_id: RunId, request: Request) -> dict[str, Any]:
    return _run(request, run_id).state()


@router.post("/{run_id}/abort", dependencies=MUTATION, responses=NOT_FOUND)
async def abort(run_id: RunId, request: Request, sup: SupervisorDep) -> dict[str, Any]:
    """End the run at its next reading; nothing is stored."""
    run = _run(request, run_id)
    await abort_run(sup.session(run.rig), run.run_id)
    return run.state()


@router.websocket("/{run_id}/stream")
async def stream(websocket: WebSocket, run_id: int) -> None:
    await stream_run(websocket, runs_of(websocket.app.state).get(run_id, JawRun))
