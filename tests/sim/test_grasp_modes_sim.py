"""Every grasp mode closes the loop in PyBullet; the limiting modes protect a fragile object."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from controllers import GrasperController
from controllers.grasp_modes import GRASP_MODES, GraspMode
from controllers.regrasp import retry_names
from experiments.sweep import run_sweep
from sim.episode import EpisodeResult, run_episode
from sim.objects import PRESETS
from sim.rig import SimRig
from sim.sweep import FRAGILE_CRUSH_N, holdable_mass_kg, random_task
from sim.task import TaskSpec

pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[2]
FRAGILE_SEED = 1878776328
"""A 565 g sphere, crush force 19.4 N, of ``--sweep --fragile --seed 0``."""
SECOND_SEED = 336614359
"""The second task of ``--sweep --seed 0``: a 166 g sphere 0.9 mm off the grasper's axis."""
RETRIED_SEED = 463854238
"""A 358 g box of ``--sweep --seed 0`` that regrasp's first attempt does not hold."""
HEAVY_SEED = 1039430863
"""A 931 g sphere (friction 0.98) of ``--sweep --seed 0``: m g / (3 mu) = 3.1 N, about the
first attempt's 3 N threshold, so its light first grip lifts it only just."""
PINCHED_SEED = 1938320930
"""A box of ``--sweep --seed 0`` that two jaws pinch while the third stays short, even at
the last attempt's 15 N (a phase-III timeout before the pinch hand-over)."""
RETRIES = retry_names(GraspMode("regrasp").max_attempts)


async def _run(task: TaskSpec, mode: GraspMode) -> EpisodeResult:
    rig = SimRig(task)
    try:
        return await run_episode(rig, GrasperController.load(grasp_mode=mode), task)
    finally:
        await rig.close()


def _grasper(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [str(Path(sys.executable).parent / "grasper"), *args],
        capture_output=True, text=True, cwd=ROOT, timeout=300,
    )  # fmt: skip


@pytest.mark.parametrize("name", GRASP_MODES)
async def test_each_mode_picks_and_places_the_paper_cube(name: str) -> None:
    result = await _run(TaskSpec(), GraspMode(name))
    assert result.success, result.reason
    phases = [p.phase for p in result.phases]
    assert phases == list(range(1, 10)) or (name == "regrasp" and phases[-7:] == list(range(3, 10)))
    # The grip that carried the object: the first step of the last phase IV.
    steps = result.steps
    grip = next(s for k, s in reversed(list(enumerate(steps)))
                if s.phase == 4 and (k == 0 or steps[k - 1].phase != 4))  # fmt: skip
    attempt = sum(grip.activities.get(r, 0) > 0.5 for r in RETRIES)
    assert min(grip.jaw_forces) > GraspMode(name).grip_thresholds_n(15.0)[attempt]
    names = set(result.steps[0].activities)
    added = {"force-inhibit": {"F_squeeze", "squeeze_brake"}, "force-cap": {"Jaw_track"},
             "regrasp": {*RETRIES, "slip_done", "stall_done", "touched"}}  # fmt: skip
    assert added.get(name, set()) <= names
    assert result.attempts == 1 + sum(result.steps[-1].activities.get(r, 0) > 0.5
                                      for r in RETRIES)  # fmt: skip


async def test_regrasp_protects_a_fragile_object_the_original_crushes() -> None:
    task = random_task(FRAGILE_SEED, harm=(FRAGILE_CRUSH_N, None))
    crush = task.object.crush_force_n
    assert crush is not None and task.object.mass_kg <= holdable_mass_kg(
        crush, task.object.friction
    )
    original = await _run(task, GraspMode())
    assert original.crushed and not original.success
    regrasp = await _run(task, GraspMode("regrasp"))
    assert regrasp.success, regrasp.reason
    assert regrasp.max_jaw_force_n < crush / 2


async def test_regrasp_retries_with_a_firmer_grip_after_a_failed_attempt() -> None:
    task = random_task(RETRIED_SEED)
    result = await _run(task, GraspMode("regrasp"))
    assert result.success, result.reason
    assert result.attempts >= 2
    phases = [p.phase for p in result.phases]
    # A slip starts again from phase I; a stall squeezes on at the next threshold.
    assert 1 <= phases.count(1) <= result.attempts


async def test_regrasp_carries_the_heavy_sphere_its_first_grip_lifts() -> None:
    """The hold cap (T_a + 3 N = 6 N) keeps the held grip above T_a through phase V's jolt
    (the closing cap, acting after the hand-over too, pulled it back to 3.1 N and dropped
    it) and below the cap but for the muscle's overshoot."""
    result = await _run(random_task(HEAVY_SEED), GraspMode("regrasp"))
    assert result.success, result.reason
    assert result.attempts == 1
    held = [s.jaw_forces for s in result.steps if s.phase in (4, 5, 6)]
    assert min(min(f) for f in held[5:]) > 3.3
    assert max(max(f) for f in held) < 7.0
    carried = [s.jaw_forces for s in result.steps if s.phase == 5]
    assert min(min(f) for f in carried) > 3.5


async def test_regrasp_lifts_a_pinched_box_once_phase_three_stalls() -> None:
    """Two jaws grip and the third is short: at the stall the grip detector takes the pinch
    and hands over to lift (``stall_done`` stays silent), and the box is placed."""
    task, mode = random_task(PINCHED_SEED), GraspMode("regrasp")
    assert task.object.shape == "box"
    result = await _run(task, mode)
    assert result.success, result.reason
    steps = result.steps
    k = next(k for k in range(1, len(steps)) if steps[k].phase == 4 and steps[k - 1].phase == 3)
    grip = mode.grip_thresholds_n(15.0)[result.attempts - 1]
    forces = sorted(steps[k].jaw_forces)
    assert forces[0] < grip < forces[1], forces
    assert steps[k].activities["stalled"] == 1.0
    assert steps[k].activities["stall_done"] == 0.0


