"""Hardware drivers, virtual firmwares and the ``Rig`` protocol shared by every rig."""
