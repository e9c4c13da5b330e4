"""The GUI panel of the 3D view: trial, time, phase, command neurons, pressures, a slider.

The slider replays a stored trial; moving it calls ``on_time`` (the viewer seeks and the
dashboard follows through ``GET /viewer``). Values the server sets itself do not call back.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from controllers import PHASE_NAMES

ROMAN = ("I", "II", "III", "IV", "V", "VI", "VII", "VIII", "IX")
COMMAND_NEURONS = PHASE_NAMES[:-1]


class ViewerPanel:
    def __init__(self, server: viser.ViserServer, on_time: Callable[[float], None]) -> None:
        self._on_time = on_time
        self._quiet = False
        with server.gui.add_folder("Trial"):
            self._head = server.gui.add_markdown("no trial yet")
            self._slider = server.gui.add_slider(
                "replay time (s)", min=0.0, max=1.0, step=0.1, initial_value=0.0, disabled=True
            )
        with server.gui.add_folder("Command neurons"):
            self._commands = server.gui.add_markdown("–")
        with server.gui.add_folder("Pressures (psig)"):
            self._pressures = server.gui.add_markdown("–")
        self._slider.on_update(self._moved)

    def _moved(self, _event: Any) -> None:
        if not self._quiet:
            self._on_time(float(self._slider.value))

    def set_range(self, duration_s: float) -> None:
        self._quiet = True
        try:
            self._slider.max = max(duration_s, 0.1)
            self._slider.value = 0.0  # type: ignore[misc]  # settable at run time (viser docs)
            self._slider.disabled = False
        finally:
            self._quiet = False

    def set_time(self, t: float) -> None:
        self._quiet = True
        try:
            self._slider.value = round(t, 1)  # type: ignore[misc]  # as above
        finally:
            self._quiet = False

    def show(self, trial_id: int | None, step: dict[str, Any], names: list[str] | None) -> None:
        phase = int(step["phase"])
        name = PHASE_NAMES[phase - 1] if 1 <= phase <= len(PHASE_NAMES) else "?"
        roman = ROMAN[phase - 1] if 1 <= phase <= len(ROMAN) else str(phase)
        trial = f"trial {trial_id} · " if trial_id is not None else "live · "
        self._head.content = f"**{trial}t = {step['t']:.1f} s** · phase {phase} {roman} ({name})"
        if names:
            acts = dict(zip(names, step["activities"], strict=False))
            self._commands.content = "  \n".join(
                f"{n}: {acts[n]:.2f}" for n in COMMAND_NEURONS if n in acts
            )
        self._pressures.content = (
            f"muscle {step['p_muscle']:.2f} · jaw 1 {step['p_jaw1']:.2f} ·"
            f" jaw 2 {step['p_jaw2']:.2f} · jaw 3 {step['p_jaw3']:.2f}"
        )
