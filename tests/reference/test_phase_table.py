"""The phase table of Fig. 5, stated here on its own, against the layer targets and the network.

Nothing is imported from the design (``grasper_design``) or the targets (``layer_targets``)
to build the expectation: the exit conditions are Chebyshev distances and force tests on
the raw readings, the motor targets are the phase's destination. Both the plain
specification (``layer_targets.reference_step``) and the shipped network
(``GrasperController``) must agree with this table on random situations.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from controllers import GrasperController
from controllers.encoding import Thresholds
from controllers.layer_targets import reference_step

TH1, TH2, H, GRIP, RELEASE, JAW = 0.08, 0.01, 0.03, 15.0, 0.5, 19.0
Reading = np.ndarray
UP = np.array([0.0, 0.0, H])


def _dist(a: Reading, b: Reading) -> float:
    return float(np.max(np.abs(a - b)))


def _parts(r: Reading) -> tuple[Reading, Reading, Reading, Reading]:
    return r[0:3], r[3:6], r[6:9], r[9:12]


# phase: (exit condition on the readings, where the grasper goes, jaw closed?)
PHASES: dict[int, tuple[Callable[[Reading], bool], Callable[[Reading], Reading], bool]] = {
    1: (lambda r: _dist(r[0:3], r[3:6]) <= TH1, lambda r: r[3:6] + UP, False),
    2: (lambda r: _dist(r[0:3], r[3:6]) <= TH2, lambda r: r[3:6], False),
    3: (lambda r: bool(np.all(r[9:12] > GRIP)), lambda r: r[3:6], True),
    4: (lambda r: _dist(r[0:3], r[3:6] + UP) <= TH2, lambda r: r[3:6] + UP, True),
    5: (lambda r: _dist(r[0:3], r[6:9]) <= TH1, lambda r: r[6:9] + UP, True),
    6: (lambda r: _dist(r[0:3], r[6:9]) <= TH2, lambda r: r[6:9], True),
    7: (lambda r: float(np.sum(r[9:12])) < RELEASE, lambda r: r[6:9], False),
    8: (lambda r: _dist(r[0:3], r[6:9] + UP) <= TH2, lambda r: r[6:9] + UP, False),
    9: (lambda r: False, lambda r: r[0:3], False),
}


def _near_threshold(r: Reading) -> bool:
    """Within a receptor's switching ramp (0.5 mm, 0.2 N): the table does not decide there."""
    g, o, t, f = _parts(r)
    gaps = [abs(_dist(g, p) - th) for p in (o, t) for th in (TH1, TH2)]
    gaps += [abs(_dist(g, p + UP) - TH2) for p in (o, t)]
    return min(gaps) < 1e-3 or bool(np.any(np.abs(f - GRIP) < 0.5)) or abs(sum(f) - RELEASE) < 0.2


def _situations(n: int, seed: int) -> list[tuple[int, Reading]]:
    rng = np.random.default_rng(seed)
    out: list[tuple[int, Reading]] = []
    while len(out) < n:
        o = rng.uniform([-0.2, -0.2, -0.45], [0.2, 0.2, -0.3])
        t = rng.uniform([-0.2, -0.2, -0.45], [0.2, 0.2, -0.3])
        anchor = (o, o + UP, t, t + UP)[int(rng.integers(4))]
        g = anchor + rng.uniform(-1, 1, 3) * rng.choice([0.004, 0.008, 0.05, 0.15])
        forces = [rng.uniform(16, 30, 3), np.zeros(3), rng.choice([0.0, 0.1, 10.0, 20.0], 3)][
            int(rng.integers(3))
        ]
        r = np.concatenate([g, o, t, forces])
        if not _near_threshold(r) and np.all(np.abs(g[:2]) < 0.29) and -0.5 < g[2] < -0.01:
            out.append((int(rng.integers(1, 10)), r))
    return out


def test_the_situations_cover_every_exit_both_ways() -> None:
    outcomes = {(phase, _expected(phase, r)[0] != phase) for phase, r in _situations(600, seed=1)}
    assert outcomes == {(k, moves) for k in range(1, 9) for moves in (False, True)} | {(9, False)}


def _expected(phase: int, r: Reading) -> tuple[int, Reading]:
    exits, _, _ = PHASES[phase]
    nxt = phase + 1 if exits(r) else phase
    _, goes, closed = PHASES[nxt]
    return nxt, np.concatenate([goes(r), [JAW if closed else 0.0]])


def test_the_specification_follows_the_phase_table() -> None:
    for phase, r in _situations(600, seed=1):
        prev = {name: np.array(float(k + 1 == phase)) for k, name in enumerate(_command_names())}
        state, got_phase, command = reference_step(r, prev, Thresholds())
        nxt, target = _expected(phase, r)
        assert int(got_phase) == nxt, (phase, r)
        if nxt != phase:  # the hand-over step: both phases on; the next step is the new phase's
            if _expected(nxt, r)[0] != nxt:
                continue
            state, got_phase, command = reference_step(r, state, Thresholds())
            assert int(got_phase) == nxt
        np.testing.assert_allclose(command, target, atol=1e-12)


def _command_names() -> list[str]:
    return ["move_to_object", "reach_object", "close_grasper", "lift_object", "move_to_target",
            "reach_target", "release_object", "retract_grasper", "done"]  # fmt: skip


@pytest.fixture(scope="module")
def controller() -> GrasperController:
    return GrasperController.load()


def test_the_shipped_network_follows_the_phase_table(controller: GrasperController) -> None:
    for phase, r in _situations(200, seed=2):
        controller.reset(phase)
        controller.step(r)
        nxt, target = _expected(phase, r)
        assert controller.phase == nxt, (phase, r)
        if nxt != phase:
            continue
        for _ in range(60):
            command = controller.step(r)
        assert controller.phase == phase
        np.testing.assert_allclose(command[:3], target[:3], atol=1e-6)
        assert command[3] == pytest.approx(target[3], abs=1e-3)


def test_the_command_neurons_are_named_as_in_the_table(controller: GrasperController) -> None:
    names = list(controller.activities)
    assert all(name in names for name in _command_names())
