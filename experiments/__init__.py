"""Experiments: randomised sweeps stored in the trial-log database, run locally or on Ray.

Public API (see docs/experiments.md):

- ``ExperimentConfig`` (``from_dict`` validates; ``InvalidExperiment`` names the field),
  with its ``GraspSettings`` (grasp mode, force sensing, controller version, harm);
- ``ExperimentStore``: the experiments and their episodes in SQLite (migrations 0005, 0006);
- ``make_engine("local" | "ray", workers, address)``, ``create_experiment``,
  ``run_experiment`` (also a resume: it runs the episodes not yet stored),
  ``reopen_experiment``;
- ``run_sweep``: the same episodes without storage (``grasper sim --sweep``).

``experiments`` imports ``sim``, ``devices`` and ``controllers``, never ``server`` or
``cli``; the server may import it.
"""

from experiments.config import ExperimentConfig
from experiments.errors import (
    EngineUnavailable,
    ExperimentConflict,
    ExperimentError,
    ExperimentNotFound,
    InvalidExperiment,
)
from experiments.grasp_settings import GraspSettings
from experiments.runner import (
    Progress,
    create_experiment,
    make_engine,
    reopen_experiment,
    run_experiment,
)
from experiments.store import ExperimentRow, ExperimentStore

__all__ = [
    "EngineUnavailable",
    "ExperimentConfig",
    "ExperimentConflict",
    "ExperimentError",
    "ExperimentNotFound",
    "ExperimentRow",
    "ExperimentStore",
    "GraspSettings",
    "InvalidExperiment",
    "Progress",
    "create_experiment",
    "make_engine",
    "reopen_experiment",
    "run_experiment",
]
