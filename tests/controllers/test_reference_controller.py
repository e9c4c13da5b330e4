"""The feed-forward baseline computes the specification: it runs the pick-and-place in the
same phase order as the SNS and commands the specified targets without a lag."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import GrasperController, ObservationError
from controllers.reference_controller import ReferenceController
from controllers.scripted import phase_order, run_pick_and_place

TASK = ((0.1, -0.2, -0.05), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))


def test_the_baseline_runs_every_phase_in_order_like_the_sns() -> None:
    ref = run_pick_and_place(ReferenceController(), *TASK)
    sns = run_pick_and_place(GrasperController.load(), *TASK)
    assert phase_order(ref.phases) == phase_order(sns.phases) == list(range(1, 10))


def test_the_baseline_commands_the_target_at_once() -> None:
    ctl = ReferenceController()
    start, obj = np.array(TASK[0]), np.array(TASK[1])
    cmd = ctl.step([*start, *obj, *TASK[2], 0.0, 0.0, 0.0])
    # Phase I: the object's hover point, no first-order lag from the grasper's position.
    assert ctl.phase == 1
    assert np.allclose(cmd[:3], obj + np.array([0.0, 0.0, 0.03]), atol=1e-12)
    assert cmd.jaw_c == 0.0
    with pytest.raises(ObservationError):
        ctl.step([float("nan")] * 12)
