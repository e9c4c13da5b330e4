"""The trial log on a real SQLite file: trials, batched step writes, recovery, CSV layout."""

from __future__ import annotations

import csv
import io
import time
from pathlib import Path

import pytest

from controllers import PHASE_NAMES
from server.step_writer import StepWriter
from server.steps import LOG_COLUMN, STEP_COLUMNS, StepRow, csv_fields, csv_header
from server.trial_store import TrialStore
from sim.episode_log import FIXED_COLUMNS, SENSING_COLUMNS, VALUE_COLUMNS
from sim.phases import ROMAN


def step(seq: int, n_neurons: int = 5) -> StepRow:
    values: dict[str, object] = {c: 0.001 * seq + i for i, c in enumerate(STEP_COLUMNS)}
    values.update(
        seq=seq,
        t=0.1 * seq,
        phase=1 + seq % 9,
        overrun=int(seq % 7 == 0),
        activities=[0.1 * k + 1e-3 * seq for k in range(n_neurons)],
        obj_z=None,
    )
    return tuple(values[c] for c in STEP_COLUMNS)


@pytest.fixture
def store(tmp_path: Path) -> TrialStore:
    s = TrialStore(tmp_path / "log.sqlite")
    yield s
    s.close()


def test_trials_are_listed_newest_first_with_filters_and_pages(store: TrialStore) -> None:
    ids = [store.create("sim" if i % 2 else "virtual", {"i": i}).id for i in range(7)]
    store.finish(ids[0], "failed", "gantry timeout", {"success": False})
    rows, total = store.list_trials(status=None, rig=None, limit=3, offset=0)
    assert total == 7 and [r.id for r in rows] == ids[::-1][:3]
    rows, total = store.list_trials(status=None, rig="sim", limit=10, offset=1)
    assert total == 3 and [r.id for r in rows] == [ids[3], ids[1]]
    rows, total = store.list_trials(status="failed", rig=None, limit=10, offset=0)
    assert [(r.id, r.reason, r.summary) for r in rows] == [
        (ids[0], "gantry timeout", {"success": False})
    ]
    with pytest.raises(ValueError, match="final"):
        store.finish(ids[1], "running", None, None)


def test_writer_commits_within_its_interval_without_being_asked(store: TrialStore) -> None:
    trial = store.create("sim", {})
    writer = StepWriter(store.path, flush_interval_s=0.2)
    try:
        for seq in range(300):
            writer.submit(trial.id, step(seq))
        deadline = time.monotonic() + 1.0
        while store.step_count(trial.id) < 300 and time.monotonic() < deadline:
            time.sleep(0.02)
        assert store.step_count(trial.id) == 300
        assert writer.flushed_seq(trial.id) == 299
    finally:
        writer.close()


def test_steps_round_trip_and_csv_matches_json(store: TrialStore) -> None:
    trial = store.create("sim", {})
    writer = StepWriter(store.path)
    rows = [step(seq) for seq in range(1200)]
    for row in rows:
        writer.submit(trial.id, row)
    assert writer.sync()
    writer.close()
    stored = store.steps(trial.id, limit=5000)
    assert len(stored) == 1200
    first = dict(zip(STEP_COLUMNS, rows[7], strict=True))
    first["overrun"] = bool(first["overrun"])
    assert stored[7] == first
    window = store.steps(trial.id, t_from=10.0, t_to=20.0)
    assert [s["seq"] for s in window] == list(range(100, 201))
    names = [f"n{k}" for k in range(5)]
    text = io.StringIO()
    out = csv.writer(text)
    out.writerow(csv_header(names))
    for values in store.iter_step_rows(trial.id, batch=333):
        out.writerow(csv_fields(values))
    parsed = list(csv.DictReader(io.StringIO(text.getvalue())))
    assert len(parsed) == 1200
    for row, js in zip(parsed, stored, strict=True):
        assert float(row["t_s"]) == js["t"] and int(row["phase"]) == js["phase"]
        assert row["phase_roman"] == ROMAN[js["phase"] - 1]
        assert row["phase_name"] == PHASE_NAMES[js["phase"] - 1]
        assert int(row["step"]) == js["seq"] and int(row["overrun"]) == js["overrun"]
        assert float(row["p_muscle_psig"]) == js["p_muscle"]
        assert float(row["p_jaw1_psig"]) == js["p_jaw1"] and float(row["f3_n"]) == js["f3"]
        assert [float(row[f"a.{n}"]) for n in names] == js["activities"]
        assert row["obj_z_m"] == "" and js["obj_z"] is None


def test_every_stored_column_has_one_log_column() -> None:
    stored = [c for c in STEP_COLUMNS if c != "activities"]
    assert list(LOG_COLUMN) == stored
    # Every value column is stored but the contact and proxy forces (empty in steps.csv).
    unstored = [c for c in VALUE_COLUMNS if c not in SENSING_COLUMNS]
    assert sorted(LOG_COLUMN.values()) == sorted(unstored)
    assert csv_header(["n0"]) == [*FIXED_COLUMNS, "a.n0"]


def test_unfinished_trials_become_interrupted_with_steps_intact(tmp_path: Path) -> None:
    path = tmp_path / "log.sqlite"
    store = TrialStore(path)
    running = store.create("sim", {})
    store.set_running(running.id)
    queued = store.create("sim", {})
    done = store.create("sim", {})
    store.finish(done.id, "succeeded", None, {"success": True})
    writer = StepWriter(path)
    for seq in range(40):
        writer.submit(running.id, step(seq))
    writer.sync()
    writer.close()
    store.close()

    reopened = TrialStore(path)
    assert reopened.mark_interrupted("died while running", "died while queued") == [
        running.id,
        queued.id,
    ]
    a, b, c = (reopened.get(i) for i in (running.id, queued.id, done.id))
    assert a is not None and (a.status, a.reason) == ("interrupted", "died while running")
    assert b is not None and (b.status, b.reason) == ("interrupted", "died while queued")
    assert c is not None and c.status == "succeeded"
    assert reopened.step_count(running.id) == 40
    assert reopened.mark_interrupted("x", "y") == []
    reopened.close()


def test_writer_refuses_a_flush_interval_beyond_one_second(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="flush interval"):
        StepWriter(tmp_path / "x.sqlite", flush_interval_s=2.0)
