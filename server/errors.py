"""The supervisor's own errors, each mapped to one HTTP status with a JSON body.

::

    ServerError
    ├── TrialNotFound      404  no trial with that id
    ├── RigBusy            409  the rig runs another trial (its id is in the body)
    ├── RigUnavailable     409  the rig is not configured on this server, or failed
    ├── InvalidTrial       422  a request that validates as JSON but not as a task
    │   └── InvalidExperimentRequest  422  ... but not as an experiment
    ├── ProfileNotFound    404  no calibration profile with that id
    ├── RunNotFound        404  no calibration run (sweep, jaw run) with that id
    ├── InvalidCalibration 422  calibration data or a fit that cannot become a profile
    ├── BringupRefused     422  a bring-up control outside a safety limit (nothing sent)
    ├── BringupFailed      409  a bring-up control failed on the rig (it was made safe)
    ├── ExperimentMissing  404  no experiment with that id
    ├── ExperimentBusy     409  another experiment runs, or this one cannot do that now
    ├── ExperimentEngineUnavailable  409  Ray is not reachable at the address given
    ├── LogUnavailable     503  the trial log cannot be written (disk full, I/O error)
    └── StartupRefused          the server must not start (exit code 2, never an HTTP answer)
        ├── DatabaseRefused     not our database, corrupt, or unreadable (names the file)
        ├── DatabaseInUse       another live server owns the database (names its pid)
        └── PortInUse           the HTTP port is taken (names its owner when known)

Device failures during a trial are ``devices.errors.DeviceError``; they end the trial as
``failed`` with the error as its reason rather than surfacing as HTTP errors.
"""

from __future__ import annotations

from typing import Any


class ServerError(Exception):
    status_code = 500
    code = "server_error"

    def __init__(self, message: str, **detail: Any) -> None:
        super().__init__(message)
        self.message = message
        self.detail = detail


class TrialNotFound(ServerError):
    status_code = 404
    code = "trial_not_found"


class RigBusy(ServerError):
    status_code = 409
    code = "rig_busy"


class RigUnavailable(ServerError):
    status_code = 409
    code = "rig_unavailable"


class InvalidTrial(ServerError):
    """``field`` is the request field at fault (e.g. ``object_position``)."""

    status_code = 422
    code = "invalid_trial"

    def __init__(self, field: str, reason: str) -> None:
        super().__init__(f"{field}: {reason}", field=field, reason=reason)
        self.field = field
        self.reason = reason


class LogUnavailable(ServerError):
    """Writes to the trial log fail: new trials are refused until a write succeeds again."""

    status_code = 503
    code = "log_unavailable"


class StartupRefused(ServerError):
    """A reason not to start at all; ``grasper serve`` prints the message and exits 2."""


class DatabaseRefused(StartupRefused):
    code = "database_refused"


class DatabaseInUse(StartupRefused):
    code = "database_in_use"


class PortInUse(StartupRefused):
    code = "port_in_use"


class ProfileNotFound(ServerError):
    status_code = 404
    code = "profile_not_found"


class RunNotFound(ServerError):
    status_code = 404
    code = "run_not_found"


class InvalidCalibration(ServerError):
    """Bad calibration data or a failed fit; ``problem`` is the calibration error's tag."""

    status_code = 422
    code = "invalid_calibration"


class BringupRefused(ServerError):
    status_code = 422
    code = "bringup_refused"


class BringupFailed(ServerError):
    status_code = 409
    code = "bringup_failed"


class InvalidExperimentRequest(InvalidTrial):
    pass


class ExperimentMissing(ServerError):
    status_code = 404
    code = "experiment_not_found"


class ExperimentBusy(ServerError):
    status_code = 409
    code = "experiment_busy"


class ExperimentEngineUnavailable(ServerError):
    status_code = 409
    code = "engine_unavailable"
