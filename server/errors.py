"""The supervisor's own errors, each mapped to one HTTP status with a JSON body.

::

    ServerError
    ├── TrialNotFound      404  no trial with that id
    ├── RigBusy            409  the rig runs another trial (its id is in the body)
    ├── RigUnavailable     409  the rig is not configured on this server, or failed
    ├── InvalidTrial       422  a request that validates as JSON but not as a task
    │   └── InvalidExperimentRequest  422  ... but not as an experiment
    ├── ExperimentMissing  404  no experiment with that id
    ├── ExperimentBusy     409  another experiment runs, or this one cannot do that now
    └── ExperimentEngineUnavailable  409  Ray is not reachable at the address given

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
