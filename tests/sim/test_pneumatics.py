"""The pneumatic lag: first order with a rate cap; disabled it is the paper's instant model."""

from __future__ import annotations

import math

import pytest

from devices.regulator.chamber import MUSCLE_LAG, LagParameters
from sim.pneumatics import PressureLag


def test_rate_limit_then_first_order_approach() -> None:
    lag = PressureLag(MUSCLE_LAG)
    lag.setpoint = 9.53
    dt = 1 / 240
    lag.step(dt)
    assert lag.pressure == pytest.approx(MUSCLE_LAG.max_rate_psi_s * dt)
    for _ in range(int(30 / dt)):
        lag.step(dt)
    assert lag.pressure == pytest.approx(9.53, abs=1e-3)


def test_deflation_uses_its_own_time_constant() -> None:
    params = LagParameters(tau_inflate_s=1.0, tau_deflate_s=0.5, max_rate_psi_s=1e9)
    lag = PressureLag(params, pressure=4.0)
    lag.setpoint = 0.0
    dt = 0.001
    for _ in range(500):
        lag.step(dt)
    assert lag.pressure == pytest.approx(4.0 * math.exp(-1.0), rel=1e-3)


def test_disabled_lag_is_instantaneous() -> None:
    lag = PressureLag(MUSCLE_LAG, enabled=False)
    lag.setpoint = 7.0
    assert lag.step(1 / 240) == 7.0


def test_inflation_uses_its_own_time_constant_below_one_psi_of_error() -> None:
    params = LagParameters(tau_inflate_s=1.0, tau_deflate_s=0.25, max_rate_psi_s=1e9)
    lag = PressureLag(params, pressure=0.2)
    lag.setpoint = 1.0
    for _ in range(1000):
        lag.step(0.001)
    assert lag.pressure == pytest.approx(1.0 - 0.8 * math.exp(-1.0), rel=1e-3)


def test_a_lag_left_alone_holds_its_pressure() -> None:
    lag = PressureLag(MUSCLE_LAG, pressure=2.0)
    assert lag.setpoint == 2.0
    assert lag.step(0.01) == 2.0
