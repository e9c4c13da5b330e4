"""Episodes are stored as they finish, survive a dead runner, page, filter and export."""

from __future__ import annotations

import csv
import io
import subprocess
import sys
from pathlib import Path
from typing import Any

import pyarrow.parquet as pq
import pytest

from experiments import ExperimentConfig, ExperimentNotFound, ExperimentStore
from experiments.config import provenance
from experiments.export import COLUMNS, csv_chunks, write_parquet


def _create(store: ExperimentStore, runner_pid: int | None, episodes: int = 4) -> int:
    config = ExperimentConfig.from_dict({"episodes": episodes, "seed": 11, "max_time_s": 2.0})
    return store.create(config, provenance(), engine="local", workers=1, runner_pid=runner_pid)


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
