"""The one exception tree of sns-grasper's hardware and rig layer.

Everything a driver, a virtual firmware or a rig raises derives from ``DeviceError``::

    DeviceError
    ├── NotConnected          operation on a closed or never-opened device
    │   └── StopLatched       a command refused because the device was stopped (reconnect)
    ├── DeviceTimeout         no answer within the command's deadline
    ├── ProtocolError         bytes that do not parse, resend storms, unexpected replies
    │   └── BoardReset        the board printed ``start`` mid-session (it rebooted)
    ├── SafetyLimitExceeded   a command outside the configured workspace, speed or pressure
    │   └── NotHomed          a move refused: the board reset and must be homed (G28) first
    ├── DeviceHalted          the firmware halted (M112 / ``Error:Printer halted``)
    ├── PreparationFailed     jaw preparation did not settle within tolerance in time
    └── PneumaticFault        a port misbehaves (dropout, leak, stuck valve, over-pressure)

``ConfigurationError`` (also a ``ValueError``) is raised for inconsistent settings before
anything is sent.
"""

from __future__ import annotations


class DeviceError(Exception):
    """Base of every error raised by a device, driver or rig."""


class NotConnected(DeviceError):
    """The device is not connected (never opened, closed, or unplugged)."""


class StopLatched(NotConnected):
    """A command that moves or adds air was refused: the device was stopped (e-stop) and
    accepts only queries, vents and holds until it is connected again. Not a fault."""


class DeviceTimeout(DeviceError):
    """The device did not answer within the command's deadline."""


class ProtocolError(DeviceError):
    """The device answered with bytes the protocol does not allow."""


class BoardReset(ProtocolError):
    """The controller board rebooted mid-session; any running trial must abort."""


class SafetyLimitExceeded(DeviceError):
    """A command fell outside the configured safety limits and was not sent."""


class NotHomed(SafetyLimitExceeded):
    """A motion command was refused, nothing sent: the board reset (it believes it is at
    0, 0, 0 wherever the carriage is) and must complete G28 before it moves again."""


class DeviceHalted(DeviceError):
    """The firmware is halted (emergency stop) and needs a reset."""


class PreparationFailed(DeviceError):
    """A preparation step (e.g. inflating the jaws to 1 psig) did not settle in time."""


class PneumaticFault(DeviceError):
    """A pneumatic port misbehaves: its sensor drops out, a held jaw leaks, a valve sticks,
    a port reads above its limit. ``ports`` are the regulator ports (numbers) to vent."""

    def __init__(self, message: str, *, ports: tuple[int, ...] = ()) -> None:
        super().__init__(message)
        self.ports = ports


class ConfigurationError(DeviceError, ValueError):
    """Settings are inconsistent (e.g. workspace minimum above its maximum)."""
