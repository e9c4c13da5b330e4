"""The four-port pressure regulator family: binary frames, async driver, virtual twin.

``protocol`` is pure (frames both ways, ports and actions); ``driver`` is the async host
side with its pressure limits; ``virtual`` is the firmware twin served on a pseudo-terminal.
"""
