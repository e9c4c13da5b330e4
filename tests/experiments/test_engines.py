"""Both engines give the same episodes for the same configuration and seed, with any number
of workers; an abort keeps what finished and a resume runs the rest; Ray retries an
episode whose worker was lost."""

from __future__ import annotations

import os
import signal
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from controllers.grasp_modes import GraspMode
from controllers.weights_io import DEFAULT_WEIGHTS, sha256_of
from experiments import (
    ExperimentConfig,
    ExperimentStore,
    create_experiment,
    make_engine,
    reopen_experiment,
    run_experiment,
)
from experiments.jobs import jobs_for
from sim.sweep import run_seed_episode

CONFIG = {"episodes": 3, "seed": 4, "max_time_s": 40.0}
DETERMINED = ("index", "seed", "task", "outcome", "reason", "sim_time_s", "max_jaw_force_n",
              "peak_forces_n", "final_object_position")  # fmt: skip


def _records(engine_name: str, workers: int) -> list[dict[str, Any]]:
    config = ExperimentConfig.from_dict(CONFIG)
    records: list[dict[str, Any]] = []
    assert make_engine(engine_name, workers).run(jobs_for(config), records.append, lambda: False)
    return sorted(({k: r[k] for k in DETERMINED} for r in records), key=lambda r: r["index"])


@pytest.fixture(scope="module")
def local_one() -> list[dict[str, Any]]:
    return _records("local", 1)


@pytest.mark.slow
def test_local_engine_outcomes_do_not_depend_on_the_workers(
    local_one: list[dict[str, Any]],
) -> None:
    assert [r["index"] for r in local_one] == [0, 1, 2]
    assert _records("local", 2) == local_one


@pytest.mark.slow
def test_ray_engine_gives_the_local_engine_outcomes(local_one: list[dict[str, Any]]) -> None:
    assert _records("ray", 2) == local_one


@pytest.mark.slow
def test_abort_keeps_finished_episodes_and_resume_runs_the_rest(
    tmp_path: Path, local_one: list[dict[str, Any]]
) -> None:
    store = ExperimentStore(tmp_path / "log.sqlite")
    engine = make_engine("local", 1)
    experiment_id = create_experiment(store, ExperimentConfig.from_dict(CONFIG), engine)
    row = run_experiment(
        store, experiment_id, engine,
        should_stop=lambda: "stopped by the test" if store.counts(experiment_id)[0] else None,
    )  # fmt: skip
    assert row.status == "aborted"
    assert row.done == 1
    assert row.reason == (
        f"stopped by the test; the 1 of 3 episodes that finished are kept"
        f" (`grasper experiment resume {experiment_id}` runs the rest)"
    )
    reopen_experiment(store, experiment_id)
    row = run_experiment(store, experiment_id, make_engine("local", 2))
    assert row.status == "finished" and row.done == 3
    stored, _ = store.episodes(experiment_id)
    assert [(e["idx"], e["seed"], e["reason"], e["sim_time_s"]) for e in stored] == [
        (r["index"], r["seed"], r["reason"], r["sim_time_s"]) for r in local_one
    ]


def _descends_from_this_process(pid: int) -> bool:
    """Whether ``pid`` is a descendant of this process (Ray's workers are its raylet's
    children), so that the test never touches another Ray instance on the machine."""
    while pid > 1:
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
        except OSError:
            return False
        pid = int(stat.rsplit(")", 1)[1].split()[1])
        if pid == os.getpid():
            return True
    return False


def _running(pid: str, name: str) -> bool:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().startswith(f"ray::{name}".encode())
    except OSError:
        return False


def _kill_first_running_ray_task(name: str, killed: list[int], deadline_s: float) -> None:
    """SIGKILL the first of this test's worker processes whose title shows it running
    ``name`` on two looks 0.2 s apart, so that the kill lands inside a task rather than as
    one ends (a worker killed while idle loses nothing, and there is nothing to retry)."""
    end = time.monotonic() + deadline_s
    seen: set[str] = set()
    while time.monotonic() < end and not killed:
        running = {p for p in filter(str.isdigit, os.listdir("/proc")) if _running(p, name)}
        for pid in running & seen:
            if _descends_from_this_process(int(pid)) and _running(pid, name):
                os.kill(int(pid), signal.SIGKILL)
                killed.append(int(pid))
                return
        seen = running
        time.sleep(0.2)


@pytest.mark.slow
def test_ray_retries_an_episode_whose_worker_died(tmp_path: Path) -> None:
    store = ExperimentStore(tmp_path / "log.sqlite")
    engine = make_engine("ray", 1)
    config = ExperimentConfig.from_dict({"episodes": 2, "seed": 4, "max_time_s": 40.0})
    experiment_id = create_experiment(store, config, engine)
    killed: list[int] = []
    killer = threading.Thread(target=_kill_first_running_ray_task, args=("run_job", killed, 120))
    killer.start()
    row = run_experiment(store, experiment_id, engine)
    killer.join()
    assert killed, "no Ray worker was seen running an episode"
    assert row.status == "finished" and row.done == 2
    assert row.retried == 1
    episodes, _ = store.episodes(experiment_id)
    assert sorted(e["attempts"] for e in episodes) == [1, 2]
    assert all(e["outcome"] != "error" for e in episodes)


@pytest.mark.slow
def test_grasp_settings_reach_every_episode_and_resume_keeps_them(tmp_path: Path) -> None:
    store = ExperimentStore(tmp_path / "log.sqlite")
    config = ExperimentConfig.from_dict(
        {**CONFIG, "episodes": 2, "grasp_mode": {"name": "force-cap", "closing_speed_mm_s": 3.0},
         "force_sensing": "proxy", "crush_force_n": [1.0, 2.0], "yield_force_n": 3.0}
    )  # fmt: skip
    experiment_id = create_experiment(store, config, make_engine("local", 1))
    row = run_experiment(
        store, experiment_id, make_engine("local", 1),
        should_stop=lambda: "stopped by the test" if store.counts(experiment_id)[0] else None,
    )  # fmt: skip
    assert row.status == "aborted" and row.done == 1
    reopen_experiment(store, experiment_id)
    row = run_experiment(store, experiment_id, make_engine("local", 1))
    assert row.status == "finished" and row.done == 2 and row.crushed == 2
    assert row.config.grasp == replace(config.grasp, controller_sha256=sha256_of(DEFAULT_WEIGHTS))
    stored, _ = store.episodes(experiment_id)
    for episode, seed in zip(stored, config.seeds(), strict=True):
        direct = run_seed_episode(
            seed, pneumatics=True, max_time_s=CONFIG["max_time_s"],
            grasp_mode=GraspMode("force-cap", closing_speed_mm_s=3.0),
            harm=((1.0, 2.0), 3.0), force_sensing="proxy",
        )  # fmt: skip
        assert episode["task"] == direct["task"]
        assert 1.0 <= episode["crush_force_n"] <= 2.0 and episode["yield_force_n"] == 3.0
        assert episode["crushed"] == 1 and episode["failure_cause"].startswith("crushed in phase")
        assert (episode["reason"], episode["deformation_mm"], episode["grasp_attempts"]) == (
            direct["reason"], direct["deformation_mm"], direct["grasp_attempts"],
        )  # fmt: skip
