"""A real supervisor process on a free loopback port, started through the CLI's ``serve``,
and helpers to follow its trials (used by the tests and by bench/server.py)."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import resource
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx
from websockets.sync.client import connect

from server.steps import LOG_COLUMN

ROOT = Path(__file__).resolve().parents[1]
LAUNCH = "import typer; from cli.serve import serve; typer.run(serve)"


def serve_command(*args: str) -> list[str]:
    """The command line of ``grasper serve ARGS`` as the tests and benchmarks run it."""
    return [sys.executable, "-c", LAUNCH, *args]


def run_serve(
    *args: str, timeout: float = 60.0, file_size_limit: int | None = None
) -> subprocess.CompletedProcess[str]:
    """``grasper serve ARGS`` expected to exit by itself (a refused start); ``file_size_limit``:
    its RLIMIT_FSIZE (bytes per file), a full disk."""
    limit = None if file_size_limit is None else _file_size_limiter(file_size_limit)
    return subprocess.run(
        serve_command(*args),
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=timeout,
        preexec_fn=limit,
    )


def _file_size_limiter(limit: int) -> Callable[[], None]:
    """In the child: writes beyond ``limit`` fail with EFBIG (Python ignores SIGXFSZ)."""
    return lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))


def refused_start(*args: str, file_size_limit: int | None = None) -> str:
    """Run ``grasper serve ARGS`` expecting a refusal (exit 2, no traceback); its stderr."""
    result = run_serve("--port", "0", "--no-viewer", *args, file_size_limit=file_size_limit)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    return result.stderr


def file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class ServerProcess:
    """``grasper serve`` in a child process (the same code path, without the CLI group)."""

    def __init__(
        self,
        db: Path,
        *args: str,
        env: dict[str, str] | None = None,
        viewer: bool = False,
        file_size_limit: int | None = None,
    ) -> None:
        """``file_size_limit``: RLIMIT_FSIZE of the server (bytes per file), a full disk."""
        self.db = db
        self.file_size_limit = file_size_limit
        self.args = (*args, "--viewer" if viewer else "--no-viewer")
        self.env = {**os.environ, **(env or {})}
        self.port = free_port()
        self.log = db.with_suffix(".log")
        self.proc: subprocess.Popen[bytes] | None = None

    @property
    def url(self) -> str:
        return f"http://127.0.0.1:{self.port}"

    @property
    def ws_url(self) -> str:
        return f"ws://127.0.0.1:{self.port}"

    def start(self, timeout: float = 60.0) -> ServerProcess:
        """Start and wait for ``/health``; each rig's process is spawned and warmed up
        first (a hardware rig also homes), which a loaded machine makes slow."""
        cmd = serve_command("--port", str(self.port), "--db", str(self.db), *self.args)
        with open(self.log, "ab") as log:
            self.proc = subprocess.Popen(
                cmd,
                cwd=ROOT,
                env=self.env,
                stdout=log,
                stderr=subprocess.STDOUT,
                preexec_fn=_file_size_limiter(self.file_size_limit)
                if self.file_size_limit
                else None,
            )
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited: {self.log.read_text()[-3000:]}")
            try:
                if httpx.get(f"{self.url}/health", timeout=1.0).status_code == 200:
                    return self
            except httpx.TransportError:
                time.sleep(0.1)
        raise TimeoutError(f"server did not come up: {self.log.read_text()[-3000:]}")

    def kill(self) -> None:
        """SIGKILL: the process gets no chance to clean up."""
        assert self.proc is not None
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait(10)

    def stop(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(5)

    def client(self, **kw: Any) -> httpx.Client:
        return httpx.Client(base_url=self.url, timeout=30.0, **kw)


def follow(
    server: ServerProcess,
    trial_id: int,
    headers: dict[str, str] | None = None,
    timeout: float = 120.0,
) -> tuple[dict[str, Any], list[dict[str, Any]], dict[str, Any]]:
    """Read a trial's stream to its end: (header, steps, end message)."""
    steps: list[dict[str, Any]] = []
    header: dict[str, Any] = {}
    with connect(
        f"{server.ws_url}/trials/{trial_id}/stream", additional_headers=headers, open_timeout=10
    ) as ws:
        while True:
            msg = json.loads(ws.recv(timeout=timeout))
            if msg["type"] == "trial":
                header = msg
            elif msg["type"] == "steps":
                steps.extend(msg["steps"])
            elif msg["type"] == "step":
                steps.append(msg["step"])
            elif msg["type"] == "end":
                return header, steps, msg


def wait_status(
    client: httpx.Client, trial_id: int, statuses: set[str], timeout: float = 60.0
) -> dict[str, Any]:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        trial = client.get(f"/trials/{trial_id}").json()
        if trial["status"] in statuses:
            return trial
        time.sleep(0.1)
    raise TimeoutError(f"trial {trial_id} never reached {statuses}: {trial}")


def check_csv_matches_json(
    c: httpx.Client, trial_id: int, names: list[str], streamed: list[dict[str, Any]]
) -> list[dict[str, Any]]:
    """The paged JSON steps equal the streamed ones, and the CSV export equals both."""
    json_steps, after = [], -1
    while True:
        page = c.get(f"/trials/{trial_id}/steps", params={"after_seq": after, "limit": 100})
        body = page.json()
        json_steps += body["steps"]
        if body["next_after_seq"] is None:
            break
        after = body["next_after_seq"]
    assert json_steps == streamed
    response = c.get(f"/trials/{trial_id}/steps.csv")
    assert response.headers["content-type"].startswith("text/csv")
    rows = list(csv.DictReader(io.StringIO(response.text)))
    assert len(rows) == len(json_steps)
    for row, step in zip(rows, json_steps, strict=True):
        for key, value in step.items():
            if key == "activities":
                assert [float(row[f"a.{n}"]) for n in names] == value
                continue
            column = LOG_COLUMN[key]
            if key == "overrun":
                assert row[column] == str(int(value))
            elif value is None:
                assert row[column] == ""
            else:
                assert float(row[column]) == value, key
    return json_steps
