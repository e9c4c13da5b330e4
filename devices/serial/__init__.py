"""Byte plumbing shared by every device family: the async serial stream and the pty endpoint.

Drivers read and write only through ``stream.SerialStream``; virtual twins answer on the
master side of a ``pty.PtyEndpoint``. Nothing here knows a device protocol.
"""
