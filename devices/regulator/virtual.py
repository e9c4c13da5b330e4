"""A virtual four-port pressure regulator ("SoftGrasperController") on a pseudo-terminal.

It speaks the binary frames of SPEC section 6: a ready text frame when the host opens the
port, then one pressure frame after every valid command. Each port's air follows a
lag toward what its valves connect it to (supply, vacuum, atmosphere or the set-point),
the simulation's own (``devices.regulator.chamber``: a first-order lag with a flow cap); a
held port keeps its air. A jaw's reported pressure is the cavity
pressure the world models for its air (``VirtualWorld.jaw_pressures``: the simulation
compresses the closed cavity); a world that models no cavity gives the air pressure plus
the rise its contact force causes through the inverse of the force proxy
(``ForceProxy.pressure_for`` with the held air as baseline). Seeded sensor noise is added.

Action START (3) is not specified beyond its name; here it resumes tracking the port's last
set-point.

Faults (``faults.inject(name, value)``): counted ``garbage`` (noise before the next
replies), ``partial`` (the next replies are cut short), ``disconnect``; persistent
``stuck_valve``, ``leak``, ``sensor_dropout``, ``over_pressure`` (the port reads
``over_pressure_psig`` whatever its air) whose value is a port name or number, and
``silent`` (no more replies; commands are still executed).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, field, replace

from devices.calibration import ForceProxy
from devices.regulator.chamber import JAW_LAG, MUSCLE_LAG, LagParameters
from devices.regulator.protocol import (
    JAWS,
    Action,
    CommandDecoder,
    Port,
    RegulatorCommand,
    encode_pressures,
    encode_text,
    port_of,
)
from devices.serial.pty import FaultSwitches, PtyEndpoint
from devices.world import VirtualWorld


@dataclass(frozen=True, slots=True)
class VirtualRegulatorSettings:
    supply_psig: float = 15.0
    vacuum_psig: float = -5.0
    muscle_lag: LagParameters = MUSCLE_LAG
    jaw_lag: LagParameters = JAW_LAG
    muscle_tolerance_psig: float = 0.1
    jaw_tolerance_psig: float = 0.05
    noise_psig: float = 0.004
    leak_tau_s: float = 2.0
    latency_s: float = 0.004
    over_pressure_psig: float = 20.0
    banner: str = "SoftGrasperController ready"
    force_proxy: ForceProxy = field(default_factory=ForceProxy)
    seed: int = 0


@dataclass(frozen=True, slots=True)
class ExecutedFrame:
    command: RegulatorCommand
    t: float


@dataclass(slots=True)
class _PortState:
    pressure: float = 0.0
    action: Action = Action.HOLD
    setpoint: float = 0.0


class VirtualRegulator:
    def __init__(
        self, settings: VirtualRegulatorSettings | None = None, world: VirtualWorld | None = None
    ) -> None:
        self.settings = settings or VirtualRegulatorSettings()
        self.world = world
        self.endpoint = PtyEndpoint()
        self.faults = FaultSwitches(
            counted=("garbage", "partial", "disconnect"),
            persistent=("stuck_valve", "leak", "sensor_dropout", "over_pressure", "silent"),
        )
        self.executed: list[ExecutedFrame] = []
        self._rng = random.Random(self.settings.seed)
        self._decoder = CommandDecoder()
        self._ports = [_PortState() for _ in Port]
        self._replies: list[float] = []
        self._banner_at: float | None = None
        self._last = 0.0

    @property
    def path(self) -> str:
        return self.endpoint.path

    def air_pressure(self, port: Port) -> float:
        return self._ports[port].pressure

    def action(self, port: Port) -> Action:
        return self._ports[port].action

    def tick(self, now: float) -> None:
        dt, self._last = max(0.0, now - self._last) if self._last else 0.0, now
        self._integrate(dt)
        if self.world is not None:
            self.world.set_muscle_pressure(self._ports[Port.MUSCLE].pressure)
        if not self.endpoint.plugged:
            return
        if self.faults.take("disconnect"):
            self.endpoint.unplug()
            return
        self.endpoint.poll_host()
        data = self.endpoint.read()
        if self.endpoint.take_open():
            self._replies.clear()
            self._banner_at = now + 0.05
        if self._banner_at is not None and now >= self._banner_at:
            self._banner_at = None
            if self.settings.banner:
                self.endpoint.write(encode_text(self.settings.banner))
        if data:
            for command in self._decoder.feed(data):
                self._execute(command, now)
        while self._replies and self._replies[0] <= now:
            self._replies.pop(0)
            self._reply()

    def next_wake(self, now: float) -> float:
        times = [now + 0.02]
        if self._replies:
            times.append(self._replies[0])
        if self._banner_at is not None:
            times.append(self._banner_at)
        return min(times)

    def _execute(self, command: RegulatorCommand, now: float) -> None:
        self.executed.append(ExecutedFrame(command, now))
        stuck = self._faulty_port("stuck_valve")
        for port in Port:
            action = command.actions[port]
            if action == Action.IGNORE or port == stuck:
                continue
            state = self._ports[port]
            setpoint = command.setpoint(port)
            if setpoint is not None:
                state.setpoint = setpoint
            state.action = Action.INFLATE_AND_MODULATE if action == Action.START else action
        self._replies.append(now + self.settings.latency_s)

    def _integrate(self, dt: float) -> None:
        if dt <= 0:
            return
        s = self.settings
        leak = self._faulty_port("leak")
        for port, state in zip(Port, self._ports, strict=True):
            lag = s.muscle_lag if port == Port.MUSCLE else s.jaw_lag
            tolerance = s.muscle_tolerance_psig if port == Port.MUSCLE else s.jaw_tolerance_psig
            goal: float | None = {
                Action.INFLATE: s.supply_psig,
                Action.VACUUM: s.vacuum_psig,
                Action.OPEN: 0.0,
                Action.INFLATE_AND_STOP: state.setpoint,
                Action.INFLATE_AND_MODULATE: state.setpoint,
            }.get(state.action)
            if goal is None:
                if port == leak:
                    state.pressure *= math.exp(-dt / s.leak_tau_s)
                continue
            state.pressure = lag.approach(state.pressure, goal, dt)
            if (
                state.action == Action.INFLATE_AND_STOP
                and abs(state.pressure - goal) <= tolerance / 2
            ):
                state.action = Action.HOLD

    def _reported(self) -> tuple[float, float, float, float]:
        s = self.settings
        j1, j2, j3 = (self._ports[jaw].pressure for jaw in JAWS)
        air = (j1, j2, j3)
        cavity = self.world.jaw_pressures(air) if self.world is not None else None
        values = [self._ports[Port.MUSCLE].pressure]
        if cavity is not None:
            values.extend(cavity)
        else:
            forces = self.world.jaw_forces() if self.world is not None else (0.0, 0.0, 0.0)
            for held, force in zip(air, forces, strict=True):
                values.append(replace(s.force_proxy, baseline_psig=held).pressure_for(force))
        noisy = [v + self._rng.gauss(0.0, s.noise_psig) for v in values]
        dropout = self._faulty_port("sensor_dropout")
        if dropout is not None:
            noisy[dropout] = math.nan
        high = self._faulty_port("over_pressure")
        if high is not None:
            noisy[high] = s.over_pressure_psig
        return (noisy[0], noisy[1], noisy[2], noisy[3])

    def _reply(self) -> None:
        if self.faults.get("silent"):
            return
        frame = encode_pressures(self._reported())
        if self.faults.take("partial"):
            frame = frame[: self._rng.randint(3, len(frame) - 1)]
        if self.faults.take("garbage"):
            noise = bytes(self._rng.randrange(256) for _ in range(self._rng.randint(3, 24)))
            frame = noise + b">!" + noise[:3] + frame
        self.endpoint.write(frame)

    def _faulty_port(self, name: str) -> Port | None:
        value = self.faults.get(name)
        return None if value is None else port_of(value)
