"""The ``regrasp`` grasp mode's circuit: a light grip first, and a firmer one after each failure.

Built on the force-cap sample-and-hold jaw command (``controllers.grasp_modes``), which
closes at the closing speed until a jaw touches the object, steps back by the lead of the
command over the muscle, squeezes slowly and holds from the grasp-to-lift hand-over on.
Attempt ``a`` (1..K) hands over at the grip threshold ``T_a = first_grip + (a - 1) *
grip_step`` on every jaw (or on two once phase III has stalled: a pinch), each jaw capped
at ``T_a + CAP_MARGIN_N`` while closing and ``T_a + HOLD_MARGIN_N`` once held, but in the
last attempt. An attempt fails when

- the grip is lost while lifting or moving (phases IV-V): two jaws fall below ``T_a / 2``
  (``slip_done``); the failure re-enters phase I, which ends only once no jaw touches, and
  the grasper reaches the object again; or
- phase III runs out of time without the grip, not even two jaws (``stall_done``,
  ``close_timer``): the squeeze goes on at the next threshold, without reopening.

Either event advances the attempt counter, a thermometer code of latches
``retry_1 .. retry_{K-1}``; each latched retry raises every grip receptor's threshold and
cap by ``grip_step`` and every loss receptor's by half of it. After the last attempt the
watch neurons are silenced and a failure runs on as in the paper's network.
docs/controller.md draws the circuit and gives the reasons for the thresholds.
"""

from __future__ import annotations

from controllers.encoding import FORCE_SPAN_N, GRIP_RAMP_N, JAW_MAX_MM
from controllers.grasper_design import DT_S, MOTOR_TAU_S
from controllers.mode_layers import extend, rebuild, replace_layers
from controllers.network import Layer

LEAD_S = 2.5
"""How far (in seconds of closing) the jaw command runs ahead of the muscle while closing
at a steady speed: the closure muscle's pressure lag (2 s inflation time constant) plus
its rate limit. At the first touch the command steps back by closing speed * LEAD_S."""
CAP_MARGIN_N = 1.5
"""While closing (III), attempt a caps every jaw at T_a + this (all but the last attempt)."""
HOLD_MARGIN_N = 3.0
"""Once held (IV on), at T_a + this: a grip eased back to T_a + 1.5 N lifted heavy rigid
objects but dropped them at phase V's first jolt (rigid sweep 95 % against 99 %)."""
CAP_RAMP_N = 2.0
"""``F{k}_over`` rises from 0 to 1 over this many newtons above the cap."""
CAP_GATE_K = 5.0
"""Gate of the caps: close_grasper subtracts 5 (150 N) from ``F{k}_hold`` while it is on
and from ``F{k}_over`` while it is off, so the closing caps act in III, the hold caps after."""
CAP_SPEED_MM_S = 3.0
"""How fast a jaw fully over its cap (CAP_RAMP_N above it) opens the jaw command in III."""
HOLD_SPEED_MM_S = 0.5
"""The same once the command is held (IV on): the muscle still catches up with the held
command for about 2 s, so the fast closing cap would open it 1 mm for a 0.2 N excess and
leave the grip at T_a, which lifts the object but drops it at phase V's first jolt; at
1 mm/s the jaw that presses most still opened an uneven grip until the weakest came off."""
STALL_LEVEL = 0.96
"""``stalled`` fires once ``close_timer`` (1 = close_time_s in phase III) passes this (plus
half a timer step)."""
_RAMP = 2e-4
"""Switching width of ``stalled`` (timer units; the timer moves 1e-3..2e-2 per step)."""
# Retry latches: on = self OR (event AND previous retry AND NOT move_to_object), with the
# previous step's self and move_to_object; the event is slip_done + stall_done (exclusive).
# Both designs keep a margin of 0.3 for inputs within 0.1 of 0 or 1.
RETRY_FIRST = {"b": -7.5, "self": 60.0, "event": 12.5, "move": -12.5}
RETRY_NEXT = {"b": -16.5, "self": 35.0, "event": 11.5, "prev": 11.5, "move": -11.5}
# touched = close_grasper AND (touched(prev) OR F_contact); touch_edge = close_grasper AND
# F_contact AND NOT touched(prev): one step at the first touch of each attempt.
TOUCHED = {"b": -15.3, "self": 6.8, "close": 13.6, "contact": 6.8}
TOUCH_EDGE = {"b": -6.7, "self": -5.8, "close": 5.8, "contact": 5.8}
# Watch neurons: (phases) AND NOT retry_last, the Obj design (yields to the late input).
_WATCH = {"b": -13.95, "early": 31.0, "late_g": 10.0, "late": -30.0}
# Command AND detector literal (the transition layer's design).
_AND = {"b": -34.85, "c": 23.375, "d": 25.5}
_NOT_GRIP_E = -35.0
"""NOT grip on stall_done: off once grip >= 0.4, where close_grasper_done (on from 0.45)
has not yet begun; on with grip <= 0.1 and its two literals within 0.1 of on."""
_NOT_TOUCHED = {"b": -8.975, "c": 22.45, "d": -24.5}
_TWO_OF_3 = {"b": -10.0, "e": 8.0}
"""2-of-3 (grip, lost): off while the inputs sum to <= 1.25, on from 1.8 (two within 0.1 of on)."""
_ENTER, _KILL = 22.0, -80.0
_OFF = 10.0
"""A current that holds a receptor silent (the caps during the last attempt)."""
_CLEAR_G = 1e6
"""Shunt of close_timer while move_to_object is on: it keeps at most 1e-5 of its value."""
_JAW_TAU_S = MOTOR_TAU_S[3]
_RE_ENTERED = ("close_grasper", "lift_object", "move_to_target", "reach_target")
"""Phases silenced when a failed attempt re-enters phase I (move_to_object)."""
_HELD = ("lift_object", "move_to_target")
"""Phases in which a lost grip is a slip (in reach_target the target takes the weight)."""


