"""The controller's input encoding and its task thresholds, against numbers written out here.

Positions map to (p - origin) / 0.6 m with origin (-0.3, -0.3, -0.55) m, forces to
F / 30 N; the paper's thresholds are th1 = 8 cm, th2 = 1 cm, h = 3 cm, 15 N and 0.5 N.
"""

from __future__ import annotations

import re
from fractions import Fraction

import numpy as np
import pytest

from controllers.encoding import Thresholds, encode
from controllers.errors import ParameterError


def test_encoding_of_the_papers_task_readings() -> None:
    readings = [0.1, -0.2, -0.05, 0.0, 0.0, -0.315, 0.15, 0.15, -0.335, 15.0, 0.0, 30.0]
    expected = [0.4 / 0.6, 0.1 / 0.6, 0.5 / 0.6, 0.5, 0.5, 0.235 / 0.6, 0.45 / 0.6, 0.45 / 0.6,
                0.215 / 0.6, 0.5, 0.0, 1.0]  # fmt: skip
    np.testing.assert_allclose(encode(np.array(readings)), expected, rtol=1e-12, atol=1e-15)


def test_the_encodable_box_maps_onto_the_unit_cube_and_batches_broadcast() -> None:
    low = [-0.3, -0.3, -0.55] * 3 + [0.0] * 3
    high = [0.3, 0.3, 0.05] * 3 + [30.0] * 3
    out = encode(np.array([low, high]))
    np.testing.assert_allclose(out, [[0.0] * 12, [1.0] * 12], atol=1e-12)
    assert encode([0.0] * 12).dtype == np.float64
    exact = encode([Fraction(3, 10)] * 12)
    assert exact.dtype == np.float64
    assert exact[0] == pytest.approx(1.0)


def test_default_thresholds_are_the_papers() -> None:
    assert Thresholds().as_dict() == {
        "th1_m": 0.08, "th2_m": 0.01, "hover_m": 0.03, "grip_n": 15.0, "release_n": 0.5,
    }  # fmt: skip


@pytest.mark.parametrize(
    "kwargs",
    [
        {"th1_m": 0.29, "th2_m": 0.001},
        {"hover_m": 0.05},
        {"grip_n": 12.0},
        {"grip_n": 29.9, "release_n": 89.0},
        {"release_n": 0.01},
    ],
)
def test_thresholds_inside_their_bounds_are_accepted(kwargs: dict[str, float]) -> None:
    assert Thresholds(**kwargs).as_dict() == {**Thresholds().as_dict(), **kwargs}


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"th2_m": 0.0}, "thresholds need 0 < th2 < th1 < 0.3 m"),
        ({"th2_m": 0.08}, "thresholds need 0 < th2 < th1 < 0.3 m"),
        ({"th1_m": 0.3}, "thresholds need 0 < th2 < th1 < 0.3 m"),
        ({"hover_m": 0.0}, "hover height h must lie in (0, 0.05] m, got 0.0"),
        ({"hover_m": 0.0501}, "hover height h must lie in (0, 0.05] m, got 0.0501"),
        ({"release_n": 0.0}, "forces need 0 < release < 3 grip and grip < 30 N"),
        ({"release_n": 45.0}, "forces need 0 < release < 3 grip and grip < 30 N"),
        ({"grip_n": 30.0}, "forces need 0 < release < 3 grip and grip < 30 N"),
    ],
)
def test_thresholds_out_of_bounds_are_refused(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=re.escape(message)):
        Thresholds(**kwargs)
