"""``grasper sim --help`` shows each grasp-mode parameter's default as ``GraspMode`` has it.

The CLI imports the controllers lazily (a fast ``--help``), so its option defaults are
written out; this keeps them true when a mode's default changes.
"""

from __future__ import annotations

from typing import Any

import pytest
import typer

from cli.main import app
from controllers.grasp_modes import GraspMode

OPTION_FIELDS = {
    "--inhibit-gain": "inhibit_gain",
    "--closing-speed": "closing_speed_mm_s",
    "--squeeze-speed": "squeeze_speed_mm_s",
    "--max-attempts": "max_attempts",
    "--first-grip": "first_grip_n",
    "--grip-step": "grip_step_n",
    "--close-time": "close_time_s",
    "--centring-gain": "centring_gain_mm_n_s",
}


def _sim_options() -> dict[str, Any]:
    sim = typer.main.get_command(app).commands["sim"]  # type: ignore[attr-defined]
    return {opt: param for param in sim.params for opt in getattr(param, "opts", [])}


@pytest.mark.parametrize("flag", sorted(OPTION_FIELDS))
def test_the_help_shows_the_modes_own_default(flag: str) -> None:
    shown = getattr(_sim_options()[flag], "show_default", None)
    assert shown == f"{getattr(GraspMode(), OPTION_FIELDS[flag]):g}"