def retry_names(max_attempts: int) -> list[str]:
    return [f"retry_{j}" for j in range(1, max_attempts)]


def regrasp_circuit(
    layers: list[Layer],
    grip_n: float,
    first_grip_n: float,
    grip_step_n: float,
    max_attempts: int,
    close_time_s: float,
    closing_speed_mm_s: float,
    squeeze_speed_mm_s: float,
) -> list[Layer]:
    """``layers`` (already with the force-cap jaw command) plus the regrasp neurons."""
    by = {layer.name: layer for layer in layers}
    retries = retry_names(max_attempts)
    overs = ["F1_over", "F2_over", "F3_over"]
    holds = ["F1_hold", "F2_hold", "F3_hold"]
    lost = ["F1_lost", "F2_lost", "F3_lost"]
    rb = extend(by["receptor"], [*lost, *overs, *holds, "stalled"],
                [*retries, "close_timer", "close_grasper"])  # fmt: skip
    grip_w = GRIP_RAMP_N / FORCE_SPAN_N
    for k in (1, 2, 3):
        grip, force = f"F{k}_grip", f"F{k}"
        row, col = rb.neurons.index(grip), rb.inputs.index(force)
        gain = float(rb.W[row, col])
        rb.b[row] += gain * (grip_n - first_grip_n) / FORCE_SPAN_N
        rb.current(lost[k - 1], force, -1.0)
        rb.neuron(lost[k - 1], 0.5 * first_grip_n / FORCE_SPAN_N + grip_w / 2, e_hi=grip_w)
        # over = clip((F_k + K c - K - T_a - CAP_MARGIN_N) / 2 N), hold = clip((F_k - K c -
        # T_a - HOLD_MARGIN_N) / 2 N) with c = close_grasper (previous step): the closing
        # cap in III, the hold cap after it. Each cap rises with the attempts' thresholds
        # and is silent in the last attempt.
        caps = ((overs[k - 1], 1.0, CAP_MARGIN_N), (holds[k - 1], -1.0, HOLD_MARGIN_N))
        for cap, gate, margin in caps:
            rb.current(cap, force, 1.0)
            rb.current(cap, "close_grasper", gate * CAP_GATE_K)
            cap_level = (first_grip_n + margin) / FORCE_SPAN_N + max(gate, 0.0) * CAP_GATE_K
            rb.neuron(cap, -cap_level, e_hi=CAP_RAMP_N / FORCE_SPAN_N)
            for retry in retries:
                rb.current(cap, retry, -grip_step_n / FORCE_SPAN_N)
            rb.current(cap, retries[-1], -_OFF)
        for retry in retries:
            rb.current(grip, retry, -gain * grip_step_n / FORCE_SPAN_N)
            rb.current(lost[k - 1], retry, 0.5 * grip_step_n / FORCE_SPAN_N)
    rb.current("stalled", "close_timer", 1.0)
    # A quarter timer step above STALL_LEVEL: the timer (k half steps of dt / close_time
    # from 0) never stops inside the ramp, so stalled is 0 or 1 and stall_done never half
    # fires.
    level = STALL_LEVEL + 0.25 * DT_S / close_time_s
    rb.neuron("stalled", -level + _RAMP / 2, e_hi=_RAMP)

    # grip: every jaw above T_a, or two once phase III has stalled (a pinch): ``stalled``
    # joins the grip AND as a fourth input with the jaws' own synapse (their mean, for a
    # trained detector), so three of the four suffice; lost: two of the three jaws below
    # T_a / 2 (the grip has let go).
    db = extend(by["detector"], ["lost"], [*lost, "stalled"])
    row = db.neurons.index("grip")
    jaw_cols = [db.inputs.index(f"F{k}_grip") for k in (1, 2, 3)]
    col = db.inputs.index("stalled")
    db.V[row, col], db.W[row, col] = db.V[row, jaw_cols].mean(), db.W[row, jaw_cols].mean()
    for k in (1, 2, 3):
        db.synapse("lost", lost[k - 1], 1.0, _TWO_OF_3["e"])
    db.neuron("lost", _TWO_OF_3["b"])

    ib = extend(by["inter"], ["hold_watch", "close_watch", "touched", "touch_edge", "Jaw_rush"],
                [*retries, "F_contact", "touched"])  # fmt: skip
    for name, phases in (("hold_watch", _HELD), ("close_watch", _RE_ENTERED[:1])):
        for phase in phases:
            ib.synapse(name, phase, 1.0, _WATCH["early"])
        ib.synapse(name, retries[-1], _WATCH["late_g"], _WATCH["late"])
        ib.neuron(name, _WATCH["b"])
    for name, design in (("touched", TOUCHED), ("touch_edge", TOUCH_EDGE)):
        ib.synapse(name, "touched", 1.0, design["self"])
        ib.synapse(name, "close_grasper", 1.0, design["close"])
        ib.synapse(name, "F_contact", 1.0, design["contact"])
        ib.neuron(name, design["b"])
    # Jaw_rush = close_grasper AND NOT touched (the previous step's), the _NEG_LIT design.
    ib.synapse("Jaw_rush", "close_grasper", 1.0, _NOT_TOUCHED["c"])
    ib.synapse("Jaw_rush", "touched", 1.0, _NOT_TOUCHED["d"])
    ib.neuron("Jaw_rush", _NOT_TOUCHED["b"])

    tb = extend(by["transition"], ["slip_done", "stall_done"],
                ["hold_watch", "close_watch", "lost", "stalled", "F_contact"])  # fmt: skip
    # A stall with a pinch hands over to lift (grip), so it is no failure.
    tb.synapse("stall_done", "grip", 1.0, _NOT_GRIP_E)
    # Phase I is done only once no jaw touches: a failed attempt reopens before it retries.
    tb.synapse("move_to_object_done", "F_contact", 1.0, _KILL)
    for name, watch, det in (("slip_done", "hold_watch", "lost"),
                             ("stall_done", "close_watch", "stalled")):  # fmt: skip
        tb.synapse(name, watch, 1.0, _AND["c"])
        tb.synapse(name, det, 1.0, _AND["d"])
        tb.neuron(name, _AND["b"])

    cb = extend(by["command"], retries, ["slip_done", "stall_done", *retries])
    # A slip re-enters phase I; a stall only latches the next retry and squeezes on.
    cb.synapse("move_to_object", "slip_done", 1.0, _ENTER)
    for phase in _RE_ENTERED:
        cb.synapse(phase, "move_to_object", 1.0, _KILL)
    for j, retry in enumerate(retries):
        design = RETRY_FIRST if j == 0 else RETRY_NEXT
        cb.synapse(retry, retry, 1.0, design["self"])
        for event in ("slip_done", "stall_done"):
            cb.synapse(retry, event, 1.0, design["event"])
        if j > 0:
            cb.synapse(retry, retries[j - 1], 1.0, design["prev"])
        cb.synapse(retry, "move_to_object", 1.0, design["move"])
        cb.neuron(retry, design["b"])

    mb = extend(by["motor"], ["close_timer"], ["Jaw_rush", "touch_edge", "close_grasper",
                "touched", "move_to_object", "stall_done", "close_timer", *overs,
                *holds])  # fmt: skip
    lag = _JAW_TAU_S + DT_S
    # Jaw_track (force-cap) ramps at the squeeze speed; Jaw_rush adds the rest of the
    # closing speed until the first touch, which steps the command back by the lead.
    row, col = mb.neurons.index("Jaw_c"), mb.inputs.index("Jaw_track")
    mb.W[row, col] = squeeze_speed_mm_s / JAW_MAX_MM * lag
    mb.current("Jaw_c", "Jaw_rush", (closing_speed_mm_s - squeeze_speed_mm_s) / JAW_MAX_MM * lag)
    pull_back = closing_speed_mm_s * LEAD_S
    mb.current("Jaw_c", "touch_edge", -pull_back / JAW_MAX_MM * lag / DT_S)
    for over in overs:
        mb.current("Jaw_c", over, -CAP_SPEED_MM_S / JAW_MAX_MM * lag)
    for hold in holds:
        mb.current("Jaw_c", hold, -HOLD_SPEED_MM_S / JAW_MAX_MM * lag)
    # close_timer: a sample-and-hold like Jaw_c counting phase III time, at half speed until
    # the first touch and full speed after it (1 at close_time_s plus half the time to the
    # touch); jaw_off lets it leak and move_to_object clears it within a step.
    mb.current("close_timer", "close_grasper", lag / close_time_s / 2)
    mb.current("close_timer", "touched", lag / close_time_s / 2)
    mb.current("close_timer", "close_timer", 1.0)
    mb.synapse("close_timer", "jaw_off", lag / _JAW_TAU_S, 0.0)
    mb.synapse("close_timer", "move_to_object", _CLEAR_G, 0.0)
    mb.synapse("close_timer", "stall_done", _CLEAR_G, 0.0)
    mb.neuron("close_timer", 0.0, tau=_JAW_TAU_S)
    return replace_layers(
        layers,
        *(rebuild(b, by[b.name]) for b in (rb, db, ib, tb, cb, mb)),
    )
