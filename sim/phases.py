"""The nine phases of a pick-and-place, as every output names them: number, numeral, name.

Phase k (1..9) is the k-th command neuron of the controller (9 = ``done``). Logs, JSON
summaries and figures carry all three forms, e.g. ``3``, ``III``, ``close_grasper``.
"""

from __future__ import annotations

from controllers import PHASE_NAMES

ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX")
DONE_PHASE = 9


def roman(phase: int) -> str:
    """``III`` for 3; raises ``ValueError`` outside 1..9."""
    if not 1 <= phase <= len(ROMAN):
        raise ValueError(f"phase must be 1..{len(ROMAN)}, got {phase}")
    return ROMAN[phase - 1]


def phase_name(phase: int) -> str:
    """``close_grasper`` for 3: the name of the phase's command neuron."""
    roman(phase)
    return PHASE_NAMES[phase - 1]
