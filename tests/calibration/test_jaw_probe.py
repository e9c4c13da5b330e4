"""The simulated indentation run measures the simulated jaw: its fit recovers the jaw model."""

from __future__ import annotations

import numpy as np
import pytest

from calibration.jaw_fit import fit_jaw
from calibration.readings import read_jaw
from devices.calibration import JawCalibration
from sim.jaw_probe import ENGAGED_MM, ProbePlan, probe_jaw
from tests.calibration.test_e2e_trials import STIFF

pytestmark = pytest.mark.slow
PRESSURES = (0.0, 0.3, 0.7, 1.0, 1.8, 2.5)


def test_a_fit_of_the_probe_run_recovers_the_sims_jaw_model() -> None:
    rows = probe_jaw(STIFF, ProbePlan(pressures_psig=PRESSURES, noise_n=0.01, seed=2))
    assert {r["pressure_psig"] for r in rows} == set(PRESSURES)
    assert all(r["indentation_mm"] >= ENGAGED_MM for r in rows)
    assert max(r["indentation_mm"] for r in rows) > 4.0  # the probe went in to nearly 5 mm
    fit = fit_jaw(read_jaw(rows))
    p, l_ = np.meshgrid(np.array(PRESSURES), np.linspace(0.5, 4.5, 9))
    expected = np.vectorize(STIFF.force)(p, l_)
    np.testing.assert_allclose(fit.predict(p.ravel(), l_.ravel()), expected.ravel(), rtol=0.01)
    stiffness = np.vectorize(STIFF.stiffness)(p, l_)
    np.testing.assert_allclose(fit.stiffness(p.ravel(), l_.ravel()), stiffness.ravel(), rtol=0.03)
    paper = np.vectorize(JawCalibration().force)(p, l_)
    assert np.all(fit.predict(p.ravel(), l_.ravel()) > 1.5 * paper.ravel())  # it measured STIFF
