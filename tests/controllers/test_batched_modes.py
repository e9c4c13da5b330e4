"""Every grasp mode steps the same in ``BatchedGrasperController`` as in ``GrasperController``."""

from __future__ import annotations

import numpy as np
import pytest

from controllers import GrasperController
from controllers.batched import BatchedGrasperController
from controllers.grasp_modes import GraspMode
from controllers.scripted import run_pick_and_place

MODES = [GraspMode(), GraspMode("force-inhibit"), GraspMode("force-cap", closing_speed_mm_s=5),
         GraspMode("regrasp", closing_speed_mm_s=5, close_time_s=5)]  # fmt: skip


def _readings(mode: GraspMode) -> list[np.ndarray]:
    """The scripted cube task's readings, with the grip lost for 3 s during the lift (a
    slip, which sends ``regrasp`` back to phase I) and 50 s more of the last reading."""
    ctl = GrasperController.load(grasp_mode=mode)
    trace = run_pick_and_place(ctl, (-0.1, -0.1, -0.285), (0.0, 0.0, -0.315), (0.15, 0.15, -0.335))
    readings = [r.copy() for r in trace.readings]
    lift = trace.phases.index(4)
    for r in readings[lift + 5 : lift + 35]:
        r[9:] = 0.0
    return readings + [readings[-1]] * 500


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.name)
def test_batched_activities_match_step_for_step(mode: GraspMode) -> None:
    single = GrasperController.load(grasp_mode=mode)
    batched = BatchedGrasperController.load(2, grasp_mode=mode)
    assert batched.neuron_names == list(single.activities)
    single.reset()
    phases = set()
    for t, reading in enumerate(_readings(mode)):
        cmd = single.step(reading)
        out = batched.step(np.stack([reading, reading]))
        expected = np.array(list(single.activities.values()))
        for row in range(2):  # float32 against float64: steep neurons amplify the rounding
            error = np.abs(batched.activities[row] - expected)
            assert error.max() < 2e-3, (t, batched.neuron_names[int(np.argmax(error))])
            assert np.allclose(out[row], cmd, atol=1e-5)
        assert list(batched.phases) == [single.phase] * 2
        phases.add(single.phase)
    assert phases == set(range(1, 10)) or mode.name == "regrasp"
    if mode.name == "regrasp":
        assert single.attempts >= 2  # open loop: the replayed readings never re-grip
