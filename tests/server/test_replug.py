"""USB unplug and replug with a real ``grasper serve --rig hardware`` on the ports of
``grasper virtual-rig`` run as its own process, named by symlinks as udev names real boards.

Unplugging is killing the firmwares' process (its pseudo-terminals hang up) and removing
the symlinks (udev removes a board's symlink when the device goes); replugging is a new
process on new pseudo-terminals with the symlinks pointed at them. The server notices,
reports the rig disconnected, retries with backoff and reconnects without a restart.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest
from pydantic import ValidationError

from harness.server_process import ServerProcess
from server.settings import ServerSettings
from tests.server.hardware_process import Firmwares


@pytest.fixture
def boards() -> Iterator[list[Firmwares]]:
    started: list[Firmwares] = []
    yield started
    for firmwares in started:
        if firmwares.process.poll() is None:
            firmwares.stop()


def point(links: dict[str, Path], targets: dict[str, str]) -> None:
    """What udev does when a board appears: (re)create its symlink."""
    for name, link in links.items():
        link.unlink(missing_ok=True)
        link.symlink_to(targets[name])


def hardware_rig(c: httpx.Client) -> dict[str, Any]:
    return {r["kind"]: r for r in c.get("/rig").json()["rigs"]}["hardware"]


def wait_for(what: str, check: Callable[[], bool], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not check():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.2)


def events(c: httpx.Client) -> list[dict[str, Any]]:
    return list(c.get("/rig/hardware/status").json()["recent_events"])


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_an_unplugged_rig_is_reported_and_reconnected_with_backoff_when_it_is_back(
    tmp_path: Path, boards: list[Firmwares]
) -> None:
    links = {"gantry": tmp_path / "grasper-gantry", "regulator": tmp_path / "grasper-regulator"}
    boards.append(Firmwares())
    point(links, boards[0].ports)
    server = ServerProcess(
        tmp_path / "log.sqlite",
        "--rig",
        "hardware",
        "--gantry",
        str(links["gantry"]),
        "--regulator",
        str(links["regulator"]),
    ).start()
    try:
        with server.client() as c:
            wait_for("the start-up connect", lambda: hardware_rig(c)["connected"], 60)

            boards[0].stop()  # unplugged: its ptys vanish
            for link in links.values():
                link.unlink()
            boards.append(Firmwares())  # the board that will be plugged in: new ptys
            wait_for("the unplug", lambda: not hardware_rig(c)["connected"], 10)
            wait_for("the unplugged event", lambda: events(c)[0]["kind"] == "unplugged", 10)
            rig = hardware_rig(c)
            assert "grasper-gantry and the regulator port" in rig["last_error"], rig
            assert "grasper-regulator vanished" in rig["last_error"], rig
            refused = c.post("/trials", json={"rig": "hardware"})
            assert refused.status_code == 409, refused.text

            # Something that is not the board appears first: the attempt fails, and backs off.
            impostor = tmp_path / "not-a-tty"
            impostor.write_text("")
            point(links, {"gantry": str(impostor), "regulator": str(impostor)})
            wait_for("a failed attempt", lambda: events(c)[0]["kind"] == "reconnect_failed", 15)
            failed = events(c)[0]["detail"]
            assert "attempt 1" in failed and "not a serial device" in failed
            assert "next in 2 s" in failed

            point(links, boards[1].ports)  # replugged: new pseudo-terminals, the same names
            wait_for("the reconnect", lambda: events(c)[0]["kind"] == "reconnected", 60)
            assert hardware_rig(c)["connected"]
            # the watcher's own events, newest first (connections and faults come between)
            replug = ("reconnected", "reconnect_failed", "unplugged", "estop")
            kinds = [e["kind"] for e in events(c) if e["kind"] in replug]
            assert kinds[0] == "reconnected" and kinds[-2:] == ["unplugged", "estop"], kinds
            assert set(kinds[1:-2]) == {"reconnect_failed"}, kinds
            assert "connected" in [e["kind"] for e in events(c)]  # the board's dialect again
            assert "grasper-gantry" in events(c)[0]["detail"]
            assert hardware_rig(c)["last_error"] is None

            trial = c.post("/trials", json={"rig": "hardware"})
            assert trial.status_code == 201, trial.text
            trial_id = trial.json()["id"]
            wait_for(
                "the trial's first steps",
                lambda: len(c.get(f"/trials/{trial_id}/steps").json()["steps"]) >= 3,
                30,
            )
            c.post(f"/trials/{trial_id}/abort")
    finally:
        server.stop()


@pytest.mark.slow
@pytest.mark.timeout(180)
def test_a_board_reset_mid_trial_ends_it_naming_the_reset_and_the_rig_rehomes(
    tmp_path: Path, boards: list[Firmwares]
) -> None:
    boards.append(Firmwares())
    ports = boards[0].ports
    server = ServerProcess(
        tmp_path / "log.sqlite",
        *("--rig", "hardware", "--gantry", ports["gantry"], "--regulator", ports["regulator"]),
    ).start()
    try:
        with server.client() as c:
            wait_for("the start-up connect", lambda: hardware_rig(c)["connected"], 60)
            trial_id = c.post("/trials", json={"rig": "hardware"}).json()["id"]
            wait_for(
                "the trial's first steps",
                lambda: len(c.get(f"/trials/{trial_id}/steps").json()["steps"]) >= 3,
                30,
            )
            boards[0].arm("gantry.board_reset")
            wait_for(
                "the trial's end",
                lambda: c.get(f"/trials/{trial_id}").json()["status"] != "running",
                20,
            )
            ended = c.get(f"/trials/{trial_id}").json()
            assert ended["status"] == "failed", ended
            assert ended["reason"].startswith(f"BoardReset: the gantry on {ports['gantry']} reset")
            assert not hardware_rig(c)["connected"]
            back = c.post("/rig/hardware/reconnect", timeout=60)  # homes before anything moves
            assert back.status_code == 200 and back.json()["connected"], back.text
    finally:
        server.stop()


def test_settings_take_a_port_by_usb_serial_number() -> None:
    s = ServerSettings(rig="hardware", gantry_port="serial:ABC123", regulator_port="/dev/ttyACM0")
    assert s.gantry_port == "serial:ABC123"
    with pytest.raises(ValidationError, match="names no USB serial number"):
        ServerSettings(rig="hardware", gantry_port="serial:", regulator_port="/dev/ttyACM0")
