"""The carriage's position from M114's stepper counts, pure: parsing, conversion, checks.

M114's ``X: Y: Z:`` are the target the planner is heading for; its ``Count`` part is what
the stepper interrupt has stepped, so during a move it is where the carriage is. Counts
become millimetres with the steps per mm of the firmware's own settings report (M503's
``M92`` line). Both are judged once the carriage is at rest: the counts must then agree
with M114's position, or they are not the carriage in the frame the host commands (a home
offset, a G92 shift, a misreported M92).
"""

from __future__ import annotations

import math
import re

Vec3 = tuple[float, float, float]
Counts = tuple[int, int, int]

TOLERANCE_MM = 0.006
"""How far a settled carriage's counts may sit from M114's position beyond one step:
M114 prints two decimals (0.005 mm)."""

_COUNTS = re.compile(r"Count:?\s*[XA]:\s*(-?\d+)\s+[YB]:\s*(-?\d+)\s+[ZC]:\s*(-?\d+)")
_NUMBER = r"(-?\d+(?:\.\d+)?)"
_STEPS = re.compile(rf"\bM92\s+X\s*{_NUMBER}\s+Y\s*{_NUMBER}\s+Z\s*{_NUMBER}")


def parse_counts(lines: tuple[str, ...] | list[str]) -> Counts | None:
    """The stepper counts of an M114 reply (``Count X: .. Y:.. Z:..`` or ``Count: A:..
    B:.. C:..``, with or without spaces), or None."""
    for line in lines:
        match = _COUNTS.search(line)
        if match:
            return (int(match.group(1)), int(match.group(2)), int(match.group(3)))
    return None


def parse_steps_per_mm(lines: tuple[str, ...] | list[str]) -> Vec3 | None:
    """X, Y, Z steps per mm from the ``M92`` line of an M503 settings report, or None
    (Marlin 2.x writes ``echo: M92 X80.00 ...``, Marlin 1.x ``echo:  M92 X80.00 ...``)."""
    for line in lines:
        match = _STEPS.search(line.removeprefix("echo:"))
        if match:
            x, y, z = (float(match.group(i)) for i in (1, 2, 3))
            return (x, y, z)
    return None


def steps_fault(steps: Vec3 | None) -> str | None:
    """Why M503's steps per mm cannot convert counts (missing, zero, negative), or None."""
    if steps is None:
        return "its M503 settings report gave no M92 line (steps per mm)"
    if not all(math.isfinite(k) and k > 0 for k in steps):
        return f"its M503 settings report gave steps per mm {steps}"
    return None


def counts_mm(counts: Counts, steps: Vec3) -> Vec3:
    """Counts as millimetres, to the 0.001 mm of the driver's G1 targets (so a position
    read and sent back as a target is the same number)."""
    x, y, z = (round(c / k, 3) for c, k in zip(counts, steps, strict=True))
    return (x, y, z)


def disagreement(target: Vec3, counts: Counts, steps: Vec3) -> str | None:
    """Why the counts of a carriage at rest are not at M114's position, or None."""
    at = [c / k for c, k in zip(counts, steps, strict=True)]
    if all(abs(a - t) <= TOLERANCE_MM + 1.0 / k for a, t, k in zip(at, target, steps, strict=True)):
        return None
    shown = ", ".join(f"{a:.3f}" for a in at)
    return (
        f"at rest its stepper counts {counts} over the reported steps per mm {steps} put the"
        f" carriage at ({shown}) mm, not at its M114 position {target} mm (a home offset"
        " (M206), a G92 shift or a misreported M92?)"
    )
