"""Rigs, drivers and virtual firmwares, one sub-package per device family.

At the top: the ``Rig`` protocol and its value types (``rig``), the exception tree
(``errors``), the Marlin-to-controller frame (``frame``), the world behind the virtual
firmwares (``world``), the calibration models (``calibration``), and the two compositions
of both families: ``hardware_rig.HardwareRig`` and ``virtual_hardware.VirtualHardware``.
Families: ``marlin`` (gantry), ``regulator`` (pneumatics), ``serial`` (byte plumbing).
"""
