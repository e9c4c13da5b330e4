"""The record every weight set carries: configuration, figures recomputed from the weights,
the specification check and, for a trained set, the loss curves of every layer.

``train_and_save`` trains and writes a new set; ``save_design`` writes the hand-derived
design as a set. Both evaluate the assembled network end to end on held-out situations
(``controllers.evaluation``), so the figures in a record always describe its weights.
"""

from __future__ import annotations

import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import torch

from controllers.encoding import Thresholds
from controllers.evaluation import SPECIFICATION, evaluate, specification_failures
from controllers.grasper_design import analytic_layers
from controllers.network import Layer
from controllers.training import LayerReport, ProgressFn, TrainingConfig, train_all
from controllers.weights_io import save_layers

EVAL_EXAMPLES = 20000


def evaluation_record(
    layers: list[Layer], th: Thresholds, n: int = EVAL_EXAMPLES, seed: int = 1
) -> dict[str, Any]:
    """End-to-end figures and the specification check, for the record."""
    figures = evaluate(layers, th, n=n, seed=seed)
    failures = specification_failures(figures)
    return {
        "end_to_end": figures,
        "evaluation": {"n": n, "seed": seed},
        "specification": {
            "passed": not failures,
            "failures": failures,
            "limits": {k: list(v) for k, v in SPECIFICATION.items()},
        },
    }


def _layer_record(report: LayerReport) -> dict[str, Any]:
    return {
        "held_out": report.metrics,
        "train_loss": report.losses,
        "val_error": report.errors,
        "seconds": round(report.seconds, 2),
    }


def train_and_save(
    cfg: TrainingConfig,
    output: Path,
    progress: ProgressFn | None = None,
    eval_examples: int = EVAL_EXAMPLES,
    write_failing: bool = True,
) -> dict[str, Any]:
    """Train, evaluate end to end and return the record; write the weights and the record
    unless the set fails its specification and ``write_failing`` is False."""
    start = time.perf_counter()
    layers, reports = train_all(cfg, progress)
    record: dict[str, Any] = {
        "origin": f"trained (init {cfg.init}, seed {cfg.seed})",
        "training": cfg.as_dict(),
        "training_wall_s": round(time.perf_counter() - start, 2),
        "torch": torch.__version__,
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "layers": {r.name: _layer_record(r) for r in reports},
        **evaluation_record(layers, cfg.thresholds, eval_examples, cfg.seed + 1),
    }
    if record["specification"]["passed"] or write_failing:
        record["sha256"] = save_layers(layers, output, record)
        record["weights_file"] = str(output)
    return record


def save_design(output: Path, thresholds: Thresholds | None = None) -> dict[str, Any]:
    """Write the hand-derived design of ``controllers.grasper_design`` as a weight set."""
    th = thresholds if thresholds is not None else Thresholds()
    layers = analytic_layers(th)
    record: dict[str, Any] = {
        "origin": "hand-derived (controllers/grasper_design.py)",
        "training": None,
        "thresholds": th.as_dict(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        **evaluation_record(layers, th),
    }
    record["sha256"] = save_layers(layers, output, record)
    return record
