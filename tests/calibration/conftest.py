"""Fixtures the calibration tests borrow from the rig tests: the virtual firmwares on
pseudo-terminals (``hardware``) and a connected ``HardwareRig`` on them (``rig``)."""

from tests.devices.conftest import hardware
from tests.devices.test_hardware_rig import rig

__all__ = ["hardware", "rig"]
