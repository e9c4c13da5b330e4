"""The pneumatic watchdogs, reading by reading (pure: no ports, no clock)."""

from __future__ import annotations

import pytest

from devices.errors import PneumaticFault
from devices.regulator.driver import Pressures
from devices.regulator.protocol import Port
from devices.regulator.watchdogs import PneumaticWatchdogs, WatchdogSettings


def reading(muscle: float = 0.0, jaws: tuple[float, float, float] = (1.0, 1.0, 1.0)) -> Pressures:
    return Pressures(muscle, jaws, 0.0)


def test_over_pressure_must_last_before_it_is_a_fault() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(over_pressure_s=0.3))
    dogs.check(reading(muscle=20.0), now=0.0)
    dogs.check(reading(muscle=20.0), now=0.2)
    dogs.check(reading(muscle=5.0), now=0.3)  # a spike that ended: the count restarts
    dogs.check(reading(muscle=20.0), now=0.4)
    with pytest.raises(PneumaticFault, match="MUSCLE over-pressure") as fault:
        dogs.check(reading(muscle=20.0), now=0.75)
    assert fault.value.ports == (Port.MUSCLE,)


def test_a_squeezed_jaw_is_not_over_pressure_until_its_own_limit() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(jaw_max_reading_psig=5.0, over_pressure_s=0.1))
    for t in (0.0, 0.5, 1.0):
        dogs.check(reading(jaws=(1.0, 4.9, 1.0)), now=t)
    dogs.check(reading(jaws=(1.0, 5.5, 1.0)), now=1.1)
    with pytest.raises(PneumaticFault, match="JAW2 over-pressure") as fault:
        dogs.check(reading(jaws=(1.0, 5.5, 1.0)), now=1.25)
    assert fault.value.ports == (Port.JAW2,)


def test_a_held_jaw_that_loses_pressure_leaks() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(leak_tolerance_psig=0.3))
    dogs.check(reading(jaws=(0.0, 0.0, 0.0)), now=0.0)  # nothing held yet: no judgement
    dogs.hold_jaws((0.99, 1.0, 1.01))
    dogs.check(reading(jaws=(0.8, 1.0, 1.0)), now=0.1)
    with pytest.raises(PneumaticFault, match=r"JAW3 leaks: 0\.600 psig while held at 1\.010"):
        dogs.check(reading(jaws=(0.8, 1.0, 0.6)), now=0.2)


def test_a_set_point_that_is_neither_reached_nor_approached_is_a_stuck_valve() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(stuck_valve_s=1.0, min_progress_psig=0.1))
    dogs.set_point(Port.MUSCLE, 8.0)
    for t, p in [(0.0, 0.0), (0.5, 2.0), (1.0, 4.0), (1.5, 6.0), (2.0, 7.9)]:
        dogs.check(reading(muscle=p), now=t)  # approaching, then reached
    dogs.set_point(Port.MUSCLE, 2.0)
    dogs.check(reading(muscle=7.95), now=2.5)
    dogs.check(reading(muscle=7.9), now=2.9)
    with pytest.raises(PneumaticFault, match=r"MUSCLE valve stuck: 7.90 psig against a 2.00"):
        dogs.check(reading(muscle=7.9), now=3.05)


def test_a_stopped_rig_judges_no_set_point() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(stuck_valve_s=0.5))
    dogs.set_point(Port.MUSCLE, 8.0)
    dogs.check(reading(muscle=0.0), now=0.0)
    dogs.stop_regulating()
    dogs.check(reading(muscle=0.0), now=5.0)


def test_a_held_jaw_losing_air_faster_than_the_leak_rate_leaks_early() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(leak_rate_psi_s=0.1, leak_window_s=0.5))
    dogs.hold_jaws((1.0, 1.0, 1.0))
    for i in range(3):  # 0.2 psi/s, but still within the 0.05 psig band
        dogs.check(reading(jaws=(1.0, 1.0 - 0.02 * i, 1.0)), now=0.1 * i)
    with pytest.raises(PneumaticFault, match=r"JAW2 leaks: 0\.940 .* falling 0\.20 psi/s"):
        dogs.check(reading(jaws=(1.0, 0.94, 1.0)), now=0.3)


def test_a_released_squeeze_and_a_slow_drift_are_not_leaks() -> None:
    dogs = PneumaticWatchdogs(WatchdogSettings(leak_rate_psi_s=0.1, leak_tolerance_psig=0.3))
    dogs.hold_jaws((1.0, 1.0, 1.0))
    for i, p in enumerate((5.0, 4.0, 2.5, 1.2, 1.0, 1.0)):  # falls 15 psi/s, to its hold
        dogs.check(reading(jaws=(p, 1.0, 1.0)), now=0.1 * i)
    for i in range(40):  # 0.05 psi/s below the hold: only the tolerance would catch it
        dogs.check(reading(jaws=(1.0, 1.0, 1.0 - 0.005 * i)), now=1.0 + 0.1 * i)


def test_a_jaw_losing_0_11_psi_s_below_its_calibration_set_point_leaks() -> None:
    """The CI false alarm's rate, as a real leak from the 0.518 psig sent for 0.5 psig."""
    dogs = PneumaticWatchdogs()  # the production limits: 0.1 psi/s once 0.05 psig below
    dogs.hold_jaws((0.518, 0.518, 0.518))
    falls = [0.518 - 0.011 * i for i in range(5)]  # 0.11 psi/s, still within the band
    for i, p in enumerate(falls):
        dogs.check(reading(jaws=(0.518, 0.518, p)), now=0.1 * i)
    with pytest.raises(PneumaticFault, match=r"JAW3 leaks: 0\.463 .* falling 0\.11 psi/s"):
        dogs.check(reading(jaws=(0.518, 0.518, 0.518 - 0.055)), now=0.5)
