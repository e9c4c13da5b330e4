"""A kinematic stand-in rig that drives a controller through a pick-and-place, open loop.

It lives in the package, not in the tests, because three callers need the same driver:
the tests (phase order, safety envelope, the lift-box boundary case), the benchmark
(``bench/controller.py`` times the controller on the observation stream it records) and
anyone checking freshly trained weights without PyBullet. It is no physics model: the
grasper follows the position commands at the gantry's speed limits (so z moves exactly
0.5 mm per control step, as on the CR-10 S5), the closure muscle follows Jaw_c with a
first-order lag, and the jaw forces rise once the jaws have closed on the object (grasper
within 1 cm of it) and fall when they open. The object position reported is the fixed task
parameter, as on the rigs. ``reading_offset`` adds a constant error to the reported
grasper position (a miscalibrated readout); with it the grasper can be made to arrive at
any chosen distance from a threshold.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from controllers.grasper import MotorCommand

MAX_SPEED = np.array([0.3, 0.3, 0.005])
"""Gantry speed limits (m/s), as the rig description's defaults."""
DT = 0.1
CONTACT_MM = 12.0
"""Radial contraction at which the jaws touch a 39 mm cube."""
FORCE_PER_MM = 4.0
"""Contact force rise per mm of contraction past contact (N/mm): 28 N when fully closed."""


class SteppedController(Protocol):
    """What the stand-in rig drives: ``GrasperController`` or ``ReferenceController``."""

    def reset(self) -> None: ...

    def step(self, observation: NDArray[np.float64]) -> MotorCommand: ...

    @property
    def phase(self) -> int: ...

    @property
    def activities(self) -> dict[str, float]: ...


@dataclass
class Trace:
    """Per control step: the phase, the reported readings, the commands, the activities."""

    phases: list[int] = field(default_factory=list)
    readings: list[NDArray[np.float64]] = field(default_factory=list)
    commands: list[NDArray[np.float64]] = field(default_factory=list)
    activities: list[dict[str, float]] = field(default_factory=list)

    @property
    def grasper(self) -> NDArray[np.float64]:
        """Reported grasper positions (T, 3)."""
        return np.array([r[:3] for r in self.readings])

    @property
    def forces(self) -> list[float]:
        return [float(r[9]) for r in self.readings]


def run_pick_and_place(
    ctl: SteppedController,
    start: Sequence[float],
    obj: Sequence[float],
    target: Sequence[float],
    max_steps: int = 3000,
    reading_offset: Sequence[float] = (0.0, 0.0, 0.0),
    keep_activities: bool = False,
) -> Trace:
    """Reset ``ctl`` and run it until phase IX (done) or ``max_steps``."""
    ctl.reset()
    g, o, t = (np.array(v, dtype=np.float64) for v in (start, obj, target))
    offset = np.array(reading_offset, dtype=np.float64)
    jaw, held = 0.0, False
    trace = Trace()
    for _ in range(max_steps):
        near = np.abs(g - o).max() < 0.01 or held
        force = FORCE_PER_MM * max(jaw - CONTACT_MM, 0.0) if near else 0.0
        held = force > 0.0
        readings = np.concatenate([g + offset, o, t, [force, force, force]])
        cmd = ctl.step(readings)
        goal = np.array([cmd.x_c, cmd.y_c, cmd.z_c])
        g = g + np.clip(goal - g, -MAX_SPEED * DT, MAX_SPEED * DT)
        jaw += 0.5 * (cmd.jaw_c - jaw)
        trace.phases.append(ctl.phase)
        trace.readings.append(readings)
        trace.commands.append(np.array(cmd))
        if keep_activities:
            trace.activities.append(ctl.activities)
        if ctl.phase == 9:
            break
    return trace


def phase_order(phases: list[int]) -> list[int]:
    """The distinct phases in the order they appeared."""
    order: list[int] = []
    for p in phases:
        if not order or order[-1] != p:
            order.append(p)
    return order
