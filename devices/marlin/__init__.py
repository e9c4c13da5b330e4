"""The Marlin gantry family: line protocol, host state machine, async driver, virtual twin.

``lines`` (framing, decoding, classification) and ``host`` (the state machine) are pure;
``driver`` moves bytes between them and a serial stream; ``virtual`` (with ``planner`` and
``virtual_settings``) is the firmware twin served on a pseudo-terminal.
"""
