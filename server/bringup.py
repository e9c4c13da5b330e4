"""Bring-up controls (home, jog, go to, set a pressure, vent, prepare the jaws) and the idle
rig's reading (``read``: position and pressures, nothing sent but queries) as rig jobs.

Each control is one short job of the rig's session, so it cannot overlap a trial or a
calibration run and e-stop ends it. It drives the gantry and the regulator through their
drivers, whose limits refuse an out-of-range target or set-point before anything is sent
(``SafetyLimitExceeded``); targets are also held to the rig's workspace, as a trial's are.
The answer lists what was actually sent and the position and pressures read afterwards.

The virtual rig's bring-up rig (its board homes to the default task's start) is kept open
between controls, so jogs accumulate, until a trial takes the rig, a fault or an e-stop
ends it, or it idles (``server.rig_providers.BRINGUP_IDLE_S``); the hardware rig is the
persistent one. A control that changed the pneumatics leaves the hardware rig to be
reconnected (vent, home, prepare the jaws) before the next trial, so a trial never starts
from a bring-up's pressures. A read never connects or homes the hardware rig: it reads
the open drivers, or is refused when they are not connected.
"""

from __future__ import annotations

import contextlib
import itertools
from dataclasses import dataclass
from typing import Any, Literal

from devices.errors import DeviceError, SafetyLimitExceeded
from devices.hardware_rig import HardwareRig
from devices.regulator.driver import Pressures, SentFrame
from devices.regulator.protocol import Port
from devices.rig import Rig
from server.errors import BringupFailed, BringupRefused, ServerError
from server.rig_jobs import BRINGUP_JOB_IDS_BELOW, JobContext, ResultJob
from server.rig_providers import RigProvider, VirtualProvider
from sim.task import TaskSpec

Vec3 = tuple[float, float, float]
Action = Literal["home", "jog", "goto", "pressure", "vent", "prepare_jaws", "read"]
PORTS = {"muscle": Port.MUSCLE, "jaw1": Port.JAW1, "jaw2": Port.JAW2, "jaw3": Port.JAW3}
MOTION: tuple[Action, ...] = ("home", "jog", "goto", "read")
"""Actions that leave the pneumatics as they were (``read`` changes nothing)."""
_ids = itertools.count(1)


def next_job_id() -> int:
    """A session job id below every calibration run's (those are -1 .. -2**31)."""
    return BRINGUP_JOB_IDS_BELOW - next(_ids)


@dataclass(frozen=True, slots=True)
class Control:
    action: Action
    xyz_mm: Vec3 = (0.0, 0.0, 0.0)
    """jog: the step per axis; goto: the target (Marlin mm)."""
    ports: tuple[str, ...] = tuple(PORTS)
    """pressure: the one port; vent: the ports to open."""
    psig: float = 0.0


