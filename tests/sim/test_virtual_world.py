"""``SimWorld``: the PyBullet scene driven in the hardware's units (Marlin mm, psig)."""

from __future__ import annotations

import pytest

from devices.frame import GantryFrame
from devices.world import VirtualWorld
from sim.task import TaskSpec
from sim.virtual_world import SimWorld
from tests.sim.test_jaw_model import ATM


def _run(world: SimWorld, seconds: float, dt: float = 0.02) -> None:
    for _ in range(round(seconds / dt)):
        world.step(dt)


def test_carriage_pressure_and_forces_close_the_loop() -> None:
    frame = GantryFrame()
    world = SimWorld(TaskSpec(), frame)
    try:
        assert isinstance(world, VirtualWorld)
        assert world.jaw_forces() == (0.0, 0.0, 0.0)
        assert world.jaw_pressures((1.0, 0.9, 1.1)) == pytest.approx((1.0, 0.9, 1.1))
        world.set_carriage_mm(frame.to_mm((0.0, 0.0, -0.285)))
        _run(world, 1.0)
        world.set_carriage_mm(frame.to_mm((0.0, 0.0, -0.315)))
        _run(world, 6.5)
        assert world.scene.carriage_position() == pytest.approx((0.0, 0.0, -0.315), abs=2e-4)
        world.set_muscle_pressure(9.53)
        _run(world, 2.0)
        assert min(world.jaw_forces()) > 15.0
        squeezed = world.scene.jaw_state().indentations_mm
        expected = [(1.0 + ATM) * 20.0 / (20.0 - lv) - ATM for lv in squeezed]
        assert world.jaw_pressures((1.0, 1.0, 1.0)) == pytest.approx(expected, rel=1e-9)
        assert min(expected) > 3.0, "the regulator sees the cavity compressed by the grip"
        world.set_carriage_mm(frame.to_mm((0.0, 0.0, -0.295)))
        _run(world, 4.0)
        assert world.object_position()[2] > -0.300, "the gripped cube is lifted"
        world.set_muscle_pressure(0.0)
        _run(world, 1.0)
        assert world.jaw_forces() == (0.0, 0.0, 0.0)
    finally:
        world.close()


def test_small_steps_add_up_to_whole_physics_steps() -> None:
    world = SimWorld(TaskSpec())
    try:
        start = world.scene.time
        for _ in range(100):
            world.step(0.001)
        assert world.scene.time - start == pytest.approx(0.1, abs=world.scene.dt)
    finally:
        world.close()