async def test_force_cap_holds_the_jaw_command_from_the_hand_over_to_release() -> None:
    result = await _run(TaskSpec(), GraspMode("force-cap", closing_speed_mm_s=4.0))
    assert result.success, result.reason
    phases = np.array([s.phase for s in result.steps])
    jaw = np.array([s.motor[3] for s in result.steps])
    held = jaw[(phases >= 4) & (phases <= 6)]
    assert np.all(held == held[0])
    closing = jaw[phases == 3]
    assert np.allclose(np.diff(closing)[: int(18 / 0.4)], 0.4, atol=1e-9), "4 mm/s ramp"


async def test_force_inhibit_protects_the_egg_that_the_original_crushes() -> None:
    original = await _run(TaskSpec(object=PRESETS["egg"]), GraspMode())
    assert original.crushed and not original.success
    inhibit = await _run(TaskSpec(object=PRESETS["egg"]), GraspMode("force-inhibit"))
    assert inhibit.success, inhibit.reason
    assert not inhibit.crushed
    assert inhibit.max_jaw_force_n < 24.0 < original.max_jaw_force_n


def test_cli_reports_a_crush_and_refuses_bad_modes() -> None:
    crushed = _grasper("sim", "--json", "--crush-force", "20")
    assert crushed.returncode == 1, crushed.stderr
    summary = json.loads(crushed.stdout)
    assert summary["success"] is False and summary["crushed"] is True
    assert summary["reason"].startswith("crushed in phase III")
    for args, message in (
        (("--grasp-mode", "squeeze"), "unknown grasp mode 'squeeze'"),
        (("--grasp-mode", "force-inhibit", "--inhibit-gain", "9"), "inhibit_gain must lie in"),
        (("--grasp-mode", "force-cap", "--closing-speed", "0"), "closing_speed_mm_s must lie"),
        (("--grasp-mode", "regrasp", "--max-attempts", "9"), "max_attempts must lie in [2, 6]"),
        (("--grasp-mode", "regrasp", "--first-grip", "0.5"), "first_grip_n must lie in"),
        (("--fragile",), "--fragile applies to --sweep N"),
        (("--crush-force", "-3"), "crush_force_n must lie in"),
        (("--sweep", "2", "--yield-force", "0"), "yield_force_n must lie in"),
    ):
        bad = _grasper("sim", *args)
        assert bad.returncode == 2 and message in bad.stderr, (args, bad.stderr)


def test_a_sweep_is_reproducible_and_replays_one_seed() -> None:
    mode = GraspMode("force-inhibit")
    first = run_sweep(2, seed=11, workers=1, grasp_mode=mode, harm=(None, 10.0))
    again = run_sweep(2, seed=11, workers=1, grasp_mode=mode, harm=(None, 10.0))

    def strip(e: dict) -> dict:
        return {k: v for k, v in e.items() if k != "wall_time_s"}

    assert [strip(e) for e in first.episodes] == [strip(e) for e in again.episodes]
    summary = first.summary()
    assert summary["grasp_mode"] == mode.to_dict()
    for key in ("crushed_rate", "peak_grip_force_mean_n", "peak_grip_force_max_n",
                "deformation_mean_mm", "failure_seeds"):  # fmt: skip
        assert key in summary
    assert summary["deformation_mean_mm"] > 0 and summary["crushed_rate"] == 0
    episode = first.episodes[0]
    replay = _grasper("sim", "--json", "--replay-seed", str(episode["seed"]),
                      "--grasp-mode", "force-inhibit", "--yield-force", "10")  # fmt: skip
    replayed = json.loads(replay.stdout)
    assert replayed["success"] == episode["success"]
    assert replayed["sim_time_s"] == episode["sim_time_s"]
    assert replayed["max_jaw_force_n"] == episode["max_jaw_force_n"]
    assert replayed["deformation_mm"] == episode["deformation_mm"] > 0


def test_compare_modes_runs_every_mode_on_the_same_tasks_and_plots(tmp_path: Path) -> None:
    plot = tmp_path / "modes.png"
    done = _grasper("sim", "--sweep", "1", "--seed", "2", "--workers", "1", "--compare-modes",
                    "--crush-force", "22", "--json", "--plot", str(plot))  # fmt: skip
    assert done.returncode == 0, done.stderr
    modes = json.loads(done.stdout)["modes"]
    assert list(modes) == list(GRASP_MODES)
    assert all(m["episodes"] == 1 for m in modes.values())
    assert {m["grasp_mode"]["name"] for m in modes.values()} == set(GRASP_MODES)
    assert plot.stat().st_size > 10_000 and plot.read_bytes()[:4] == b"\x89PNG"
    alone = _grasper("sim", "--compare-modes")
    assert alone.returncode == 2 and "--compare-modes needs --sweep" in alone.stderr


def test_a_regrasp_sweep_reports_the_grasp_attempts() -> None:
    mode = GraspMode("regrasp", close_time_s=5.0)  # 5 s per threshold: both tasks stall
    result = run_sweep(2, seed=0, workers=1, grasp_mode=mode)
    assert [e["seed"] for e in result.episodes] == [FRAGILE_SEED, SECOND_SEED]
    attempts = [e["grasp_attempts"] for e in result.episodes]
    assert attempts[0] >= 1 and attempts[1] >= 2
    assert result.summary()["attempts_mean"] == sum(attempts) / 2
