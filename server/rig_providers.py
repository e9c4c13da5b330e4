"""Where a session's rig comes from, per kind.

- ``sim``: a fresh ``sim.SimRig`` per trial, built for that trial's task (its scene holds
  the object), closed after the trial.
- ``virtual``: per trial, the virtual firmwares on pseudo-terminals in the rig's process
  (``devices.virtual_hardware.VirtualHardware``) acting on a ``sim.virtual_world.SimWorld`` of the
  trial's task, and a ``HardwareRig`` opened on their ports: every byte of the hardware
  path runs against physics. The bring-up controls' rig (``bringup_rig``) is kept open
  between controls, so that jogs accumulate, until a trial acquires the rig, the server
  shuts down or it has been left alone for ``BRINGUP_IDLE_S``.
- ``hardware``: one ``HardwareRig`` on the configured serial ports, opened at start-up and
  kept across trials (homing is slow); reopened if it dropped.

``make_safe`` is the e-stop: it calls ``stop()`` on whatever rig is live now.
"""

from __future__ import annotations

import asyncio
import logging
from dataclasses import replace
from typing import Protocol

from devices.hardware_rig import HardwareRig, HardwareRigSettings
from devices.marlin.virtual import VirtualMarlinSettings
from devices.rig import Rig, RigDescription
from devices.virtual_hardware import VirtualHardware
from server.calibration_store import CalibrationSource, CalibrationStore, paper_calibrations
from server.rig_protocol import RigSpec
from sim.rig import ForceSensing, SimRig
from sim.task import TaskSpec
from sim.virtual_world import SimWorld

log = logging.getLogger(__name__)
BRINGUP_IDLE_S = 300.0
"""A kept virtual bring-up rig is closed after this long without a control or a read."""


class RigProvider(Protocol):
    kind: str
    persistent: bool
    """True when the rig stays open between trials (hardware)."""

    @property
    def description(self) -> RigDescription: ...

    @property
    def connected(self) -> bool: ...

    @property
    def current(self) -> Rig | None:
        """The rig a trial is using now (or the persistent rig), if any."""

    async def open(self) -> None:
        """Open a persistent rig at start-up (no-op for per-trial rigs)."""

    async def acquire(self, task: TaskSpec, *, force_sensing: ForceSensing = "contact") -> Rig:
        """A connected rig ready for a trial of ``task`` (``force_sensing``: simulated rigs)."""

    async def release(self, rig: Rig, *, clean: bool) -> None:
        """After a trial (``clean``: it ended normally): close it unless it is persistent."""

    async def make_safe(self) -> None:
        """E-stop: stop the live rig now."""

    async def close(self) -> None:
        """Shut down: make safe and close everything."""


class _PerTrialProvider:
    """What the per-trial providers share: a fixed description, the live rig, the e-stop."""

    persistent = False

    def __init__(self, description: RigDescription) -> None:
        self._description = description
        self._current: Rig | None = None

    @property
    def description(self) -> RigDescription:
        return self._description

    @property
    def connected(self) -> bool:
        return True

    @property
    def current(self) -> Rig | None:
        return self._current

    async def open(self) -> None:
        return None

    async def make_safe(self) -> None:
        if self._current is not None:
            await self._current.stop()


class SimProvider(_PerTrialProvider):
    """A fresh simulated rig per trial."""

    kind = "sim"

    def __init__(self, calibrations: CalibrationSource = paper_calibrations) -> None:
        super().__init__(SimRig(TaskSpec()).description)
        self._calibrations = calibrations

    async def acquire(self, task: TaskSpec, *, force_sensing: ForceSensing = "contact") -> Rig:
        active = self._calibrations()
        rig = SimRig(task, jaw=active.jaw, muscle=active.muscle, force_sensing=force_sensing)
        await rig.connect()
        self._current = rig
        return rig

    async def release(self, rig: Rig, *, clean: bool) -> None:
        self._current = None
        await rig.close()

    async def close(self) -> None:
        if self._current is not None:
            await self._current.close()
            self._current = None


