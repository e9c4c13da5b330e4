"""What a phase still lacked when an episode ran out of time, in words and numbers.

Each phase I-VIII ends on one condition of the controller's detectors (docs/controller.md,
"Command layer"): a Chebyshev distance from the grasper to a point falling within a
threshold, all three jaw forces above the grip threshold, or the total force below the
release threshold. ``shortfall`` measures that condition on the last observation, e.g.
``jaw 3 at 6.1 N of the 15 N grip threshold (jaws 1, 2 at 16.2, 15.9 N)`` or
``grasper 2.9 cm from the lift point (0.000, 0.000, -0.285) m, most in z (phase IV ends
within 1.0 cm)``. The thresholds are the ones the controller was trained with (its
weights' record), the defaults otherwise.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from controllers.encoding import Thresholds
from controllers.weights_io import thresholds_of
from sim.phases import roman

Vec3 = tuple[float, float, float]


def controller_thresholds(controller: object) -> Thresholds:
    """The thresholds recorded with ``controller``'s weights, else the defaults."""
    metadata: Any = getattr(controller, "metadata", None)
    if not isinstance(metadata, Mapping):
        return Thresholds()
    try:
        return thresholds_of(metadata)
    except (TypeError, ValueError):
        return Thresholds()


def _distance(phase: int, name: str, grasper: Vec3, point: Vec3, limit_m: float) -> str:
    gaps = [abs(g - p) for g, p in zip(grasper, point, strict=True)]
    axis = "xyz"[gaps.index(max(gaps))]
    where = ", ".join(f"{v:.3f}" for v in point)
    return (
        f"grasper {100 * max(gaps):.1f} cm from the {name} ({where}) m, most in {axis}"
        f" (phase {roman(phase)} ends within {100 * limit_m:.1f} cm)"
    )


def _grip(forces: Sequence[float], grip_n: float) -> str:
    short = [i for i, f in enumerate(forces) if f <= grip_n]
    rest = [i for i in range(len(forces)) if i not in short]
    if not short:
        values = ", ".join(f"{f:.1f}" for f in forces)
        return (
            f"every jaw just above the {grip_n:g} N grip threshold ({values} N), not yet gripping"
        )
    lacking = ", ".join(str(i + 1) for i in short)
    values = ", ".join(f"{forces[i]:.1f}" for i in short)
    text = f"{_jaws(short)} {lacking} at {values} N of the {grip_n:g} N grip threshold"
    if rest:
        others = ", ".join(str(i + 1) for i in rest)
        text += f" ({_jaws(rest)} {others} at " + ", ".join(f"{forces[i]:.1f}" for i in rest)
        text += " N)"
    return text


def _jaws(which: Sequence[int]) -> str:
    return "jaws" if len(which) > 1 else "jaw"


def shortfall(
    phase: int,
    grasper: Vec3,
    forces: Sequence[float],
    object_position: Vec3,
    target_position: Vec3,
    th: Thresholds,
) -> str:
    """What phase ``phase`` (1..8) still needed to end, measured on these readings."""
    if not 1 <= phase <= 8:
        raise ValueError(f"only phases 1..8 end on a condition, got {phase}")
    ox, oy, oz = object_position
    tx, ty, tz = target_position
    if phase == 3:
        return _grip(forces, th.grip_n)
    if phase == 7:
        jaws = ", ".join(f"{f:.1f}" for f in forces)
        return (
            f"total jaw force {sum(forces):.1f} N, release needs below {th.release_n:g} N"
            f" (jaws at {jaws} N)"
        )
    points: dict[int, tuple[str, Vec3, float]] = {
        1: ("object", object_position, th.th1_m),
        2: ("object", object_position, th.th2_m),
        4: ("lift point", (ox, oy, oz + th.hover_m), th.th2_m),
        5: ("target", target_position, th.th1_m),
        6: ("target", target_position, th.th2_m),
        8: ("retract point", (tx, ty, tz + th.hover_m), th.th2_m),
    }
    name, point, limit = points[phase]
    return _distance(phase, name, grasper, point, limit)
