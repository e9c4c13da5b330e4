"""Episodes are stored as they finish, survive a dead runner, page, filter and export."""

from __future__ import annotations

import csv
import io
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from controllers.weights_io import DEFAULT_WEIGHTS, sha256_of
from experiments import (
    ExperimentConfig,
    ExperimentConflict,
    ExperimentNotFound,
    ExperimentStore,
    create_experiment,
    make_engine,
    reopen_experiment,
)
from experiments.config import provenance
from experiments.export import COLUMNS, csv_chunks, write_parquet


def _create(store: ExperimentStore, runner_pid: int | None, episodes: int = 4) -> int:
    config = ExperimentConfig.from_dict({"episodes": episodes, "seed": 11, "max_time_s": 2.0})
    config = replace(config, grasp=config.grasp.pinned())
    return store.create(
        config, provenance(config), engine="local", workers=1, runner_pid=runner_pid
    )


def _dead_pid() -> int:
    proc = subprocess.Popen([sys.executable, "-c", "pass"])
    proc.wait()
    return proc.pid


def test_a_dead_runner_leaves_an_interrupted_experiment_with_its_episodes(
    store: ExperimentStore, short_records: list[dict[str, Any]]
) -> None:
    experiment_id = _create(store, _dead_pid())
    for record in short_records[:3]:
        store.add_episode(experiment_id, record["index"], record)
    row = store.get(experiment_id)
    assert row.status == "interrupted"
    assert "the 3 episodes it finished are kept" in (row.reason or "")
    assert store.done_indices(experiment_id) == {0, 1, 2}
    assert row.provenance["calibration"] == {"jaw": "paper-eq7", "muscle": "paper-eq9"}
    assert len(row.provenance["controller"]["sha256"]) == 64


def test_episodes_page_filter_and_count_causes(
    store: ExperimentStore, short_records: list[dict[str, Any]]
) -> None:
    experiment_id = _create(store, None)
    store.claim(experiment_id, engine="local", workers=1, address=None)
    for record in short_records:
        store.add_episode(experiment_id, record["index"], record)
    page, total = store.episodes(experiment_id, limit=3, offset=1)
    assert total == 4 and [e["idx"] for e in page] == [1, 2, 3]
    assert page[0]["task"] == short_records[1]["task"]
    assert page[0]["peak_f1"] == short_records[1]["peak_forces_n"][0]
    failures, nfail = store.episodes(experiment_id, outcome="failure")
    assert nfail == 4 and all(e["reason"].startswith("timeout in phase") for e in failures)
    assert store.failures(experiment_id) == {"timeout in phase II (reach_object)": 4}
    assert store.get(experiment_id).status == "running"
    with pytest.raises(ExperimentNotFound, match="no experiment with id 99"):
        store.get(99)


def test_csv_and_parquet_exports_hold_every_episode(
    tmp_path: Path, store: ExperimentStore, short_records: list[dict[str, Any]]
) -> None:
    experiment_id = _create(store, None)
    for record in short_records:
        store.add_episode(experiment_id, record["index"], record)
    rows = list(csv.DictReader(io.StringIO("".join(csv_chunks(store, experiment_id)))))
    assert [int(r["idx"]) for r in rows] == [0, 1, 2, 3]
    assert list(rows[0]) == COLUMNS
    assert [int(r["seed"]) for r in rows] == [r["seed"] for r in short_records]
    path = tmp_path / "e.parquet"
    assert write_parquet(store, experiment_id, path) == 4
    table = pq.read_table(path)
    assert table.column("seed").to_pylist() == [r["seed"] for r in short_records]
    assert table.column("mass_kg").to_pylist() == [
        r["task"]["object"]["mass_kg"] for r in short_records
    ]


def test_resume_refuses_an_experiment_whose_controller_weights_changed(
    tmp_path: Path, store: ExperimentStore
) -> None:
    weights = tmp_path / "mine.npz"
    shutil.copy(DEFAULT_WEIGHTS, weights)
    shutil.copy(DEFAULT_WEIGHTS.with_suffix(".json"), weights.with_suffix(".json"))
    config = ExperimentConfig.from_dict({"episodes": 2, "controller": str(weights)})
    experiment_id = create_experiment(store, config, make_engine("local", 1))
    stored = store.get(experiment_id)
    assert stored.config.grasp.controller_sha256 == sha256_of(DEFAULT_WEIGHTS)
    assert stored.provenance["controller"] == stored.config.grasp.controller_dict()
    store.finish(experiment_id, "aborted", "stopped by the test")
    with weights.open("ab") as f:
        f.write(b"retrained")
    with pytest.raises(ExperimentConflict, match=f"experiment {experiment_id} cannot resume: con"):
        reopen_experiment(store, experiment_id)
    assert store.get(experiment_id).status == "aborted"


def test_grasp_mode_and_crushed_filters(
    store: ExperimentStore, short_records: list[dict[str, Any]]
) -> None:
    plain = _create(store, None)
    capped = store.create(
        ExperimentConfig.from_dict({"episodes": 4, "grasp_mode": "force-cap"}),
        {}, engine="local", workers=1,
    )  # fmt: skip
    for record in short_records:
        store.add_episode(capped, record["index"], {**record, "crushed": record["index"] == 2})
    assert [r.id for r in store.list_experiments(grasp_mode="force-cap")[0]] == [capped]
    assert [r.id for r in store.list_experiments(grasp_mode="original")[0]] == [plain]
    crushed, n = store.episodes(capped, crushed=True)
    assert n == 1 and crushed[0]["idx"] == 2 and crushed[0]["crushed"] == 1
    assert store.episodes(capped, crushed=False)[1] == 3
    assert store.get(capped).crushed == 1
    first = store.episodes(capped, limit=1)[0][0]
    assert first["grasp_attempts"] == short_records[0]["grasp_attempts"] == 1
    assert first["deformation_mm"] == 0.0 and first["crush_force_n"] is None
