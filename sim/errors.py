"""The simulation's errors: bad task input, and physics that went wrong.

::

    TaskError (ValueError)          a task that must not run; raised by ``TaskSpec.validate``
    ├── UnknownPreset               ``--object`` names no preset
    ├── InvalidObject               non-positive mass or size, friction outside [0, 2]
    ├── ObjectDoesNotFit            the grasper cannot enclose or cannot grip the object
    └── InvalidPosition             a position off the bed, below the platform, out of reach
    SimulationDiverged (DeviceError) NaN in the state or the object left the world

``TaskError`` derives from ``ValueError`` so that request validators (pydantic, typer)
report it as bad input. ``SimulationDiverged`` derives from the rig layer's
``devices.errors.DeviceError`` because ``SimRig.advance`` raises it like any rig fault; the
episode runner turns it into a failed episode with its message as the reason.
"""

from __future__ import annotations

from devices.errors import DeviceError


class TaskError(ValueError):
    """A task that cannot run; the message says which field and why."""


class UnknownPreset(TaskError):
    """The object preset name is not in the library."""


class InvalidObject(TaskError):
    """An object parameter is out of its physical range."""


class ObjectDoesNotFit(TaskError):
    """The object is too large to enclose, too small to grip, or too tall to pass under."""


class InvalidPosition(TaskError):
    """A position is off the bed, below the platform or out of the gantry's reach."""


class SimulationDiverged(DeviceError):
    """The physics produced NaN or the object left the world."""