class VirtualProvider(_PerTrialProvider):
    """Per trial: virtual firmwares on ptys acting on the trial's world, and a HardwareRig."""

    kind = "virtual"

    def __init__(
        self,
        settings: HardwareRigSettings | None = None,
        calibrations: CalibrationSource = paper_calibrations,
    ) -> None:
        self.settings = settings or HardwareRigSettings()
        self._calibrations = calibrations
        s = self.settings
        super().__init__(
            RigDescription(
                kind="virtual",
                name=f"{s.name} (virtual firmwares on pseudo-terminals)",
                workspace=s.workspace,
                max_speed_m_s=s.max_speed_m_s,
                control_period_s=s.control_period_s,
                realtime=True,
                details={"muscle_calibration": s.calibration.profile_id, "world": "sim.SimWorld"},
            )
        )
        self._hardware: VirtualHardware | None = None
        self._world: SimWorld | None = None
        self._kept: HardwareRig | None = None
        self._idle: asyncio.TimerHandle | None = None
        self._idle_close: asyncio.Task[None] | None = None

    async def bringup_rig(self) -> HardwareRig:
        """The kept bring-up rig if it is still usable (not stopped), else a new one."""
        await self._end_idle()
        kept = self._kept
        usable = kept is not None and kept.connected and not kept.gantry.latched
        if kept is not None and usable and kept is self._current:
            return kept
        rig = await self.acquire(TaskSpec())
        assert isinstance(rig, HardwareRig)
        self._kept = rig
        return rig

    def keep(self) -> None:
        """After a bring-up control: leave its rig open, closing it if it stays idle."""
        loop = asyncio.get_running_loop()
        self._idle = loop.call_later(BRINGUP_IDLE_S, self._close_idle)

    def _close_idle(self) -> None:
        self._idle = None
        self._idle_close = asyncio.ensure_future(self._shutdown())

    async def _end_idle(self) -> None:
        """Stop the idle timer, or let an idle close that has begun finish."""
        if self._idle is not None:
            self._idle.cancel()
            self._idle = None
        if self._idle_close is not None:
            await self._idle_close
            self._idle_close = None

    async def acquire(self, task: TaskSpec, *, force_sensing: ForceSensing = "contact") -> Rig:
        await self._end_idle()
        await self._shutdown()  # a kept bring-up rig gives way
        muscle = self._calibrations().muscle
        settings = replace(self.settings, calibration=muscle)
        self._world = SimWorld(task, self.settings.frame, muscle=muscle)
        start_mm = self.settings.frame.to_mm(task.start_position)
        # The virtual board homes to the task's start, so the homing rig begins there.
        board = VirtualMarlinSettings(start_mm=start_mm, home_mm=start_mm, seed=task.seed)
        hardware = VirtualHardware(self._world, gantry=board)
        ports = hardware.start()
        self._hardware = hardware
        rig = HardwareRig.from_ports(
            ports.gantry, ports.regulator, kind="virtual", settings=settings
        )
        self._current = rig
        try:
            await rig.connect()
        except BaseException:
            await self._shutdown()
            raise
        return rig

    async def release(self, rig: Rig, *, clean: bool) -> None:
        await self._shutdown()

    async def _shutdown(self) -> None:
        rig, hardware, world = self._current, self._hardware, self._world
        self._current = self._hardware = self._world = self._kept = None
        try:
            if rig is not None:
                await rig.close()
        finally:
            if hardware is not None:
                hardware.stop()
            if world is not None:
                world.close()

    async def close(self) -> None:
        await self._end_idle()
        await self._shutdown()


class HardwareProvider:
    """The physical rig: opened once, kept across trials, re-homed after an unclean trial."""

    kind = "hardware"
    persistent = True

    def __init__(
        self,
        gantry_port: str,
        regulator_port: str,
        calibrations: CalibrationSource = paper_calibrations,
    ) -> None:
        settings = HardwareRigSettings(calibration=calibrations().muscle)
        self.rig = HardwareRig.from_ports(
            gantry_port, regulator_port, kind="hardware", settings=settings
        )
        self._calibrations = calibrations
        self._needs_reconnect = False

    @property
    def description(self) -> RigDescription:
        return self.rig.description

    @property
    def connected(self) -> bool:
        return self.rig.connected

    @property
    def current(self) -> Rig | None:
        return self.rig

    async def open(self) -> None:
        await self.rig.connect()
        self._needs_reconnect = False

    async def acquire(self, task: TaskSpec, *, force_sensing: ForceSensing = "contact") -> Rig:
        if self._needs_reconnect or not self.rig.connected:
            await self.rig.connect()
            self._needs_reconnect = False
        muscle = self._calibrations().muscle  # the active profile, between trials only
        self.rig.settings = replace(self.rig.settings, calibration=muscle)
        self.rig.regulator.calibration = muscle
        return self.rig

    async def release(self, rig: Rig, *, clean: bool) -> None:
        # After an abort or a failure the gantry was quick-stopped (position lost).
        self._needs_reconnect = not clean

    async def make_safe(self) -> None:
        self._needs_reconnect = True
        await self.rig.stop()

    async def close(self) -> None:
        await self.rig.close()


def build_provider(spec: RigSpec) -> RigProvider:
    """The provider of ``spec.kind``, built in its rig process."""
    active = CalibrationStore(spec.db).active_calibrations
    if spec.kind == "sim":
        return SimProvider(active)
    if spec.kind == "virtual":
        return VirtualProvider(calibrations=active)
    if spec.kind == "hardware":
        assert spec.gantry_port and spec.regulator_port  # checked by the settings
        return HardwareProvider(spec.gantry_port, spec.regulator_port, active)
    raise ValueError(f"unknown rig kind {spec.kind!r}")
