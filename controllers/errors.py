"""The exception tree of the ``controllers`` package (it imports nothing of the project).

Everything the SNS code raises derives from ``ControllerError``::

    ControllerError
    ├── ParameterError      inconsistent neuron or synapse parameters or arguments
    │                       (E_hi <= E_lo, negative conductance, shapes; a ValueError)
    ├── ObservationError    a control input of the wrong shape, NaN/inf or out of range
    │                       (also a ValueError)
    └── WeightsError        trained weights missing, unreadable, corrupt or incompatible
"""

from __future__ import annotations


class ControllerError(Exception):
    """Base of every error raised by the SNS controllers."""


class ParameterError(ControllerError, ValueError):
    """Parameters or arguments are inconsistent (shapes, signs, E_hi <= E_lo, NaN, ranges)."""


class ObservationError(ControllerError, ValueError):
    """A control input cannot be used: wrong shape, not finite, or outside the encoded range."""


class WeightsError(ControllerError):
    """A weights file is missing, unreadable, corrupt or does not match the network."""
