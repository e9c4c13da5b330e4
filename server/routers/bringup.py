"""``POST /rig/{kind}/bringup``: the rig panel's bring-up controls, one per request, and
``GET /rig/{kind}/reading``: the idle rig's position and pressures, read through its drivers.

Each runs as a job of the rig's session and the request waits (bounded) for it: a rig that
runs a trial or another job answers 409, a target or set-point outside a safety limit 422
naming the limit (nothing was sent), and the sim rig 409 (it has no devices). A reading
changes nothing on the rig, so it needs no token, like every GET.
"""

from __future__ import annotations

import asyncio
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Body
from pydantic import BaseModel, Field

from server.bringup import BringupJob, Control, next_job_id
from server.deps import MUTATION, SupervisorDep
from server.errors import BringupFailed, RigUnavailable
from server.models import ErrorOut, RigName
from server.supervisor import Supervisor

router = APIRouter(tags=["rig"])
WAIT_S = 90.0
"""The first control builds the virtual rig (connect, home, prepare the jaws); Z: 5 mm/s."""
FREE_POLLS, FREE_POLL_S = 100, 0.01
PortName = Literal["muscle", "jaw1", "jaw2", "jaw3"]
ALL_PORTS: tuple[PortName, ...] = ("muscle", "jaw1", "jaw2", "jaw3")
Mm = Annotated[float, Field(allow_inf_nan=False, description="mm")]


class Home(BaseModel):
    action: Literal["home"]


class Jog(BaseModel):
    action: Literal["jog"]
    axis: Literal["x", "y", "z"]
    step_mm: Mm = Field(description="signed step along the Marlin axis")


class GoTo(BaseModel):
    action: Literal["goto"]
    x_mm: Mm
    y_mm: Mm
    z_mm: Mm


class SetPressure(BaseModel):
    action: Literal["pressure"]
    port: PortName
    psig: float = Field(ge=0.0, allow_inf_nan=False, description="set-point; limits: driver")


class Vent(BaseModel):
    action: Literal["vent"]
    ports: list[PortName] = Field(default_factory=lambda: list(ALL_PORTS), min_length=1)


class PrepareJaws(BaseModel):
    action: Literal["prepare_jaws"]


BringupRequest = Annotated[
    Home | Jog | GoTo | SetPressure | Vent | PrepareJaws, Field(discriminator="action")
]


class BringupOut(BaseModel):
    rig: RigName
    action: str
    sent: list[str] = Field(description="what went to the gantry and the regulator, in order")
    position_mm: list[float] = Field(description="gantry position afterwards (Marlin mm)")
    position_m: list[float] = Field(description="the same in the controller frame (m)")
    pressures_psig: dict[str, float] = Field(description="muscle, jaw1..3 read afterwards")


def _control(body: Any) -> Control:
    if isinstance(body, Jog):
        step = {"x": (body.step_mm, 0.0, 0.0), "y": (0.0, body.step_mm, 0.0)}
        return Control("jog", xyz_mm=step.get(body.axis, (0.0, 0.0, body.step_mm)))
    if isinstance(body, GoTo):
        return Control("goto", xyz_mm=(body.x_mm, body.y_mm, body.z_mm))
    if isinstance(body, SetPressure):
        return Control("pressure", ports=(body.port,), psig=body.psig)
    if isinstance(body, Vent):
        return Control("vent", ports=tuple(body.ports))
    return Control(body.action)


@router.post(
    "/rig/{kind}/bringup",
    dependencies=MUTATION,
    responses={
        409: {"model": ErrorOut, "description": "rig busy, sim rig, or the control failed"},
        422: {"model": ErrorOut, "description": "outside a safety limit: nothing was sent"},
    },
)
async def bringup(
    kind: RigName, body: Annotated[BringupRequest, Body()], sup: SupervisorDep
) -> BringupOut:
    """Run one bring-up control on the virtual or hardware rig and report what it did."""
    return await _run(sup, kind, _control(body))


@router.get(
    "/rig/{kind}/reading",
    responses={
        409: {"model": ErrorOut, "description": "rig busy (a trial's steps carry its readings),"
              " sim rig, or not connected"},
    },
)  # fmt: skip
async def reading(kind: RigName, sup: SupervisorDep) -> BringupOut:
    """The idle rig's gantry position and four pressures, read now (``sent`` is empty)."""
    return await _run(sup, kind, Control("read"))


async def _run(sup: Supervisor, kind: str, control: Control) -> BringupOut:
    session = sup.session(kind)
    if session.kind == "sim":
        raise RigUnavailable("bring-up controls need the virtual or hardware rig")
    session.admit(queue=False)
    job, job_id = BringupJob(control), next_job_id()
    session.enqueue(job_id, job)
    result = asyncio.wrap_future(job.result)
    done, _ = await asyncio.wait({result}, timeout=WAIT_S)
    if not done:
        session.abort(job_id, f"the control did not finish in {WAIT_S:g} s")
        raise BringupFailed(f"the control did not finish in {WAIT_S:g} s; it was aborted")
    out = BringupOut.model_validate(result.result())
    for _ in range(FREE_POLLS):  # the session frees the rig just after the job's end
        if session.state()[0] != job_id:
            break
        await asyncio.sleep(FREE_POLL_S)
    return out
