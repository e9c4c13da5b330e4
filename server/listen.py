"""The HTTP listening socket, bound before anything else starts, and who holds a taken port.

``grasper serve`` binds its socket first and hands it to uvicorn, so a taken port is
reported (with the process holding it, read from ``/proc`` where the system allows) before
any rig, database or 3D view is opened, and no other process can take the port in between.
"""

from __future__ import annotations

import errno
import os
import socket
from pathlib import Path

from server.errors import PortInUse, StartupRefused

LISTEN_STATE = "0A"


def _listening_inodes(port: int) -> set[str]:
    inodes: set[str] = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            lines = Path(table).read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            fields = line.split()
            listening = len(fields) > 9 and fields[3] == LISTEN_STATE
            if listening and int(fields[1].rsplit(":", 1)[1], 16) == port:
                inodes.add(fields[9])
    return inodes


def port_owner(port: int) -> str | None:
    """``"pid N (command line)"`` of a process listening on ``port``, if it can be seen."""
    inodes = {f"socket:[{inode}]" for inode in _listening_inodes(port)}
    if not inodes:
        return None
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            links = {os.readlink(fd) for fd in (proc / "fd").iterdir()}
        except OSError:
            continue
        if links & inodes:
            try:
                cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
            except OSError:
                cmd = "?"
            return f"pid {proc.name} ({cmd[:120]})"
    return None


def bind_listener(host: str, port: int) -> socket.socket:
    """A bound, listening TCP socket on ``host:port``; ``PortInUse`` names the holder."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)[0]
    except socket.gaierror as exc:
        raise StartupRefused(f"cannot bind {host}: {exc.strerror}") from None
    sock = socket.socket(family, kind, proto)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(address)
        sock.listen(2048)
    except OSError as exc:
        sock.close()
        if exc.errno == errno.EADDRINUSE:
            owner = port_owner(port)
            raise PortInUse(
                f"port {port} on {host} is already in use"
                + (f" by {owner}" if owner else " (by a process this user cannot see)")
                + "; stop it or choose another --port",
                port=port,
            ) from None
        raise StartupRefused(f"cannot bind {host}:{port}: {exc.strerror}") from None
    sock.set_inheritable(True)
    return sock
