"""The calibration layer's errors: bad data and failed fits, each naming the problem.

::

    CalibrationError (ValueError)
    ├── DataError          the data cannot be read or cannot be fitted as given
    │   └── UnmappedColumn a header that maps to no known quantity or unit
    └── FitError           the data are valid but the fit failed
        ├── TooFewPoints   fewer distinct points than the model has coefficients
        └── NotConverged   the solver stopped without converging

Every one is a ``ValueError`` so that callers (the CLI, the API) can report it as bad
input; none of them is raised after anything was stored.
"""

from __future__ import annotations


class CalibrationError(ValueError):
    """Base of the tree; ``problem`` is a short machine-readable tag."""

    problem = "calibration_error"

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message


class DataError(CalibrationError):
    problem = "invalid_data"


class UnmappedColumn(DataError):
    problem = "unmapped_column"


class FitError(CalibrationError):
    problem = "fit_failed"


class TooFewPoints(FitError):
    problem = "too_few_points"


class NotConverged(FitError):
    problem = "not_converged"
