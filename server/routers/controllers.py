"""``GET /controller/versions``: what a trial can run, for the dashboard's start form.

The controller versions are ``grasper controllers list``'s (shipped first, the default
leading, then the user's trained ones); the grasp modes are those ``POST /trials`` accepts,
each with the parameters it uses and their bounds as the request model enforces them.
"""

from __future__ import annotations

from typing import Any, get_args

from fastapi import APIRouter
from pydantic import BaseModel, Field

from controllers.grasp_modes import GraspMode
from controllers.versions import list_versions
from server.models import GraspModeName, TrialOptions

router = APIRouter(tags=["controller"])


class VersionOut(BaseModel):
    name: str = Field(description="the value of POST /trials' controller")
    shipped: bool
    default: bool
    origin: str
    sha256: str | None
    specification_passed: bool | None
    created_utc: str | None


class ModeParameterOut(BaseModel):
    name: str = Field(description="the field of POST /trials' options")
    description: str
    default: float
    minimum: float
    maximum: float


class GraspModeOut(BaseModel):
    name: str = Field(description="the value of POST /trials' grasp_mode")
    parameters: list[ModeParameterOut] = Field(description="the options this mode uses")


class ControllerVersionsOut(BaseModel):
    versions: list[VersionOut]
    grasp_modes: list[GraspModeOut]


def _parameter(name: str, schema: dict[str, Any]) -> ModeParameterOut:
    field = schema[name]
    return ModeParameterOut(
        name=name,
        description=field["description"],
        default=field["default"],
        minimum=field["minimum"],
        maximum=field["maximum"],
    )


@router.get("/controller/versions")
def get_controller_versions() -> ControllerVersionsOut:
    """Every controller version and every grasp mode with its parameters' bounds."""
    schema = TrialOptions.model_json_schema()["properties"]
    modes = [
        GraspModeOut(
            name=mode,
            parameters=[_parameter(p, schema) for p in GraspMode(mode).to_dict() if p != "name"],
        )
        for mode in get_args(GraspModeName)
    ]
    versions = [VersionOut.model_validate(v.summary()) for v in list_versions()]
    return ControllerVersionsOut(versions=versions, grasp_modes=modes)
