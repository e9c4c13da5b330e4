"""The jaw model: Eq. 7 forces that hold whatever contact points PyBullet creates.

A scripted grasp (no controller): hover over the object, descend, close the muscle fully
and wait. Then each pad's reported force must equal Eq. 7 (written out here) at the
cavity pressure of the isothermal model (written out here), and must match the normal
forces PyBullet actually applies at that pad's contact points, summed, whether the pad
touches a face (several points) or a curved side. While the jaws close, the reported force
starts from zero and follows the contact forces through the 0.2 mm onset.
"""

from __future__ import annotations

import pytest

from sim.objects import preset
from sim.scene import GrasperScene
from sim.task import TaskSpec
from tests.sim.test_jaw_model import cavity, eq7


def _around(name: str) -> GrasperScene:
    """A scene whose open jaws surround the object at its centre height."""
    task = TaskSpec(object=preset(name))
    scene = GrasperScene(task)
    scene.prepare_jaws()
    ox, oy, oz = task.object_position
    scene.set_carriage_target((ox, oy, oz + 0.03))
    scene.advance(1.0)
    scene.set_carriage_target((ox, oy, oz))
    scene.advance(7.0)
    return scene


def _gripped(name: str) -> GrasperScene:
    scene = _around(name)
    scene.command_contraction(19.0)
    scene.advance(10.0)
    return scene


def _contact_normal_sum(scene: GrasperScene, pad: int) -> tuple[float, int]:
    points = scene.client.getContactPoints(scene.gantry, scene.object, pad, -1)
    return sum(p[9] for p in points), len(points)


@pytest.mark.parametrize("name", ["cube", "cylinder"])
def test_reported_force_is_eq7_and_matches_the_contact_forces(name: str) -> None:
    scene = _gripped(name)
    try:
        jaws = scene.jaw_state()
        assert all(jaws.in_contact)
        for force, pressure, indentation in zip(
            jaws.forces_n, jaws.pressures_psig, jaws.indentations_mm, strict=True
        ):
            assert force > 15.0, "a full closure grips the paper's objects"
            assert pressure == pytest.approx(cavity(0.975, indentation), abs=0.06)
            assert force == pytest.approx(eq7(pressure, indentation), rel=1e-9)
        for k, pad in enumerate(scene.pad_joints):
            total, n_points = _contact_normal_sum(scene, pad)
            assert n_points >= 1
            assert total == pytest.approx(jaws.forces_n[k], rel=0.05), (name, k, n_points)
    finally:
        scene.close()


def test_free_jaws_report_no_force_and_the_prepared_pressure() -> None:
    scene = GrasperScene(TaskSpec())
    try:
        assert scene.prepare_jaws() > 0
        scene.advance(0.5)
        jaws = scene.jaw_state()
        assert jaws.forces_n == (0.0, 0.0, 0.0)
        assert all(abs(p - 1.0) <= 0.05 for p in jaws.pressures_psig)
    finally:
        scene.close()


def test_the_reported_force_starts_from_zero_and_follows_the_contact() -> None:
    scene = _around("cube")
    try:
        scene.command_contraction(19.0)
        seen: list[float] = []
        for _ in range(4 * 240):
            scene.advance(scene.dt)
            forces = scene.jaw_state().forces_n
            for k, pad in enumerate(scene.pad_joints):
                total, _ = _contact_normal_sum(scene, pad)
                # PyBullet's contact impulse lags the applied pad force by one physics step.
                assert forces[k] == pytest.approx(total, abs=0.6), (k, forces[k], total)
                if forces[k] > 0.0:
                    seen.append(forces[k])
        assert min(seen) < 0.5, "the first contact reads well under the release threshold"
        assert max(seen) > 15.0
    finally:
        scene.close()
