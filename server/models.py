"""The API's typed request and response models (what /docs shows).

Requests are parsed strictly: no coercion between JSON types (``"seed": true``,
``"realtime": "no"`` and ``"mass_kg": "1"`` are refused); an integer is accepted where a
number is expected, and a JSON array where a position is.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Discriminator, Field, Tag

from controllers.grasp_modes import (
    CENTRING_GAIN_RANGE,
    CLOSE_TIME_RANGE_S,
    CLOSING_SPEED_RANGE_MM_S,
    DEFAULT_CENTRING_GAIN,
    DEFAULT_CLOSE_TIME_S,
    DEFAULT_CLOSING_SPEED_MM_S,
    DEFAULT_FIRST_GRIP_N,
    DEFAULT_GRIP_STEP_N,
    DEFAULT_INHIBIT_GAIN,
    DEFAULT_MAX_ATTEMPTS,
    DEFAULT_SQUEEZE_SPEED_MM_S,
    FIRST_GRIP_RANGE_N,
    GRIP_STEP_RANGE_N,
    INHIBIT_GAIN_RANGE,
    MAX_ATTEMPTS_RANGE,
    SQUEEZE_SPEED_RANGE_MM_S,
)

RigName = Literal["sim", "virtual", "hardware"]
GraspModeName = Literal["original", "force-inhibit", "force-cap", "regrasp"]
HarmForce = Annotated[float, Field(gt=0.0, le=1000.0, allow_inf_nan=False)]
TrialStatus = Literal["queued", "running", "succeeded", "failed", "aborted", "interrupted"]
Coordinate = Annotated[float, Field(ge=-10.0, le=10.0, allow_inf_nan=False, strict=True)]
Vec3 = tuple[Coordinate, Coordinate, Coordinate]
Length = Annotated[float, Field(gt=0.0, le=0.5, allow_inf_nan=False, strict=True)]

PAPER_OBJECT_POSITION = (0.0, 0.0, -0.315)
PAPER_TARGET_POSITION = (0.15, 0.15, -0.335)


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ObjectIn(Strict):
    """An object given by its parameters instead of a preset name (SI units)."""

    shape: Literal["box", "cylinder", "sphere"]
    size: tuple[Length, Length, Length] = Field(
        description="x, y, z extents in metres; cylinder (d, d, h), sphere (d, d, d)"
    )
    mass_kg: float = Field(gt=0.0, le=5.0, allow_inf_nan=False, strict=True)
    friction: float = Field(0.75, ge=0.0, le=2.0, allow_inf_nan=False, strict=True)
    crush_force_n: HarmForce | None = Field(
        None, strict=True, description="fragile: breaks above this, N"
    )
    yield_force_n: HarmForce | None = Field(
        None, strict=True, description="deformable: dents above this, N"
    )
    hardening_n_per_mm: HarmForce = Field(
        4.0, strict=True, description="deformable: N per mm of dent"
    )


def _mode_parameter(default: float, bounds: tuple[float, float], description: str) -> Any:
    """A grasp-mode parameter with the bounds ``controllers.grasp_modes`` enforces."""
    return Field(default, ge=bounds[0], le=bounds[1], allow_inf_nan=False, strict=True,
                 description=f"grasp mode {description}")  # fmt: skip


class TrialOptions(Strict):
    start_position: Vec3 | None = Field(
        None, description="grasper position at t = 0 (sim; default above and beside the object)"
    )
    pneumatics: bool = Field(
        True, strict=True, description="sim: pneumatic lag model of the muscle"
    )
    force_sensing: Literal["contact", "proxy"] | None = Field(
        None,
        description="sim: the jaw force the controller reads, the simulated contact force"
        " (default) or the hardware's pressure proxy; the other rigs always read the proxy",
    )
    max_duration_s: float = Field(
        120.0,
        gt=0.0,
        le=3600.0,
        strict=True,
        description="the trial fails if not done after this long",
    )
    inhibit_gain: float = _mode_parameter(
        DEFAULT_INHIBIT_GAIN, INHIBIT_GAIN_RANGE, "force-inhibit: gain of the force brake"
    )
    closing_speed_mm_s: float = _mode_parameter(
        DEFAULT_CLOSING_SPEED_MM_S, CLOSING_SPEED_RANGE_MM_S, "force-cap, regrasp: closing, mm/s"
    )
    squeeze_speed_mm_s: float = _mode_parameter(
        DEFAULT_SQUEEZE_SPEED_MM_S, SQUEEZE_SPEED_RANGE_MM_S, "regrasp: closing after the touch"
    )
    max_attempts: int = Field(
        DEFAULT_MAX_ATTEMPTS, ge=MAX_ATTEMPTS_RANGE[0], le=MAX_ATTEMPTS_RANGE[1], strict=True,
        description="grasp mode regrasp: attempts before a failure stands",
    )  # fmt: skip
    first_grip_n: float = _mode_parameter(
        DEFAULT_FIRST_GRIP_N, FIRST_GRIP_RANGE_N, "regrasp: grip threshold of attempt 1, N"
    )
    grip_step_n: float = _mode_parameter(
        DEFAULT_GRIP_STEP_N, GRIP_STEP_RANGE_N, "regrasp: threshold rise per attempt, N"
    )
    close_time_s: float = _mode_parameter(
        DEFAULT_CLOSE_TIME_S, CLOSE_TIME_RANGE_S, "regrasp: phase III time limit, s"
    )
    centring_gain_mm_n_s: float = _mode_parameter(
        DEFAULT_CENTRING_GAIN, CENTRING_GAIN_RANGE, "regrasp: centring, mm per N s (0: off)"
    )


def _object_kind(value: Any) -> str:
    return "preset" if isinstance(value, str) else "spec"


ObjectChoice = Annotated[
    Annotated[Annotated[str, Field(min_length=1, max_length=64)], Tag("preset")]
    | Annotated[ObjectIn, Tag("spec")],
    Discriminator(_object_kind),
]
UNION_TAGS = frozenset({"preset", "spec"})
"""Tags of the tagged unions above; error locations leave them out."""


class TrialRequest(Strict):
    rig: RigName = "sim"
    object: ObjectChoice = Field("cube", description="a preset name (see GET /rig) or a spec")
    object_position: Vec3 = Field(PAPER_OBJECT_POSITION, description="object centre, metres")
    target_position: Vec3 = Field(PAPER_TARGET_POSITION, description="target centre, metres")
    seed: int = Field(0, ge=0, le=2**31 - 1, strict=True)
    controller: str = Field(
        "grasper", max_length=200, description="controller version (grasper controllers list)"
    )
    grasp_mode: GraspModeName = Field("original", description="the SNS circuit that grasps")
    realtime: bool = Field(
        True, strict=True, description="sim only: false runs as fast as possible"
    )
    queue: bool = Field(
        False, strict=True, description="queue behind a running trial instead of 409"
    )
    options: TrialOptions = TrialOptions.model_validate({})


class PhaseSpanOut(BaseModel):
    phase: int = Field(description="1..9")
    roman: str | None = Field(None, description="I..IX (absent in logs of older versions)")
    name: str
    start_t: float
    end_t: float
    duration_s: float


class TrialSummary(BaseModel):
    success: bool
    steps: int
    duration_s: float
    final_phase: int | None
    final_object_position: list[float] | None = Field(
        None, description="where the object ended (rigs that know it: simulation)"
    )
    wall_time_s: float | None = Field(None, description="wall-clock duration of the run")
    crushed: bool = Field(False, description="a fragile object was crushed")
    deformation_mm: float = Field(0.0, description="deepest permanent dent of the object, mm")
    attempts: int = Field(1, description="grasp attempts made (regrasp mode)")
    phases: list[PhaseSpanOut]
    max_forces_n: list[float]
    max_total_force_n: float
    max_muscle_pressure_psig: float
    overruns: int = Field(description="paced steps that started more than 5 ms late")
    p50_period_error_ms: float | None = Field(None, description="paced runs: median lateness")
    p99_period_error_ms: float | None = None
    max_period_error_ms: float | None = None


class TrialOut(BaseModel):
    id: int
    rig: RigName
    status: TrialStatus
    reason: str | None
    created_at: str
    started_at: str | None
    finished_at: str | None
    config: dict[str, Any] = Field(description="the trial's full recorded configuration")
    summary: TrialSummary | None
    overruns: int
    steps: int | None = Field(None, description="logged steps (detail view only)")


class TrialPage(BaseModel):
    items: list[TrialOut]
    total: int
    limit: int
    offset: int


class StepOut(BaseModel):
    seq: int
    t: float
    phase: int
    x_g: float
    y_g: float
    z_g: float
    x_o: float
    y_o: float
    z_o: float
    x_t: float
    y_t: float
    z_t: float
    f1: float
    f2: float
    f3: float
    activities: list[float]
    x_c: float
    y_c: float
    z_c: float
    jaw_c: float
    sent_x: float
    sent_y: float
    sent_z: float
    sent_jaw: float
    p_muscle: float
    p_jaw1: float
    p_jaw2: float
    p_jaw3: float
    contraction_mm: float
    obj_x: float | None
    obj_y: float | None
    obj_z: float | None
    wall_time: float | None
    overrun: bool


class StepsOut(BaseModel):
    trial_id: int
    neuron_names: list[str] = Field(description="the order of every step's activities")
    steps: list[StepOut]
    next_after_seq: int | None = Field(None, description="pass as after_seq for the next page")


class RigEventOut(BaseModel):
    at: str
    kind: str
    trial_id: int | None
    detail: str | None


class RigOut(BaseModel):
    kind: RigName
    name: str
    connected: bool
    running_trial_id: int | None
    queued_trial_ids: list[int]
    control_period_s: float
    workspace_lower: tuple[float, float, float]
    workspace_upper: tuple[float, float, float]
    details: dict[str, str]
    last_error: str | None
    recent_events: list[RigEventOut] = Field(description="latest e-stops first")


class RigsOut(BaseModel):
    rigs: list[RigOut]
    presets: dict[str, dict[str, Any]] = Field(description="object presets by name")
    viewer_url: str | None = Field(None, description="the viser 3D view, when running")


class EstopOut(BaseModel):
    rigs: list[RigName] = Field(description="the rigs stopped")
    aborted_trial_ids: list[int]
    failures: dict[str, str] = Field(
        default_factory=dict, description="rig -> why it could not be made safe (empty: all safe)"
    )
    detail: str


class HealthOut(BaseModel):
    status: Literal["ok", "degraded"]
    version: str
    rigs: dict[str, bool] = Field(description="rig -> connected")
    step_writer_ok: bool = Field(description="the last commit of steps succeeded")
    log_problem: str | None = Field(None, description="why the trial log cannot be written")
    problems: list[str] = Field(
        default_factory=list, description="why the status is degraded (empty when ok)"
    )
    steps_logged: int = Field(description="steps committed since start-up")
    steps_lost: int = Field(0, description="steps dropped while the log could not be written")
    uptime_s: float
    auth_required: bool


class ErrorOut(BaseModel):
    error: str
    message: str
    detail: Any = None
