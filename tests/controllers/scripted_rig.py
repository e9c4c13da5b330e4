"""A scripted stand-in for a rig, open loop around the controller, for the tests.

The grasper follows the position commands with the gantry's speed limits, the closure
muscle follows Jaw_c with a first-order lag, and the jaw forces rise once the jaws have
closed on the object (grasper within 1 cm of it) and fall again when they open, the way a
rig would report them. The object position fed back is the fixed task parameter.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from controllers import GrasperController

MAX_SPEED = np.array([0.3, 0.3, 0.005])
"""Gantry speed limits (m/s), as the rig description's defaults."""
DT = 0.1
CONTACT_MM = 12.0
"""Radial contraction at which the jaws touch a 39 mm cube."""
FORCE_PER_MM = 4.0
"""Contact force rise per mm of contraction past contact (N/mm): 28 N when fully closed."""


@dataclass
class Trace:
    phases: list[int] = field(default_factory=list)
    grasper: list[np.ndarray] = field(default_factory=list)
    commands: list[np.ndarray] = field(default_factory=list)
    forces: list[float] = field(default_factory=list)


def run_pick_and_place(
    ctl: GrasperController,
    start: tuple[float, float, float],
    obj: tuple[float, float, float],
    target: tuple[float, float, float],
    max_steps: int = 3000,
) -> Trace:
    ctl.reset()
    g, o, t = np.array(start), np.array(obj), np.array(target)
    jaw, held = 0.0, False
    trace = Trace()
    for _ in range(max_steps):
        near = np.abs(g - o).max() < 0.01 or held
        force = FORCE_PER_MM * max(jaw - CONTACT_MM, 0.0) if near else 0.0
        held = force > 0.0
        cmd = ctl.step([*g, *o, *t, force, force, force])
        goal = np.array([cmd.x_c, cmd.y_c, cmd.z_c])
        g = g + np.clip(goal - g, -MAX_SPEED * DT, MAX_SPEED * DT)
        jaw += 0.5 * (cmd.jaw_c - jaw)
        trace.phases.append(ctl.phase)
        trace.grasper.append(g.copy())
        trace.commands.append(np.array([cmd.x_c, cmd.y_c, cmd.z_c, cmd.jaw_c]))
        trace.forces.append(force)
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
