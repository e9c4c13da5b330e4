"""A trial's summary, accumulated step by step: phases with times, durations, max forces.

What only the episode runner knows is taken from its result: whether the object was
crushed, its permanent deformation (mm) and the grasp attempts made (``regrasp``).

Built incrementally in the control loop (O(1) per step) so that finishing a trial never
re-reads its steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from server.pacing import DeadlinePacer
from sim.episode import EpisodeResult
from sim.phases import phase_name, roman


@dataclass
class PhaseSpan:
    phase: int
    start_t: float
    end_t: float

    def as_dict(self) -> dict[str, Any]:
        return {
            "phase": self.phase,
            "roman": roman(self.phase),
            "name": phase_name(self.phase),
            "start_t": self.start_t,
            "end_t": self.end_t,
            "duration_s": self.end_t - self.start_t,
        }


@dataclass
class SummaryBuilder:
    steps: int = 0
    first_t: float | None = None
    last_t: float = 0.0
    spans: list[PhaseSpan] = field(default_factory=list)
    max_forces: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    max_total_force: float = 0.0
    max_muscle_pressure: float = 0.0

    def add(
        self, t: float, phase: int, forces: tuple[float, float, float], p_muscle: float
    ) -> None:
        self.steps += 1
        if self.first_t is None:
            self.first_t = t
        self.last_t = t
        if self.spans and self.spans[-1].phase == phase:
            self.spans[-1].end_t = t
        else:
            if self.spans:
                self.spans[-1].end_t = t
            self.spans.append(PhaseSpan(phase, t, t))
        for i, f in enumerate(forces):
            if f > self.max_forces[i]:
                self.max_forces[i] = f
        self.max_total_force = max(self.max_total_force, sum(forces))
        self.max_muscle_pressure = max(self.max_muscle_pressure, p_muscle)

    def result(
        self,
        *,
        success: bool,
        pacer: DeadlinePacer | None,
        episode: EpisodeResult | None = None,
    ) -> dict[str, Any]:
        """The summary; ``episode`` adds what only the runner saw (the final phase IX)."""
        final_phase = self.spans[-1].phase if self.spans else None
        end_t = self.last_t
        if episode is not None and episode.phases:
            final_phase = episode.phases[-1].phase
            end_t = max(end_t, episode.sim_time_s)
            if final_phase != (self.spans[-1].phase if self.spans else None):
                self.spans.append(PhaseSpan(final_phase, end_t, end_t))
        return {
            "success": success,
            "steps": self.steps,
            "duration_s": end_t - (self.first_t or 0.0) if self.steps else 0.0,
            "final_phase": final_phase,
            "final_object_position": (
                list(episode.final_object_position)
                if episode is not None and episode.final_object_position is not None
                else None
            ),
            "wall_time_s": episode.wall_time_s if episode is not None else None,
            "crushed": episode.crushed if episode is not None else False,
            "deformation_mm": episode.deformation_mm if episode is not None else 0.0,
            "attempts": episode.attempts if episode is not None else 1,
            "phases": [span.as_dict() for span in self.spans],
            "max_forces_n": list(self.max_forces),
            "max_total_force_n": self.max_total_force,
            "max_muscle_pressure_psig": self.max_muscle_pressure,
            "overruns": pacer.overruns if pacer else 0,
            "p50_period_error_ms": pacer.error_ms(0.5) if pacer else None,
            "p99_period_error_ms": pacer.error_ms(0.99) if pacer else None,
            "max_period_error_ms": pacer.error_ms(1.0) if pacer else None,
        }
