"""``grasper virtual-rig`` in its own process (as real boards are) and ``grasper serve --rig
hardware`` on its ports: what the hardware fault tests through the server share."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import httpx

from harness.server_process import ServerProcess


class Firmwares:
    def __init__(self, *args: str) -> None:
        self.process = subprocess.Popen(
            [sys.executable, "-c", "from cli.main import app; app()", "virtual-rig", *args],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        self.ports: dict[str, str] = json.loads(self.process.stdout.readline())

    def arm(self, spec: str) -> None:
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write(spec + "\n")
        self.process.stdin.flush()
        assert json.loads(self.process.stdout.readline())["armed"] is True

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(10)


def first_steps(c: httpx.Client, trial_id: int, count: int, timeout: float = 60) -> list[Any]:
    deadline = time.monotonic() + timeout
    while True:
        steps = c.get(f"/trials/{trial_id}/steps", params={"limit": count}).json()["steps"]
        if len(steps) >= count:
            return list(steps)
        assert time.monotonic() < deadline, f"trial {trial_id} logged {len(steps)} steps"
        time.sleep(0.1)


def hardware_server(tmp_path: Path, ports: dict[str, str]) -> ServerProcess:
    return ServerProcess(
        tmp_path / "log.sqlite",
        "--rig",
        "hardware",
        "--gantry",
        ports["gantry"],
        "--regulator",
        ports["regulator"],
    ).start()
