"""``SimRig`` specifics beyond the shared Rig contract."""

from __future__ import annotations

import math

import pytest

from devices.errors import NotConnected, SafetyLimitExceeded
from devices.rig import Command
from sim.errors import ObjectDoesNotFit
from sim.objects import PRESETS
from sim.rig import SimRig
from sim.task import TaskSpec


async def test_time_starts_after_jaw_preparation_and_reads_are_snapshots() -> None:
    rig = SimRig(TaskSpec(seed=2))
    try:
        assert rig.description.details["pneumatics"] == "lag"
        await rig.connect()
        first = await rig.read()
        assert first.t == 0.0
        assert await rig.read() is first
        assert first.object_position == pytest.approx((0.0, 0.0, -0.315), abs=2e-3)
        await rig.advance(0.1)
        assert (await rig.read()).t == pytest.approx(0.1)
    finally:
        await rig.close()


async def test_non_finite_commands_are_refused() -> None:
    rig = SimRig()
    try:
        await rig.connect()
        with pytest.raises(SafetyLimitExceeded, match="not finite"):
            await rig.send(Command(math.nan, 0.0, -0.3, 0.0))
    finally:
        await rig.close()
    with pytest.raises(NotConnected):
        await rig.send(Command(0.0, 0.0, -0.3, 0.0))


def test_an_invalid_task_fails_before_anything_is_built() -> None:
    wide = PRESETS["cube"].with_overrides(size=(0.07, 0.07, 0.03))
    with pytest.raises(ObjectDoesNotFit):
        SimRig(TaskSpec(object=wide))