class BringupJob(ResultJob):
    """One control on one rig; ``result`` gets the outcome dict or a ``ServerError``."""

    def __init__(self, control: Control) -> None:
        super().__init__()
        self.control = control

    async def execute(self, provider: RigProvider, ctx: JobContext) -> None:
        """Run the control; the result is set once the rig is released (the job's end)."""
        rig = None
        clean = True
        keep = False  # it ended well or was refused: the virtual rig stays open
        outcome: dict[str, Any] | ServerError
        try:
            _check(ctx)
            acquired = await _acquire(provider, self.control.action)
            if not isinstance(acquired, HardwareRig):
                await provider.release(acquired, clean=True)
                raise BringupFailed("bring-up controls need the virtual or hardware rig")
            rig = acquired
            clean = self.control.action in MOTION
            _check(ctx)
            sent = await self._apply(rig)
            _check(ctx)
            outcome = await _outcome(rig, provider.kind, self.control, sent)
            _check(ctx)  # an e-stop during the move: the control ended, not finished
            keep = True
        except ServerError as exc:  # not a serial rig, or ended by e-stop / abort
            clean = False
            outcome = exc
        except SafetyLimitExceeded as exc:
            clean = keep = True  # refused before sending: the rig is as it was
            outcome = BringupRefused(str(exc), action=self.control.action)
        except (DeviceError, OSError) as exc:
            clean = False
            if rig is not None:
                with contextlib.suppress(DeviceError):
                    await rig.stop()
            failure = f"{type(exc).__name__}: {exc}; the rig was made safe"
            outcome = BringupFailed(failure, action=self.control.action)
        finally:
            if rig is not None:
                await self._let_go(provider, rig, clean=clean, keep=keep)
        if isinstance(outcome, ServerError):
            self.result.set_exception(outcome)
        else:
            self.result.set_result(outcome)

    async def _let_go(
        self, provider: RigProvider, rig: HardwareRig, *, clean: bool, keep: bool
    ) -> None:
        """Keep the virtual rig open (or drop it after a fault); release the hardware rig."""
        if isinstance(provider, VirtualProvider):
            if keep:
                provider.keep()
            else:
                await provider.release(rig, clean=False)  # the next control builds a new one
        elif self.control.action != "read" or not keep:
            await provider.release(rig, clean=clean)

    async def _apply(self, rig: HardwareRig) -> list[str]:
        c, gantry, regulator = self.control, rig.gantry, rig.regulator
        if c.action == "read":
            return []
        if c.action == "home":
            return [await gantry.home()]
        if c.action in ("jog", "goto"):
            start = await gantry.settled_position() if c.action == "jog" else (0.0, 0.0, 0.0)
            target = (start[0] + c.xyz_mm[0], start[1] + c.xyz_mm[1], start[2] + c.xyz_mm[2])
            _check_workspace(rig, target)
            return [(await gantry.move(*target)).command]
        if c.action == "pressure":
            return [_frame(await regulator.set_pressure(PORTS[c.ports[0]], c.psig))]
        if c.action == "vent":
            return [_frame(await regulator.vent([PORTS[p] for p in c.ports]))]
        s = rig.settings
        held = await regulator.prepare_jaws(
            s.jaw_target_psig, tolerance_psig=s.jaw_tolerance_psig, timeout_s=s.jaw_timeout_s
        )
        jaws = ", ".join(f"{p:.3f}" for p in held.jaws)
        return [f"jaws inflated to {s.jaw_target_psig:g} psig and held (psig: {jaws})"]


async def _acquire(provider: RigProvider, action: Action) -> Rig:
    """The rig a control runs on: the virtual rig's kept one, or the provider's rig."""
    if isinstance(provider, VirtualProvider):
        return await provider.bringup_rig()
    if action != "read":
        return await provider.acquire(TaskSpec())
    rig = provider.current  # the hardware rig as it is: a read never reconnects or homes
    if not isinstance(rig, HardwareRig) or not rig.connected:
        raise BringupFailed(f"rig {provider.kind!r} is not connected: nothing to read")
    return rig


def _check(ctx: JobContext) -> None:
    if ctx.abort_event.is_set():
        outcome = ctx.abort_outcome
        raise BringupFailed(f"the control was ended: {outcome[1] if outcome else 'aborted'}")


def _check_workspace(rig: HardwareRig, target_mm: Vec3) -> None:
    """The controller-frame workspace a trial is clipped to; a bring-up target must be in it."""
    workspace = rig.settings.workspace
    target_m = rig.settings.frame.to_m(target_mm)
    if not workspace.contains(target_m):
        lower, upper = (rig.settings.frame.to_mm(b) for b in (workspace.lower, workspace.upper))
        raise SafetyLimitExceeded(
            f"target {tuple(round(v, 3) for v in target_mm)} mm is outside the rig's workspace"
            f" {tuple(round(v, 3) for v in lower)}..{tuple(round(v, 3) for v in upper)} mm;"
            " nothing was sent"
        )


def _frame(sent: SentFrame) -> str:
    setpoints = ", ".join(
        f"{name} {psi:.3f} psig"
        for name, port in PORTS.items()
        if (psi := sent.setpoint(port)) is not None
    )
    return f"regulator frame {sent.frame.hex(' ')}" + (
        f" (set-points: {setpoints})" if setpoints else ""
    )


def _pressures(p: Pressures) -> dict[str, float]:
    return {name: round(p.of(port), 4) for name, port in PORTS.items()}


async def _outcome(
    rig: HardwareRig, kind: str, control: Control, sent: list[str]
) -> dict[str, Any]:
    position_mm = await rig.gantry.settled_position()
    pressures = await rig.regulator.read()
    position_m = rig.settings.frame.to_m(position_mm)
    return {
        "rig": kind,
        "action": control.action,
        "sent": sent,
        "position_mm": [round(v, 3) for v in position_mm],
        "position_m": [round(v, 6) for v in position_m],
        "pressures_psig": _pressures(pressures),
    }
