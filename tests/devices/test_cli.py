"""The bring-up CLI, as a lab uses it: ``grasper virtual-rig`` in one process, tools in others."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

GRASPER = str(Path(sys.executable).parent / "grasper")


class VirtualRigProcess:
    def __init__(self) -> None:
        self.process = subprocess.Popen(
            [GRASPER, "virtual-rig", "--latency-ms", "3"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stdout is not None
        self.ports = json.loads(self.process.stdout.readline())

    def arm(self, spec: str) -> dict[str, object]:
        assert self.process.stdin is not None and self.process.stdout is not None
        self.process.stdin.write(spec + "\n")
        self.process.stdin.flush()
        return json.loads(self.process.stdout.readline())


@pytest.fixture(scope="module")
def virtual_rig() -> Iterator[VirtualRigProcess]:
    rig = VirtualRigProcess()
    yield rig
    rig.process.send_signal(signal.SIGTERM)
    assert rig.process.wait(timeout=10) == 0


def grasper(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([GRASPER, *args], capture_output=True, text=True, timeout=60)


def test_virtual_rig_prints_its_ports(virtual_rig: VirtualRigProcess) -> None:
    assert set(virtual_rig.ports) == {"gantry", "regulator"}
    assert all(Path(p).exists() and p.startswith("/dev/pts/") for p in virtual_rig.ports.values())


def test_gantry_home_move_position_stop(virtual_rig: VirtualRigProcess) -> None:
    port = virtual_rig.ports["gantry"]
    home = grasper("gantry", "--port", port, "home")
    assert home.returncode == 0, home.stderr
    assert json.loads(home.stdout) == {"sent": "G28", "position": {"x": 0.0, "y": 0.0, "z": 0.0}}
    move = grasper("gantry", "--port", port, "move", "12", "34", "0.5", "--feed", "6000")
    assert move.returncode == 0, move.stderr
    result = json.loads(move.stdout)
    assert result["sent"]["command"] == "G1 X12.000 Y34.000 Z0.500 F6000.0"
    assert result["position"] == {"x": 12.0, "y": 34.0, "z": 0.5}
    assert json.loads(grasper("gantry", "--port", port, "stop").stdout) == {"sent": "M410"}


def test_gantry_refuses_a_move_outside_the_workspace(virtual_rig: VirtualRigProcess) -> None:
    out = grasper("gantry", "--port", virtual_rig.ports["gantry"], "move", "0", "0", "600")
    assert out.returncode == 3
    assert json.loads(out.stderr)["error"] == "SafetyLimitExceeded"


def test_gantry_survives_a_fault_armed_at_run_time(virtual_rig: VirtualRigProcess) -> None:
    assert virtual_rig.arm("gantry.drop_ok=1") == {"fault": "gantry.drop_ok=1", "armed": True}
    out = grasper("gantry", "--port", virtual_rig.ports["gantry"], "position")
    assert out.returncode == 0, out.stderr
    assert set(json.loads(out.stdout)) == {"x", "y", "z"}
    bad = virtual_rig.arm("gantry.melt=1")
    assert bad["armed"] is False and "unknown fault" in str(bad["message"])


def test_regulator_read_set_prepare_vent(virtual_rig: VirtualRigProcess) -> None:
    port = virtual_rig.ports["regulator"]
    assert set(json.loads(grasper("regulator", "--port", port, "read").stdout)) == {
        "muscle",
        "jaw1",
        "jaw2",
        "jaw3",
    }
    sent = json.loads(grasper("regulator", "--port", port, "set", "muscle", "6").stdout)
    assert sent["frame"] == b">!".hex() + "7677" + "80" + b"!<".hex()
    held = json.loads(grasper("regulator", "--port", port, "prepare-jaws").stdout)["held"]
    assert all(abs(held[j] - 12 * 21 / 255) <= 0.05 for j in ("jaw1", "jaw2", "jaw3"))
    vent = json.loads(grasper("regulator", "--port", port, "vent").stdout)
    assert set(vent["actions"].values()) == {"OPEN"}


def test_regulator_errors_are_clear(virtual_rig: VirtualRigProcess) -> None:
    port = virtual_rig.ports["regulator"]
    over = grasper("regulator", "--port", port, "set", "jaw1", "5")
    assert over.returncode == 3 and "JAW1 set-point 5.0" in over.stderr
    assert virtual_rig.arm("regulator.stuck_valve=jaw3")["armed"] is True
    stuck = grasper("regulator", "--port", port, "prepare-jaws", "--timeout", "0.5")
    assert stuck.returncode == 7
    assert "JAW3 off" in json.loads(stuck.stderr)["message"]
    virtual_rig.arm("clear")
    missing = grasper("regulator", "--port", "/dev/pts/does-not-exist", "read")
    assert missing.returncode == 4 and "cannot open the regulator port" in missing.stderr
