"""A trial: from a validated request to its logged steps and recorded outcome.

``prepare_trial`` runs in the request (no rig touched): it resolves the object, builds and
validates the ``sim.task.TaskSpec`` against the rig's workspace and raises ``InvalidTrial``
naming the field. ``TrialJob.execute`` runs on the rig's loop, in the rig's process: it
loads the controller, acquires the rig, records the full configuration, and drives
``sim.episode.run_episode`` (the one step loop of the project) with the server's hooks:
``on_step`` sends the step to the server (``server.trial_sink`` logs it through the
batched writer, broadcasts it and updates the 3D view); ``pace`` is a ``DeadlinePacer``
for real-time runs; ``stop`` is the abort event. The trial config's ``rig.process_pid``
names the process that ran it. The rig's clock is restarted when the
trial has its rig (``Rig.start_clock``): a hardware rig connected long before still logs
the first step near t = 0, and the time limit counts from the trial's start.

When the user gives no start position (sim), the grasper starts at
``sim.task.default_start``, as in ``grasper sim``.
"""

from __future__ import annotations

import asyncio
import logging
import os
import time
from dataclasses import dataclass, field
from typing import Any, cast

from controllers.grasp_modes import ALL_PARAMETERS, GraspMode, mode_from_options
from devices.errors import DeviceError
from devices.hardware_rig import HardwareRig
from devices.rig import Rig, RigDescription, Workspace
from server.errors import InvalidTrial, LogUnavailable
from server.models import TrialRequest
from server.pacing import DeadlinePacer
from server.rig_jobs import JobContext, JobServices
from server.rig_providers import RigProvider
from server.steps import STEP_COLUMNS, StepRow
from server.summary import SummaryBuilder
from sim.episode import EpisodeController, EpisodeResult, StepRecord, run_episode
from sim.errors import InvalidPosition, TaskError
from sim.objects import PRESETS, ObjectSpec, preset
from sim.rig import ForceSensing, SimRig
from sim.task import TaskSpec, default_start

log = logging.getLogger(__name__)

POSITION_FIELDS = ("object_position", "target_position", "start_position")


def object_presets() -> dict[str, ObjectSpec]:
    return dict(PRESETS)


def _field_of(exc: TaskError) -> str:
    if not isinstance(exc, InvalidPosition):
        return "object"
    text = str(exc)
    found = [(text.find(f), f) for f in POSITION_FIELDS if f in text]
    name = min(found)[1] if found else "object_position"
    return f"options.{name}" if name == "start_position" else name


def build_task(request: TrialRequest, workspace: Workspace) -> TaskSpec:
    """The validated task of a request; ``InvalidTrial`` names the field at fault."""
    try:
        if isinstance(request.object, str):
            obj = preset(request.object)
        else:
            o = request.object
            obj = ObjectSpec(o.shape, o.size, o.mass_kg, o.friction, o.crush_force_n,
                             o.yield_force_n, o.hardening_n_per_mm)  # fmt: skip
        start = request.options.start_position or default_start(request.object_position, workspace)
        task = TaskSpec(
            object=obj,
            object_position=request.object_position,
            target_position=request.target_position,
            start_position=start,
            seed=request.seed,
            pneumatics=request.options.pneumatics,
        )
        task.validate(workspace=workspace)
    except TaskError as exc:
        raise InvalidTrial(_field_of(exc), str(exc)) from None
    return task


def prepare_trial(
    request: TrialRequest, description: RigDescription, software_version: str
) -> TrialJob:
    if request.rig != "sim" and not request.realtime:
        raise InvalidTrial("realtime", f"the {request.rig} rig always runs in real time")
    if request.rig != "sim" and request.options.force_sensing == "contact":
        raise InvalidTrial(
            "options.force_sensing", f"the {request.rig} rig reads the pressure proxy only"
        )
    from controllers import ControllerError, GrasperController

    task = build_task(request, description.workspace)
    try:
        GrasperController.load(request.controller)
    except ControllerError as exc:
        raise InvalidTrial("controller", str(exc)) from None
    paced = request.realtime or description.realtime
    config = {
        "request": request.model_dump(mode="json"),
        "task": task.to_dict(),
        "realtime": paced,
        "control_period_s": description.control_period_s,
        "max_duration_s": request.options.max_duration_s,
        "grasp_mode": mode_from_options(
            request.grasp_mode, **{k: getattr(request.options, k) for k in ALL_PARAMETERS}
        ).to_dict(),
        "software_version": software_version,
    }
    sensing = request.options.force_sensing or "contact"
    return TrialJob(task, config, paced, description.control_period_s, sensing)


