"""Pneumatic watchdogs: judge every regulator reading of a running rig, whatever was commanded.

The regulator driver enforces set-point limits before sending; these watch what the ports
actually do, so a failing valve, sensor or tube stops the trial:

* **Over-pressure**: a port reading above its maximum for ``over_pressure_s`` (a muscle
  reading 20 psig against a 12 psig limit, whatever its set-point). The port is vented.
* **Leak**: a held jaw whose pressure falls faster than ``leak_rate_psi_s`` (measured over
  ``leak_window_s``) once it reads ``leak_band_psig`` below its held pressure, or that reads
  more than ``leak_tolerance_psig`` below it at any rate. Only a drop below the held
  pressure counts: a jaw released from a squeeze falls fast, but back to its held air.
* **Stuck valve**: a port with a set-point that neither reaches it (within
  ``setpoint_tolerance_psig``) nor moves toward it by ``min_progress_psig`` for
  ``stuck_valve_s``.

(Regulator dropout, no frame within a timeout, is the driver's and the rig's deadline.)
Each fault is a ``PneumaticFault`` naming the port and what was read; ``ports`` lists the
ports to vent besides the muscle. Pure: readings and times in, faults out.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

from devices.errors import ConfigurationError, PneumaticFault
from devices.regulator.driver import Pressures
from devices.regulator.protocol import JAWS, Port


@dataclass(frozen=True, slots=True)
class WatchdogSettings:
    muscle_max_reading_psig: float = 12.5
    """The muscle's set-point limit (12 psig) plus room for sensor noise."""
    jaw_max_reading_psig: float = 10.0
    """A held jaw (1 psig) squeezed with about 44 N through the 5 N/psig proxy (the cube's
    grasp reaches about 5.7 psig, 22 N)."""
    over_pressure_s: float = 0.3
    leak_tolerance_psig: float = 0.3
    leak_rate_psi_s: float = 0.1
    leak_window_s: float = 0.5
    leak_band_psig: float = 0.05
    """Ten times the regulator's sensor noise (about 0.004 psi): below it, no rate is judged."""
    stuck_valve_s: float = 2.0
    setpoint_tolerance_psig: float = 0.3
    min_progress_psig: float = 0.1

    def __post_init__(self) -> None:
        values = (
            self.muscle_max_reading_psig,
            self.jaw_max_reading_psig,
            self.over_pressure_s,
            self.leak_tolerance_psig,
            self.leak_rate_psi_s,
            self.leak_window_s,
            self.leak_band_psig,
            self.stuck_valve_s,
            self.setpoint_tolerance_psig,
            self.min_progress_psig,
        )
        if not all(v > 0 for v in values):
            raise ConfigurationError(f"watchdog limits and times must be positive: {self}")

    def max_reading(self, port: Port) -> float:
        return self.muscle_max_reading_psig if port == Port.MUSCLE else self.jaw_max_reading_psig


@dataclass(slots=True)
class _Held:
    psig: float
    recent: deque[tuple[float, float]] = field(default_factory=deque)
    """``(time, reading)`` within the leak window, oldest first."""

    def decay_rate(self, now: float, p: float, window_s: float) -> float | None:
        """psi/s lost over the window (None until readings span half of it)."""
        self.recent.append((now, p))
        while len(self.recent) > 2 and self.recent[1][0] <= now - window_s:
            self.recent.popleft()
        t_old, p_old = self.recent[0]
        return (p_old - p) / (now - t_old) if now - t_old >= window_s / 2 else None


@dataclass(slots=True)
class _Progress:
    setpoint: float
    since: float | None = None
    pressure: float | None = None


class PneumaticWatchdogs:
    def __init__(self, settings: WatchdogSettings | None = None) -> None:
        self.settings = settings or WatchdogSettings()
        self._held: dict[Port, _Held] = {}
        self._high_since: dict[Port, float] = {}
        self._progress: dict[Port, _Progress] = {}

    def reset(self) -> None:
        """Forget everything (a new connection)."""
        self._held.clear()
        self._high_since.clear()
        self._progress.clear()

    def hold_jaws(self, held_psig: tuple[float, float, float]) -> None:
        """The jaws are held (or regulated) at these pressures: a drop below them is a leak."""
        self._held = {jaw: _Held(p) for jaw, p in zip(JAWS, held_psig, strict=True)}

    def set_point(self, port: Port, psig: float) -> None:
        """``port`` now regulates toward ``psig`` (its progress is judged from here on)."""
        tracked = self._progress.get(port)
        if tracked is None:
            self._progress[port] = _Progress(psig)
        else:
            tracked.setpoint = psig

    def stop_regulating(self) -> None:
        """The set-points no longer apply (the rig stopped): judge no more progress."""
        self._progress.clear()

    def check(self, reading: Pressures, now: float) -> None:
        """Raise ``PneumaticFault`` for the first port that misbehaves."""
        for port in Port:
            self._check_over_pressure(port, reading.of(port), now)
        for jaw, held in self._held.items():
            self._check_leak(jaw, held, reading.of(jaw), now)
        for port, tracked in self._progress.items():
            self._check_progress(port, tracked, reading.of(port), now)

    def _check_leak(self, jaw: Port, held: _Held, p: float, now: float) -> None:
        s = self.settings
        rate = held.decay_rate(now, p, s.leak_window_s)
        drop = held.psig - p
        fast = rate is not None and rate > s.leak_rate_psi_s and drop > s.leak_band_psig
        if fast or drop > s.leak_tolerance_psig:
            falling = "" if rate is None else f", falling {rate:.2f} psi/s"
            raise PneumaticFault(
                f"{jaw.name} leaks: {p:.3f} psig while held at {held.psig:.3f} psig{falling}"
                f" (limits {s.leak_rate_psi_s:.2f} psi/s, {s.leak_tolerance_psig:.2f} psig)",
                ports=(jaw,),
            )

    def _check_over_pressure(self, port: Port, p: float, now: float) -> None:
        limit = self.settings.max_reading(port)
        if p <= limit:
            self._high_since.pop(port, None)
            return
        since = self._high_since.setdefault(port, now)
        if now - since >= self.settings.over_pressure_s:
            raise PneumaticFault(
                f"{port.name} over-pressure: read {p:.2f} psig, above its {limit:.2f} psig"
                f" limit for {now - since:.2f} s; {port.name} vented",
                ports=(port,),
            )

    def _check_progress(self, port: Port, tracked: _Progress, p: float, now: float) -> None:
        s = self.settings
        error = tracked.setpoint - p
        reached = abs(error) <= s.setpoint_tolerance_psig
        if tracked.since is None or tracked.pressure is None or reached:
            tracked.since, tracked.pressure = now, p
            return
        toward = (p - tracked.pressure) * (1.0 if error > 0 else -1.0)
        if toward >= s.min_progress_psig:
            tracked.since, tracked.pressure = now, p
        elif now - tracked.since >= s.stuck_valve_s:
            raise PneumaticFault(
                f"{port.name} valve stuck: {p:.2f} psig against a {tracked.setpoint:.2f} psig"
                f" set-point, no progress in {now - tracked.since:.1f} s",
                ports=(port,),
            )
