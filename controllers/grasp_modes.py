"""Grasp modes: SNS circuits added to the grasper network that limit how hard the jaws squeeze.

A mode never branches in Python: it adds named neurons and synapses to the loaded layers,
with conductances derived here (docs/controller.md, "Grasp modes", draws each circuit).

- ``original``: the paper's network, unchanged (the layers are returned as they are).
- ``force-inhibit``: a graded force neuron ``F_squeeze`` (receptor layer) reports how far the
  mean jaw force lies above the grip threshold, ``clip((F_mean - F_grip) / 10 N, 0, 1)``;
  ``squeeze_brake`` (transition layer) relays it once the closing phase is over (shunted
  while close_grasper was on at the previous step, so phase III closes as the paper's) and
  inhibits the ``Jaw`` interneuron (conductance ``gain``, reversal ``BRAKE_E``). With a jaw
  phase on, ``Jaw`` is fully on while ``gain * brake * 10 N <= 3.11 N`` and silent from
  4.26 N: from the hand-over on, the squeeze is pulled back to F_grip + 3.1..4.3 N / gain.
  ``jaw_off`` gets the mirrored synapse, so it stays the exact complement.
- ``force-cap``: ``Jaw_c`` becomes a sample-and-hold neuron. Its self-excitation (a current
  synapse of weight 1 from its own previous activity) cancels its leak, so with no drive it
  keeps its value exactly. ``Jaw_track`` (interneuron), close_grasper AND NOT lift_object
  (on once close_grasper - lift_object >= 0.55, off while it is <= 0.5), ramps it closed
  at the closing speed (mm/s of command); ``jaw_off`` opens it with the paper's 0.3 s.
  From the grasp-to-lift hand-over until release neither drive is on and the command
  holds the value it had when the grip detector fired.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from controllers.centring import centring_circuit
from controllers.encoding import FORCE_SPAN_N, JAW_MAX_MM, Thresholds
from controllers.errors import ParameterError
from controllers.grasper_design import DT_S, MOTOR_TAU_S
from controllers.mode_layers import extend, rebuild, replace_layers
from controllers.network import Layer
from controllers.regrasp import regrasp_circuit

GRASP_MODES = ("original", "force-inhibit", "force-cap", "regrasp")
INHIBIT_GAIN_RANGE = (0.25, 4.0)
CLOSING_SPEED_RANGE_MM_S = (0.5, 50.0)
MAX_ATTEMPTS_RANGE = (2, 6)
FIRST_GRIP_RANGE_N = (1.0, 15.0)
GRIP_STEP_RANGE_N = (0.5, 10.0)
CLOSE_TIME_RANGE_S = (5.0, 100.0)
DEFAULT_INHIBIT_GAIN = 2.0
DEFAULT_CLOSING_SPEED_MM_S = 2.0
DEFAULT_MAX_ATTEMPTS = 5
DEFAULT_FIRST_GRIP_N = 3.0
DEFAULT_GRIP_STEP_N = 3.0
DEFAULT_CLOSE_TIME_S = 10.0
DEFAULT_SQUEEZE_SPEED_MM_S = 0.5
SQUEEZE_SPEED_RANGE_MM_S = (0.05, 5.0)
DEFAULT_CENTRING_GAIN = 1.0
CENTRING_GAIN_RANGE = (0.0, 2.0)
MODE_PARAMETERS = {
    "force-inhibit": ("inhibit_gain",),
    "force-cap": ("closing_speed_mm_s",),
    "regrasp": ("closing_speed_mm_s", "squeeze_speed_mm_s", "max_attempts", "first_grip_n",
                "grip_step_n", "close_time_s", "centring_gain_mm_n_s"),
}  # fmt: skip
"""The parameters each mode uses (and records), by name."""
ALL_PARAMETERS = ("inhibit_gain", "closing_speed_mm_s", "squeeze_speed_mm_s", "max_attempts",
                  "first_grip_n", "grip_step_n", "close_time_s",
                  "centring_gain_mm_n_s")  # fmt: skip

SQUEEZE_SPAN_N = 10.0
"""``F_squeeze`` rises from 0 to 1 over this many newtons of mean force above F_grip."""
BRAKE_E = -20.0
"""Reversal potential of the brake synapse onto ``Jaw`` (units of Jaw's activation range)."""
# Jaw with one jaw phase on and brake y: U = (8.525 + gain y E) / (2 + gain y) (b + E_or of
# the OR design = 8.525), so Jaw = 1 while gain y <= 6.525 / (1 - E), i.e. gain * brake *
# 10 N <= 3.11 N, and Jaw = 0 from gain y >= 8.525 / -E, i.e. 4.26 N.
# Jaw_track: numerator K (x - z - 0.51) over 1 + x + z for x = close_grasper, z = lift_object:
# off (U <= 0) iff x - z <= 0.51; on (U >= 1) once x - z >= 0.55, which needs K >= 61.25.
_TRACK_K = 80.0
_TRACK = {"b": -0.51 * _TRACK_K, "cmd": _TRACK_K, "succ": -_TRACK_K}
_SHUNT_G = 1e5
"""The brake's shunt while close_grasper was on: it leaves at most 1e-5 of F_squeeze."""
_JAW_TAU_S = MOTOR_TAU_S[3]
"""Membrane time constant of the sample-and-hold Jaw_c (its opening speed: 0.3 s, as the paper)."""


@dataclass(frozen=True, slots=True)
class GraspMode:
    """A grasp mode and its parameters (the ones the mode does not use are ignored)."""

    name: str = "original"
    inhibit_gain: float = DEFAULT_INHIBIT_GAIN
    closing_speed_mm_s: float = DEFAULT_CLOSING_SPEED_MM_S
    max_attempts: int = DEFAULT_MAX_ATTEMPTS
    first_grip_n: float = DEFAULT_FIRST_GRIP_N
    grip_step_n: float = DEFAULT_GRIP_STEP_N
    close_time_s: float = DEFAULT_CLOSE_TIME_S
    squeeze_speed_mm_s: float = DEFAULT_SQUEEZE_SPEED_MM_S
    centring_gain_mm_n_s: float = DEFAULT_CENTRING_GAIN

    def __post_init__(self) -> None:
        if self.name not in GRASP_MODES:
            raise ParameterError(
                f"unknown grasp mode {self.name!r}; choose one of {', '.join(GRASP_MODES)}"
            )
        _check_range("inhibit_gain", self.inhibit_gain, INHIBIT_GAIN_RANGE, "")
        _check_range(
            "closing_speed_mm_s", self.closing_speed_mm_s, CLOSING_SPEED_RANGE_MM_S, " mm/s"
        )
        if isinstance(self.max_attempts, bool) or not isinstance(self.max_attempts, int):
            raise ParameterError(f"max_attempts must be a whole number, got {self.max_attempts!r}")
        _check_range("max_attempts", self.max_attempts, MAX_ATTEMPTS_RANGE, "")
        _check_range("first_grip_n", self.first_grip_n, FIRST_GRIP_RANGE_N, " N")
        _check_range("grip_step_n", self.grip_step_n, GRIP_STEP_RANGE_N, " N")
        _check_range("close_time_s", self.close_time_s, CLOSE_TIME_RANGE_S, " s")
        _check_range(
            "squeeze_speed_mm_s", self.squeeze_speed_mm_s, SQUEEZE_SPEED_RANGE_MM_S, " mm/s"
        )
        _check_range(
            "centring_gain_mm_n_s", self.centring_gain_mm_n_s, CENTRING_GAIN_RANGE, " mm/(N s)"
        )

    def to_dict(self) -> dict[str, Any]:
        """The mode as recorded in a trial's configuration (only the parameters it uses)."""
        used = MODE_PARAMETERS.get(self.name, ())
        return {"name": self.name, **{key: getattr(self, key) for key in used}}

    def grip_thresholds_n(self, grip_n: float) -> list[float]:
        """The grip threshold of each attempt (one attempt, ``grip_n``, but in regrasp)."""
        if self.name != "regrasp":
            return [grip_n]
        return [self.first_grip_n + a * self.grip_step_n for a in range(self.max_attempts)]

    def apply(self, layers: list[Layer], thresholds: Thresholds) -> list[Layer]:
        """The network of this mode: ``layers`` with the mode's neurons and synapses added."""
        if self.name == "force-inhibit":
            return _force_inhibit(layers, thresholds.grip_n, self.inhibit_gain)
        if self.name == "force-cap":
            return _force_cap(layers, self.closing_speed_mm_s)
        if self.name == "regrasp":
            capped = _force_cap(layers, self.closing_speed_mm_s)
            centred = centring_circuit(capped, self.centring_gain_mm_n_s)
            return regrasp_circuit(centred, thresholds.grip_n, self.first_grip_n, self.grip_step_n,
                                   self.max_attempts, self.close_time_s,
                                   self.closing_speed_mm_s, self.squeeze_speed_mm_s)  # fmt: skip
        return layers


def _check_range(label: str, value: float, bounds: tuple[float, float], unit: str) -> None:
    lo, hi = bounds
    if not (math.isfinite(value) and lo <= value <= hi):
        raise ParameterError(f"{label} must lie in [{lo}, {hi}]{unit}, got {value}")


def _force_inhibit(layers: list[Layer], grip_n: float, gain: float) -> list[Layer]:
    by_name = {layer.name: layer for layer in layers}
    receptor, transition, inter = by_name["receptor"], by_name["transition"], by_name["inter"]
    rb = extend(receptor, neurons=["F_squeeze"])
    for k in (1, 2, 3):
        rb.current("F_squeeze", f"F{k}", 1.0 / 3.0)
    rb.neuron("F_squeeze", -grip_n / FORCE_SPAN_N, e_hi=SQUEEZE_SPAN_N / FORCE_SPAN_N)
    tb = extend(transition, neurons=["squeeze_brake"], inputs=["F_squeeze"])
    tb.current("squeeze_brake", "F_squeeze", 1.0)
    tb.synapse("squeeze_brake", "close_grasper", _SHUNT_G, 0.0)
    ib = extend(inter, inputs=["squeeze_brake"])
    ib.synapse("Jaw", "squeeze_brake", gain, BRAKE_E)
    ib.synapse("jaw_off", "squeeze_brake", gain, 1.0 - BRAKE_E)
    return replace_layers(
        layers, rebuild(rb, receptor), rebuild(tb, transition), rebuild(ib, inter)
    )


def _force_cap(layers: list[Layer], closing_speed_mm_s: float) -> list[Layer]:
    by_name = {layer.name: layer for layer in layers}
    inter, motor = by_name["inter"], by_name["motor"]
    ib = extend(inter, neurons=["Jaw_track"])
    ib.synapse("Jaw_track", "close_grasper", 1.0, _TRACK["cmd"])
    ib.synapse("Jaw_track", "lift_object", 1.0, _TRACK["succ"])
    ib.neuron("Jaw_track", _TRACK["b"])
    mb = extend(motor, inputs=["Jaw_track", "Jaw_c"])
    row = mb.neurons.index("Jaw_c")
    mb.W[row], mb.V[row] = 0.0, 0.0
    # Tracking adds dt w / (tau + dt) per step (a ramp); jaw_off multiplies U by
    # (tau + dt) / (tau + dt + dt G), the paper's 0.3 s opening for G = (tau + dt) / tau.
    mb.current("Jaw_c", "Jaw_track", closing_speed_mm_s / JAW_MAX_MM * (_JAW_TAU_S + DT_S))
    mb.synapse("Jaw_c", "jaw_off", (_JAW_TAU_S + DT_S) / _JAW_TAU_S, 0.0)
    mb.current("Jaw_c", "Jaw_c", 1.0)
    mb.neuron("Jaw_c", 0.0, tau=_JAW_TAU_S)
    return replace_layers(layers, rebuild(ib, inter), rebuild(mb, motor))


def mode_from_options(name: str, **options: float | int | None) -> GraspMode:
    """A ``GraspMode`` from optional CLI/API values by parameter name (``None``: default)."""
    given = {key: value for key, value in options.items() if value is not None}
    unknown = set(given) - set(ALL_PARAMETERS)
    if unknown:
        raise ParameterError(f"unknown grasp-mode parameters: {', '.join(sorted(unknown))}")
    try:
        return GraspMode(name=name, **given)  # type: ignore[arg-type]
    except TypeError as exc:
        raise ParameterError(str(exc)) from None
