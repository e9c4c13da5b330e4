"""What an experiment is: its episodes, seed, random ranges and run settings, validated.

``ExperimentConfig.from_dict`` is the one entry for untrusted input (REST bodies, the CLI,
a stored row); it raises ``InvalidExperiment`` naming the field. The ranges are checked
against what the simulated rig accepts, so that every task the sweep draws validates:
masses in (0, 5] kg, friction in [0, 2], the lowest target inside the gantry's reach and
the highest start (platform + pedestal + half the tallest object + hover + 1 cm) below
z = 0.
The grasp settings (``experiments.grasp_settings``) are part of the configuration: the
grasp mode and its parameters, the force sensing, the controller version with its weights'
sha256 (fixed when the experiment is created, checked on resume and by every worker) and
the harm settings (a crush force range drawn per episode, a yield force).
``provenance()`` is what is stored beside it: the calibration profiles the simulation
uses and the software version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

from devices.calibration import JawCalibration, MuscleCalibration
from devices.rig import DEFAULT_WORKSPACE
from experiments.errors import InvalidExperiment
from experiments.grasp_settings import GRASP_FIELDS, GraspSettings
from sim.geometry import DEFAULT_RANGE, HOVER_HEIGHT_M
from sim.sweep import DEFAULT_RANGES, START_RISE_M, SweepRanges, episode_seeds

MAX_EPISODES = 1_000_000
MAX_SEED = 2**63 - 1
MAX_MASS_KG = 5.0
MAX_FRICTION = 2.0
MAX_EPISODE_TIME_S = 3600.0
SHAPE_NAMES = ("box", "cylinder", "sphere")
KNOWN_FIELDS = {"episodes", "seed", "ranges", "pneumatics", "max_time_s", *GRASP_FIELDS}


def _span(
    name: str, value: Any, lo: float, hi: float, *, open_lo: bool = False
) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in value)
    except (TypeError, ValueError):
        raise InvalidExperiment(f"ranges.{name}", f"must be [low, high], got {value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b)) or a > b:
        raise InvalidExperiment(
            f"ranges.{name}", f"must be finite with low <= high, got [{a}, {b}]"
        )
    if (a <= lo if open_lo else a < lo) or b > hi:
        bound = "(" if open_lo else "["
        raise InvalidExperiment(
            f"ranges.{name}",
            f"[{a}, {b}] is outside what the simulation supports, {bound}{lo}, {hi}]",
        )
    return a, b


def _ranges(data: Any) -> SweepRanges:
    if not isinstance(data, dict):
        raise InvalidExperiment("ranges", f"must be an object, got {data!r}")
    unknown = set(data) - set(DEFAULT_RANGES.to_dict())
    if unknown:
        raise InvalidExperiment("ranges", f"unknown ranges: {', '.join(sorted(unknown))}")
    d = DEFAULT_RANGES
    ws = DEFAULT_WORKSPACE
    top_half_m = (DEFAULT_RANGE.max_height_mm - 1.0) / 2000
    bottom_m = (DEFAULT_RANGE.min_height_mm + 1.0) / 1000
    platform = _span(
        "platform_z_m", data.get("platform_z_m", d.platform_z_m), ws.lower[2] - bottom_m / 2, 0.0
    )
    pedestal = _span("pedestal_m", data.get("pedestal_m", d.pedestal_m), 0.0, 0.1)
    highest = platform[1] + pedestal[1] + top_half_m + HOVER_HEIGHT_M + START_RISE_M
    if highest > ws.upper[2]:
        raise InvalidExperiment(
            "ranges.platform_z_m",
            f"the highest start would be z = {highest:.3f} m, above the gantry's reach"
            f" ({ws.upper[2]} m): lower the platform or the pedestal range",
        )
    shapes = data.get("shapes", list(d.shapes))
    if (
        not isinstance(shapes, list | tuple)
        or not shapes
        or any(s not in SHAPE_NAMES for s in shapes)
        or len(set(shapes)) != len(shapes)
    ):
        raise InvalidExperiment(
            "ranges.shapes",
            f"must be distinct names among {', '.join(SHAPE_NAMES)}, got {shapes!r}",
        )
    return SweepRanges(
        mass_kg=_span("mass_kg", data.get("mass_kg", d.mass_kg), 0.0, MAX_MASS_KG, open_lo=True),
        friction=_span("friction", data.get("friction", d.friction), 0.0, MAX_FRICTION),
        platform_z_m=platform,
        pedestal_m=pedestal,
        shapes=tuple(shapes),
    )


def _integer(name: str, value: Any, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise InvalidExperiment(name, f"must be an integer, got {value!r}")
    if not lo <= value <= hi:
        raise InvalidExperiment(name, f"must be within [{lo}, {hi}], got {value}")
    return int(value)


@dataclass(frozen=True, slots=True)
class ExperimentConfig:
    episodes: int
    seed: int = 0
    ranges: SweepRanges = field(default=DEFAULT_RANGES)
    pneumatics: bool = True
    max_time_s: float = 120.0
    grasp: GraspSettings = field(default_factory=GraspSettings)

    @classmethod
    def from_dict(cls, data: Any) -> ExperimentConfig:
        """A validated configuration; ``InvalidExperiment`` names the field at fault."""
        if not isinstance(data, dict):
            raise InvalidExperiment("body", "an experiment is a JSON object")
        unknown = set(data) - KNOWN_FIELDS
        if unknown:
            raise InvalidExperiment("body", f"unknown fields: {', '.join(sorted(unknown))}")
        if "episodes" not in data:
            raise InvalidExperiment("episodes", "required (the number of episodes)")
        max_time = data.get("max_time_s", 120.0)
        if isinstance(max_time, bool) or not isinstance(max_time, int | float):
            raise InvalidExperiment("max_time_s", f"must be a number of seconds, got {max_time!r}")
        if not (math.isfinite(max_time) and 0 < max_time <= MAX_EPISODE_TIME_S):
            raise InvalidExperiment("max_time_s", f"must be within (0, {MAX_EPISODE_TIME_S}] s")
        pneumatics = data.get("pneumatics", True)
        if not isinstance(pneumatics, bool):
            raise InvalidExperiment("pneumatics", f"must be true or false, got {pneumatics!r}")
        return cls(
            episodes=_integer("episodes", data["episodes"], 1, MAX_EPISODES),
            seed=_integer("seed", data.get("seed", 0), 0, MAX_SEED),
            ranges=_ranges(data.get("ranges", {})),
            pneumatics=pneumatics,
            max_time_s=float(max_time),
            grasp=GraspSettings.from_dict(data),
        )

    def to_dict(self) -> dict[str, Any]:
        return {
            "episodes": self.episodes,
            "seed": self.seed,
            "ranges": self.ranges.to_dict(),
            "pneumatics": self.pneumatics,
            "max_time_s": self.max_time_s,
            **self.grasp.to_dict(),
        }

    def seeds(self) -> list[int]:
        """Episode ``i``'s task seed is ``seeds()[i]``."""
        return episode_seeds(self.seed, self.episodes)


def software_version() -> str:
    try:
        return metadata.version("sns-grasper")
    except metadata.PackageNotFoundError:
        return "unknown"


def provenance(config: ExperimentConfig) -> dict[str, Any]:
    """Controller version, calibration profiles and software version of an experiment."""
    return {
        "controller": config.grasp.controller_dict(),
        "calibration": {
            "jaw": JawCalibration().profile_id,
            "muscle": MuscleCalibration().profile_id,
        },
        "software_version": software_version(),
    }