@dataclass
class StepRecorder:
    """The ``on_step`` hook: one row per step to the server (its log, feed and 3D view)."""

    trial_id: int
    neuron_names: list[str]
    services: JobServices
    pacer: DeadlinePacer | None
    seq: int = -1
    summary: SummaryBuilder = field(default_factory=SummaryBuilder)
    wall0: float = field(default_factory=time.monotonic)

    def on_step(self, record: StepRecord) -> None:
        self.seq += 1
        acts = record.activities
        sent = record.sent
        obj = record.object_position or (None, None, None)
        row: StepRow = (
            self.seq,
            record.t,
            record.phase,
            *record.inputs,
            [acts[name] for name in self.neuron_names],
            *record.motor,
            sent.x,
            sent.y,
            sent.z,
            sent.radial_contraction_mm,
            record.muscle_pressure,
            *record.jaw_pressures,
            record.radial_contraction_mm,
            *obj,
            time.monotonic() - self.wall0,
            int(self.pacer.last_overrun) if self.pacer else 0,
        )
        assert len(row) == len(STEP_COLUMNS)
        if (failure := self.services.log_failure) is not None:  # not without its log
            raise LogUnavailable(f"the trial stopped: {failure}")
        self.services.step(self.trial_id, row)
        self.summary.add(record.t, record.phase, record.jaw_forces, record.muscle_pressure)


async def _yield_to_loop() -> None:
    """The unpaced sim never suspends by itself: let the rig loop run e-stop and shutdown."""
    await asyncio.sleep(0)


def calibration_profiles(rig: Rig) -> dict[str, str]:
    """Which calibrations turn the rig's readings into the logged forces and contraction.

    The simulation uses the jaw model (Eq. 7) and the muscle model (Eq. 9) it was built
    with; the hardware path uses the muscle calibration and the pressure force proxy.
    """
    if isinstance(rig, SimRig):
        return {"jaw": rig.scene.jaw.profile_id, "muscle": rig.scene.muscle_cal.profile_id}
    if isinstance(rig, HardwareRig):
        proxy = rig.settings.force_proxy
        return {
            "muscle": rig.settings.calibration.profile_id,
            "jaw_force": f"proxy {proxy.gain_n_per_psi:g} N/psi above"
            f" {proxy.threshold_psig:g} psi over the held pressure",
        }
    return {}


@dataclass
class TrialJob:
    task: TaskSpec
    config: dict[str, Any]
    paced: bool
    period_s: float
    force_sensing: ForceSensing = "contact"

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        from controllers import PHASE_NAMES, ControllerError, GrasperController

        svc, trial_id = ctx.services, ctx.job_id
        rig: Rig | None = None
        recorder: StepRecorder | None = None
        status: str = "failed"
        reason: str | None = "the trial did not start"
        result: EpisodeResult | None = None
        try:
            controller = GrasperController.load(
                self.config["request"]["controller"],
                grasp_mode=GraspMode(**self.config["grasp_mode"]),
            )
            rig = await provider.acquire(self.task, force_sensing=self.force_sensing)
            rig.start_clock()  # the trial's clock and time limit count from its own start
            names = list(controller.activities)
            config = {
                **self.config,
                "rig": {
                    "kind": rig.description.kind,
                    "name": rig.description.name,
                    "details": dict(rig.description.details),
                    "process_pid": os.getpid(),
                },
                "controller": {
                    "version": self.config["request"]["controller"],
                    "weights_sha256": controller.weights_sha256,
                    "command_neurons": [n for n in PHASE_NAMES if n in names],
                },
                "calibration_profiles": calibration_profiles(rig),
            }
            svc.record_run(trial_id, names, config)
            svc.open_feed(trial_id)
            svc.show_task(self.task.to_dict())
            pacer = DeadlinePacer(self.period_s, label=f"trial {trial_id}") if self.paced else None
            recorder = StepRecorder(trial_id, names, svc, pacer)
            result = await run_episode(
                rig,
                cast(EpisodeController, controller),  # structurally one; see the report
                self.task,
                dt=self.period_s,
                max_time_s=float(self.config["max_duration_s"]),
                on_step=recorder.on_step,
                pace=pacer.wait if pacer else _yield_to_loop,
                stop=ctx.abort_event,
                keep_steps=False,
            )
            requested = ctx.abort_outcome
            if requested is not None:
                status, reason = requested[0], f"{requested[1]} ({result.reason})"
            elif result.success:
                status, reason = "succeeded", None
            else:
                status, reason = "failed", result.reason
        except (DeviceError, ControllerError, TaskError, OSError, LogUnavailable) as exc:
            status, reason = "failed", f"{type(exc).__name__}: {exc}"
        except Exception as exc:
            log.exception("trial %d crashed", trial_id)
            status, reason = "failed", f"internal error: {type(exc).__name__}: {exc}"
        finally:
            if rig is not None:
                try:
                    await provider.release(rig, clean=status == "succeeded")
                except (DeviceError, OSError) as exc:
                    log.error("releasing rig %s after trial %d: %s", provider.kind, trial_id, exc)
            summary = None
            if recorder is not None:
                summary = recorder.summary.result(
                    success=status == "succeeded", pacer=recorder.pacer, episode=result
                )
            svc.finish(trial_id, status, reason, summary, summary["overruns"] if summary else 0)
