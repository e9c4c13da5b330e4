"""The virtual hardware: both virtual firmwares and the world they act on, on one thread.

One thread serves the two pseudo-terminals and steps the world at a fixed physics rate in
real time, so a PyBullet-backed world is only ever touched by one thread and the host
side (any asyncio loop, any process) sees real serial ports with real timing.

Use it as a context manager or with ``start``/``stop``::

    with VirtualHardware() as hw:
        rig = HardwareRig.from_ports(hw.ports.gantry, hw.ports.regulator, kind="virtual")

``inject("gantry.drop_ok=2")`` arms a fault at run time (each twin's ``faults.names``
lists its own).
"""

from __future__ import annotations

import select
import threading
import time
from dataclasses import dataclass
from types import TracebackType

from devices.errors import ConfigurationError, DeviceError
from devices.marlin.virtual import VirtualMarlin, VirtualMarlinSettings
from devices.regulator.protocol import port_of
from devices.regulator.virtual import VirtualRegulator, VirtualRegulatorSettings
from devices.world import EmptyWorld, VirtualWorld

PORT_FAULTS = ("stuck_valve", "leak", "sensor_dropout", "over_pressure")
"""Persistent faults whose value names a regulator port (``regulator.leak=jaw2``)."""
FLAG_FAULTS = ("silent", "busy_forever")
"""Persistent faults without a value (``gantry.silent``)."""
DRIP_MS = 5.0
"""Default spacing of ``gantry.drip`` bytes (``gantry.drip=20`` sets 20 ms)."""


@dataclass(frozen=True, slots=True)
class VirtualPorts:
    gantry: str
    regulator: str

    def as_dict(self) -> dict[str, str]:
        return {"gantry": self.gantry, "regulator": self.regulator}


class VirtualHardware:
    def __init__(
        self,
        world: VirtualWorld | None = None,
        *,
        gantry: VirtualMarlinSettings | None = None,
        regulator: VirtualRegulatorSettings | None = None,
        world_dt: float = 1.0 / 240.0,
        max_catch_up_steps: int = 24,
    ) -> None:
        self.world: VirtualWorld = world if world is not None else EmptyWorld()
        self.gantry = VirtualMarlin(gantry, self.world)
        self.regulator = VirtualRegulator(regulator, self.world)
        self.world_dt = world_dt
        self.max_catch_up_steps = max_catch_up_steps
        self.ports = VirtualPorts(self.gantry.path, self.regulator.path)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None
        """What stopped the thread, if it crashed (it also re-raises from ``stop``)."""

    def __enter__(self) -> VirtualHardware:
        self.start()
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.stop()

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> VirtualPorts:
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="virtual-hardware", daemon=True)
            self._thread.start()
        return self.ports

    def stop(self) -> None:
        self._stop.set()
        thread, self._thread = self._thread, None
        if thread is not None:
            thread.join(timeout=5.0)
        self.gantry.endpoint.unplug()
        self.regulator.endpoint.unplug()
        if self.error is not None:
            raise DeviceError(f"the virtual hardware thread crashed: {self.error!r}")

    def inject(self, spec: str) -> None:
        """Arm a fault: ``device.fault`` or ``device.fault=value`` (a count; a port for the
        regulator's port faults; milliseconds for ``drip``); ``device.clear`` / ``clear``
        disarm."""
        spec = spec.strip()
        if spec == "clear":
            self.gantry.faults.clear()
            self.regulator.faults.clear()
            return
        name, _, value = spec.partition("=")
        device, _, fault = name.partition(".")
        twins = {"gantry": self.gantry.faults, "regulator": self.regulator.faults}
        if device not in twins:
            raise ConfigurationError(f"unknown device {device!r} in fault {spec!r}")
        switches = twins[device]
        if fault == "clear":
            switches.clear()
            return
        if fault not in switches.names:
            raise ConfigurationError(
                f"unknown fault {fault!r} for {device}; known: {', '.join(switches.names)}"
            )
        if fault in FLAG_FAULTS:
            if value:
                raise ConfigurationError(f"fault {name!r} takes no value, got {value!r}")
            switches.inject(fault, True)
        elif fault == "drip":
            try:
                interval = float(value) if value else DRIP_MS
            except ValueError as exc:
                raise ConfigurationError(f"fault {spec!r} needs milliseconds") from exc
            if not 0 < interval <= 1000:
                raise ConfigurationError(f"fault {spec!r}: drip must be 0..1000 ms")
            switches.inject(fault, interval)
        elif fault in PORT_FAULTS:
            if not value:
                raise ConfigurationError(f"fault {spec!r} needs a port, e.g. {name}=jaw2")
            try:
                switches.inject(fault, port_of(value).name.lower())
            except (KeyError, ValueError) as exc:
                raise ConfigurationError(f"unknown port {value!r} in fault {spec!r}") from exc
        else:
            try:
                switches.inject(fault, int(value) if value else 1)
            except ValueError as exc:
                raise ConfigurationError(f"fault {spec!r} needs an integer count") from exc

    def _run(self) -> None:
        try:
            start = time.monotonic()
            world_time = 0.0
            while not self._stop.is_set():
                now = time.monotonic()
                self.gantry.tick(now)
                self.regulator.tick(now)
                steps = 0
                while world_time + self.world_dt <= now - start:
                    world_time += self.world_dt
                    steps += 1
                    if steps <= self.max_catch_up_steps:
                        self.world.step(self.world_dt)
                wake = min(
                    self.gantry.next_wake(now),
                    self.regulator.next_wake(now),
                    start + world_time + self.world_dt,
                )
                self._wait(max(0.0, wake - time.monotonic()))
        except BaseException as exc:  # the thread must report, not die silently
            self.error = exc

    def _wait(self, timeout: float) -> None:
        fds = [
            e.fd
            for e in (self.gantry.endpoint, self.regulator.endpoint)
            if e.fd is not None and e.host_open
        ]
        if fds:
            select.select(fds, [], [], timeout)
        else:
            time.sleep(timeout)
