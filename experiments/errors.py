"""The experiments layer's errors, raised before anything runs or when an engine cannot run.

::

    ExperimentError
    ├── InvalidExperiment (ValueError)  a count, seed, range or engine option that cannot run
    ├── ExperimentNotFound              no experiment with that id in the database
    ├── ExperimentConflict              resume of a running one, abort of a finished one
    ├── EngineUnavailable               Ray not reachable or not installed, workers failed
    └── WorkerMismatch                  a worker's controller weights are not the experiment's

``InvalidExperiment.field`` names the option at fault (``n``, ``seed``, ``ranges.mass_kg``).
"""

from __future__ import annotations


class ExperimentError(Exception):
    pass


class InvalidExperiment(ExperimentError, ValueError):
    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}")
        self.field = field
        self.reason = reason


class ExperimentNotFound(ExperimentError):
    def __init__(self, experiment_id: int) -> None:
        super().__init__(f"no experiment with id {experiment_id}")
        self.experiment_id = experiment_id


class ExperimentConflict(ExperimentError):
    pass


class EngineUnavailable(ExperimentError):
    pass


class WorkerMismatch(ExperimentError):
    pass
