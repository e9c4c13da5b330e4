"""The noise benchmark's bookkeeping: records survive an interruption and a rerun runs only
what is missing, every controller gets the same tasks, a reading the controller refuses
is a failed episode, and the intervals are Wilson's."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench import noise
from bench.noise_report import table, wilson
from bench.training_sweeps import Episode
from sim.noise import SensorNoise


def test_wilson_intervals() -> None:
    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)
    assert wilson(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    assert wilson(60, 60)[1] == pytest.approx(1.0) and wilson(60, 60)[0] == pytest.approx(
        0.9398, abs=1e-4
    )


def test_a_partial_run_resumes_with_only_the_missing_episodes(tmp_path: Path) -> None:
    records = tmp_path / "noise.jsonl"
    levels = ["none", "spikes-10"]
    todo = noise.pending(levels, 1, "grasper-trained", set())
    assert [(lv, name) for lv, name, _ in todo[:3]] == [
        ("none", "grasper"), ("none", "grasper-trained"), ("none", "reference")
    ]  # fmt: skip
    assert len({ep.seed for _, _, ep in todo}) == 1 and len(todo) == 6
    noise.run(todo, 1, records)
    lines = records.read_text().splitlines()
    assert len(lines) == 6
    done = {(r["level"], r["controller"], r["seed"]) for r in noise.read_records(records)}
    assert noise.pending(levels, 1, "grasper-trained", done) == []
    # An interrupted run: the last record never made it to the file.
    records.write_text("\n".join(lines[:-1]) + "\n")
    kept = noise.read_records(records)
    missing = noise.pending(
        levels, 1, "grasper-trained", {(r["level"], r["controller"], r["seed"]) for r in kept}
    )
    assert len(missing) == 1 and json.loads(lines[-1])["level"] == missing[0][0]
    text = table(noise.read_records(records), levels, noise.CONTROLLERS, noise.LEVELS)
    assert "| none | none | 1 |" in text and "10 % spikes of 20 mm / 20 N" in text


def test_a_reading_the_controller_refuses_is_a_failed_episode() -> None:
    ep = Episode("reference", seed=3, noise=SensorNoise(position_mm=5000.0))
    record = noise._run(("huge", "reference", ep))
    assert record["success"] is False and record["level"] == "huge"
    assert record["reason"].startswith("reading refused: positions outside")
