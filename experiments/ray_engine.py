"""The ``ray`` engine: the same jobs as Ray tasks, locally or on an existing cluster.

Without an address (nor ``RAY_ADDRESS``) it starts a private local instance for the run,
``ray.init(address="local", num_cpus=workers, include_dashboard=False)``, and shuts it
down afterwards; with one it joins that cluster (``host:port`` of its head, or
``ray://host:10001`` with Ray's client extras) after checking, within
``CONNECT_TIMEOUT_S``, that the address answers, and within ``PROBE_TIMEOUT_S`` that a
child process can join it (Ray's own connection may wait without bound on something
that accepts connections but is not Ray). Ray reuses worker processes, so each
loads PyBullet and the controller once. Records stream back as tasks finish
(``ray.wait``). A task whose worker or node is lost is submitted again, up to
``MAX_ATTEMPTS`` runs in all, and its record carries the number of attempts.
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from concurrent.futures import TimeoutError as FutureTimeout
from typing import Any
from urllib.parse import urlsplit

from experiments.errors import EngineUnavailable, InvalidExperiment
from experiments.jobs import EpisodeJob, error_record, run_job

POLL_S = 0.25
CONNECT_TIMEOUT_S = 5.0
PROBE_TIMEOUT_S = 30.0
MAX_ATTEMPTS = 3
RecordSink = Callable[[dict[str, Any]], None]


def check_reachable(address: str, timeout_s: float = CONNECT_TIMEOUT_S) -> None:
    """Raise ``EngineUnavailable`` unless ``address`` resolves and accepts a TCP connection
    within ``timeout_s`` in all (the name lookup runs on a thread so that it is bounded too)."""
    parts = urlsplit(address if "://" in address else f"ray://{address}")
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise InvalidExperiment("address", f"must be HOST:PORT or ray://HOST:PORT, got {address!r}")
    deadline = time.monotonic() + timeout_s
    lookup = ThreadPoolExecutor(max_workers=1, thread_name_prefix="ray-address")
    try:
        infos = lookup.submit(socket.getaddrinfo, host, port, type=socket.SOCK_STREAM)
        family, kind, proto, _, target = infos.result(timeout=timeout_s)[0]
        with socket.socket(family, kind, proto) as sock:
            sock.settimeout(max(deadline - time.monotonic(), 0.1))
            sock.connect(target)
    except (OSError, ValueError, OverflowError, FutureTimeout) as exc:
        why = str(exc) or type(exc).__name__
        raise EngineUnavailable(
            f"cannot reach the Ray cluster at {address} within {timeout_s:g} s: {why}"
        ) from None
    finally:
        lookup.shutdown(wait=False)


def probe_cluster(address: str, timeout_s: float = PROBE_TIMEOUT_S) -> None:
    """Join and leave ``address`` in a child process killed after ``timeout_s``: Ray's own
    connection can wait without bound on something that accepts but is not Ray."""
    code = f"import ray; ray.init(address={address!r}, log_to_driver=False); ray.shutdown()"
    try:
        done = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout_s
        )
    except subprocess.TimeoutExpired:
        raise EngineUnavailable(
            f"{address} answers but no Ray cluster joined within {timeout_s:g} s"
        ) from None
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise EngineUnavailable(f"{address} answers but is not a Ray cluster head: {last}")


class RayEngine:
    name = "ray"

    def __init__(self, workers: int, address: str | None = None) -> None:
        self.workers = workers
        self.address = address or os.environ.get("RAY_ADDRESS") or None
        self.startup_s: float | None = None
        """How long joining or starting Ray took in the last run (the benchmark reports it)."""

    def preflight(self) -> None:
        """Fail fast (``EngineUnavailable``) when Ray is missing or the address is unreachable."""
        try:
            import ray  # noqa: F401
        except ImportError as exc:
            raise EngineUnavailable(f"the ray engine needs Ray installed: {exc}") from None
        if self.address:
            check_reachable(self.address)

    def _init(self) -> Any:
        started = time.perf_counter()
        self.preflight()
        import ray

        if self.address:
            probe_cluster(self.address)
            ray.init(address=self.address, log_to_driver=False)
        else:
            ray.init(
                address="local",
                num_cpus=self.workers,
                include_dashboard=False,
                log_to_driver=False,
            )
        self.startup_s = time.perf_counter() - started
        return ray

    def run(
        self, jobs: Sequence[EpisodeJob], on_record: RecordSink, should_stop: Callable[[], bool]
    ) -> bool:
        """Run ``jobs``; return ``False`` if ``should_stop`` cut the run short."""
        if not jobs:
            return True
        ray = self._init()
        from ray.exceptions import (
            NodeDiedError,
            ObjectLostError,
            RayTaskError,
            WorkerCrashedError,
        )

        task = ray.remote(num_cpus=1, max_retries=0)(run_job)
        in_flight: dict[Any, EpisodeJob] = {task.remote(job): job for job in jobs}
        try:
            while in_flight:
                ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=POLL_S)
                for ref in ready:
                    job = in_flight.pop(ref)
                    try:
                        on_record(ray.get(ref))
                    except (WorkerCrashedError, NodeDiedError, ObjectLostError) as exc:
                        if job.attempt < MAX_ATTEMPTS:
                            in_flight[task.remote(job.retry())] = job.retry()
                        else:
                            message = f"worker lost {job.attempt} times: {type(exc).__name__}"
                            on_record(error_record(job, message))
                    except RayTaskError as exc:
                        cause = exc.cause if exc.cause is not None else exc
                        on_record(error_record(job, f"{type(cause).__name__}: {cause}"))
                if in_flight and should_stop():
                    for ref in in_flight:
                        ray.cancel(ref, force=True)
                    return False
            return True
        finally:
            ray.shutdown()
