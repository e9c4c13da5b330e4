"""The bring-up CLI, as a lab uses it: ``grasper virtual-rig`` in one process, tools in others."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from devices.marlin.virtual import VirtualMarlinSettings
from devices.regulator.protocol import Action, Port
from devices.virtual_hardware import VirtualHardware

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
    # Each command opens the port, which resets the board: a move needs --home.
    unhomed = grasper("gantry", "--port", port, "move", "12", "34", "0.5")
    assert unhomed.returncode == 3 and json.loads(unhomed.stderr)["error"] == "NotHomed"
    args = ("move", "12", "34", "0.5", "--feed", "6000", "--home")
    move = grasper("gantry", "--port", port, *args)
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
    out = grasper("regulator", "--port", port, "set", "muscle", "6", "--wait", "1.0")
    sent = json.loads(out.stdout)
    assert sent["frame"] == b">!".hex() + "7677" + "80" + b"!<".hex()
    assert sent["reading"]["muscle"] > 1.0 and sent["left"] == "vented"
    held = json.loads(grasper("regulator", "--port", port, "prepare-jaws").stdout)["held"]
    # within the 0.05 psig tolerance when judged, read once more with 0.004 psig of noise
    assert all(abs(held[j] - 12 * 21 / 255) <= 0.065 for j in ("jaw1", "jaw2", "jaw3"))
    vent = json.loads(grasper("regulator", "--port", port, "vent").stdout)
    assert set(vent["actions"].values()) == {"OPEN"}


def test_regulator_errors_are_clear(virtual_rig: VirtualRigProcess) -> None:
    port = virtual_rig.ports["regulator"]
    over = grasper("regulator", "--port", port, "set", "jaw1", "5")
    assert over.returncode == 3 and "JAW1 set-point 5.0" in over.stderr
    assert virtual_rig.arm("regulator.stuck_valve=jaw3")["armed"] is True
    stuck = grasper("regulator", "--port", port, "prepare-jaws", "--timeout", "0.5")
    assert stuck.returncode == 7
    error = json.loads(stuck.stderr)
    assert "JAW3 off" in error["message"] and error["after"] == ["every port vented"]
    virtual_rig.arm("clear")
    missing = grasper("regulator", "--port", "/dev/pts/does-not-exist", "read")
    assert missing.returncode == 4 and "cannot open the regulator port" in missing.stderr


def test_regulator_set_leaves_the_port_as_told() -> None:
    with VirtualHardware() as hw:
        port = hw.ports.regulator
        kept = grasper("regulator", "--port", port, "set", "jaw1", "2", "--wait", "0", "--keep")
        assert json.loads(kept.stdout)["left"] == "regulating", kept.stderr
        assert hw.regulator.action(Port.JAW1) == Action.INFLATE_AND_MODULATE
        held = grasper("regulator", "--port", port, "set", "jaw2", "2", "--hold", "--keep")
        assert json.loads(held.stdout)["left"] == "holding"
        vented = grasper("regulator", "--port", port, "set", "jaw1", "1", "--wait", "0.1")
        assert json.loads(vented.stdout)["left"] == "vented"
        assert hw.regulator.action(Port.JAW1) == Action.OPEN


@pytest.mark.slow
def test_gantry_home_against_a_board_silent_during_g28_exits_in_bounded_time() -> None:
    """The board stops answering once G28 has begun (a 100 mm Z homing, 25 s at 4 mm/s):
    with Marlin's default deadlines the command exits after its missing keep-alives (5 s)
    and two retransmissions (3 s each), not after minutes."""
    far = VirtualMarlinSettings(start_mm=(0.0, 0.0, 100.0), latency_s=0.003)
    with VirtualHardware(gantry=far) as hw:

        def silence_once_homing() -> None:
            while not any(c.command == "G28" for c in hw.gantry.executed):
                time.sleep(0.01)
            hw.inject("gantry.silent")

        threading.Thread(target=silence_once_homing, daemon=True).start()
        t0 = time.monotonic()
        out = grasper("gantry", "--port", hw.ports.gantry, "home")
        elapsed = time.monotonic() - t0
    assert out.returncode == 5, out.stderr
    error = json.loads(out.stderr)
    assert error["error"] == "DeviceTimeout" and "did not answer 'G28'" in error["message"]
    assert error["after"] == ["gantry quick-stopped (M410)"]
    assert elapsed < 15.0
