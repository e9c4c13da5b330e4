"""Hostile HTTP clients for ``bench.server --hostile``, run in a process of their own.

Each client thread repeats, over raw sockets: an 8.5 MB JSON body of 714 285 unknown keys
with its ``Content-Length``, the same body chunked (no length), and 64 KiB of unknown
keys (the costliest body within the size limit). One more thread keeps ``STALLED``
uploads open that send half a body and stop.
Answers are counted by status code (0: the connection broke before an answer).
"""

from __future__ import annotations

import json
import socket
import threading
import time
from collections import Counter
from multiprocessing.queues import Queue

HUGE = json.dumps({f"k{i}": i for i in range(714_285)}).encode()
LARGEST = json.dumps({f"k{i}": 0 for i in range(5_400)}).encode()[: 64 * 1024 - 2]
STALLED = 20
STALLED_HEAD = b"POST /trials HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1000\r\n\r\n{"


def _status(sock: socket.socket) -> int:
    try:
        head = sock.recv(64)
        return int(head.split()[1]) if head.startswith(b"HTTP/1.1") else 0
    except (OSError, ValueError, IndexError):
        return 0


def _post(port: int, body: bytes, *, chunked: bool) -> int:
    with socket.create_connection(("127.0.0.1", port), timeout=30) as sock:
        framing = b"Transfer-Encoding: chunked" if chunked else b"Content-Length: %d" % len(body)
        sock.sendall(
            b"POST /trials HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\n"
            + framing
            + b"\r\n\r\n"
        )
        try:
            if chunked:
                for start in range(0, len(body), 65536):
                    part = body[start : start + 65536]
                    sock.sendall(b"%x\r\n%s\r\n" % (len(part), part))
                sock.sendall(b"0\r\n\r\n")
            else:
                sock.sendall(body)
        except OSError:
            pass  # the server answered and closed before reading it all: as it should
        return _status(sock)


def _client(port: int, stop: threading.Event, counts: Counter[str]) -> None:
    kinds = (("huge", HUGE, False), ("huge_chunked", HUGE, True), ("largest", LARGEST, False))
    while not stop.is_set():
        for name, body, chunked in kinds:
            counts[f"{name} -> {_post(port, body, chunked=chunked)}"] += 1


def _staller(port: int, stop: threading.Event, counts: Counter[str]) -> None:
    while not stop.is_set():
        socks = []
        for _ in range(STALLED):
            sock = socket.create_connection(("127.0.0.1", port), timeout=30)
            sock.sendall(
                b"POST /trials HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 1000\r\n\r\n{"
            )
            socks.append(sock)
        for sock in socks:
            counts[f"stalled -> {_status(sock)}"] += 1
            sock.close()


def run(port: int, clients: int, duration: float, results: Queue[dict[str, int]]) -> None:
    """Hammer the server for ``duration`` seconds; put the answer counts on ``results``."""
    stop = threading.Event()
    counts: list[Counter[str]] = [Counter() for _ in range(clients + 1)]
    threads = [
        threading.Thread(target=_client, args=(port, stop, counts[i])) for i in range(clients)
    ]
    threads.append(threading.Thread(target=_staller, args=(port, stop, counts[-1])))
    for thread in threads:
        thread.start()
    time.sleep(duration)
    stop.set()
    for thread in threads:
        thread.join(60)
    results.put(dict(sum(counts, Counter())))
