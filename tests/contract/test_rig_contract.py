"""The ``devices.rig.Rig`` contract, checked against every rig in ``conftest.RIG_CASES``."""

from __future__ import annotations

import asyncio
import math

import pytest

from devices.errors import NotConnected
from devices.rig import MAX_RADIAL_CONTRACTION_MM, Command, Observation, Rig

from .conftest import RigCase


async def _advance(rig: Rig, dt: float) -> None:
    """Let ``dt`` of rig time pass: real-time rigs return from advance at once."""
    await rig.advance(dt)
    if rig.description.realtime:
        await asyncio.sleep(dt)


def _finite(*values: float) -> bool:
    return all(isinstance(v, float) and math.isfinite(v) for v in values)


async def test_description_works_before_connect(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        assert isinstance(rig, Rig)
        assert not rig.connected
        d = rig.description
        assert d.kind in ("sim", "virtual", "hardware")
        assert d.name
        assert all(lo < hi for lo, hi in zip(d.workspace.lower, d.workspace.upper, strict=True))
        assert d.control_period_s > 0
        with pytest.raises(NotConnected):
            await rig.read()


async def test_observation_shapes_and_units(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        await rig.connect()
        assert rig.connected
        obs = await rig.read()
        assert isinstance(obs, Observation)
        assert _finite(obs.t, *obs.grasper, *obs.jaw_forces, *obs.jaw_pressures)
        assert obs.t >= 0
        assert rig.description.workspace.contains(obs.grasper, tol=1e-3)
        assert all(f >= 0 for f in obs.jaw_forces)
        assert all(0.5 < p < 1.5 for p in obs.jaw_pressures), "jaws prepared at about 1 psig"
        assert -0.2 <= obs.muscle_pressure <= 0.5, "muscle vented after connect"
        assert 0 <= obs.radial_contraction_mm <= MAX_RADIAL_CONTRACTION_MM
        if obs.object_position is not None:
            assert _finite(*obs.object_position)


async def test_send_clips_to_limits_and_returns_what_was_sent(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        await rig.connect()
        ws = rig.description.workspace
        start = (await rig.read()).grasper
        corner = (ws.upper[0], ws.lower[1], ws.upper[2])
        wild = await rig.send(Command(5.0, -5.0, 1.0, 40.0))
        # A rig may also cap the move of one control period (a serial gantry must finish
        # each move within the period): what it sends lies inside the workspace, on the
        # way from where the grasper is toward the clipped corner, never past it.
        assert ws.contains(wild.position)
        for was, sent, goal in zip(start, wild.position, corner, strict=True):
            assert min(was, goal) - 1e-9 <= sent <= max(was, goal) + 1e-9
        assert wild.position != start
        assert wild.radial_contraction_mm == MAX_RADIAL_CONTRACTION_MM
        obs = await rig.read()
        inside = Command(obs.grasper[0], obs.grasper[1], obs.grasper[2], 0.0)
        assert await rig.send(inside) == inside


async def test_advance_moves_time_and_the_grasper(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        await rig.connect()
        before = await rig.read()
        x, y, z = before.grasper
        await rig.send(Command(x + 0.02, y, z, 0.0))
        for _ in range(5):
            await _advance(rig, 0.1)
        after = await rig.read()
        assert after.t >= before.t + 0.45
        assert after.grasper[0] > x + 0.01
        assert abs(after.grasper[1] - y) < 2e-3


async def test_stop_leaves_gantry_stopped_and_muscle_venting(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        await rig.connect()
        start = await rig.read()
        x, y, z = start.grasper
        await rig.send(Command(x + 0.1, y, z, MAX_RADIAL_CONTRACTION_MM))
        for _ in range(10):
            await _advance(rig, 0.1)
        pressurised = await rig.read()
        assert pressurised.muscle_pressure > 1.0
        await rig.stop()
        stopped = await rig.read()
        for _ in range(20):
            await _advance(rig, 0.1)
        later = await rig.read()
        assert later.muscle_pressure < 0.5 * pressurised.muscle_pressure
        assert math.dist(later.grasper, stopped.grasper) < 5e-3


async def test_close_is_idempotent_and_read_after_close_raises(rig_case: RigCase) -> None:
    async with rig_case.open() as rig:
        await rig.connect()
        await rig.close()
        await rig.close()
        assert not rig.connected
        with pytest.raises(NotConnected):
            await rig.read()


async def test_same_commands_give_same_observations(rig_case: RigCase) -> None:
    if not rig_case.deterministic:
        pytest.skip(f"{rig_case.name} is not deterministic")
    logs: list[list[Observation]] = []
    for _ in range(2):
        async with rig_case.open() as rig:
            await rig.connect()
            log = [await rig.read()]
            x, y, z = log[0].grasper
            for k in range(15):
                await rig.send(Command(x + 0.01 * k, y, z - 0.001 * k, 1.2 * k))
                await rig.advance(0.1)
                log.append(await rig.read())
            logs.append(log)
    assert logs[0] == logs[1]


async def test_the_clock_restarts_at_start_clock(rig_case: RigCase) -> None:
    """A trial's clock starts at the trial, not at connect: a rig kept open across trials
    (hardware) was connected long before. ``connect`` starts the clock, ``start_clock``
    restarts it at 0 whatever time has passed since."""
    async with rig_case.open() as rig:
        await rig.connect()
        assert (await rig.read()).t < 0.5
        for _ in range(12):
            await _advance(rig, 0.1)
        before = await rig.read()
        assert before.t >= 1.15
        rig.start_clock()
        first = await rig.read()
        assert 0.0 <= first.t < 0.2
        await _advance(rig, 0.5)
        assert (await rig.read()).t == pytest.approx(first.t + 0.5, abs=0.15)
