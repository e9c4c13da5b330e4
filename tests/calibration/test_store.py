"""The profile store on a real SQLite file: shipped profiles, versions, activation."""

from __future__ import annotations

from pathlib import Path

import pytest

from calibration.profiles import analyse_jaw, analyse_muscle
from devices.calibration import JawCalibration, MuscleCalibration
from server.calibration_store import CalibrationStore
from server.errors import InvalidCalibration, ProfileNotFound
from tests.calibration.synthetic import jaw_rows, muscle_rows


@pytest.fixture
def store(tmp_path: Path) -> CalibrationStore:
    return CalibrationStore(tmp_path / "log.sqlite", migrate=True)


def test_shipped_profiles_are_the_device_defaults(store: CalibrationStore) -> None:
    active = store.active_calibrations()
    assert active.jaw == JawCalibration()
    assert active.muscle == MuscleCalibration()


def test_versions_count_per_kind_and_activation_moves_one_pointer(
    store: CalibrationStore,
) -> None:
    first = store.create(analyse_jaw(jaw_rows()), "first")
    second = store.create(analyse_jaw(jaw_rows(seed=9)), "second")
    sweep = store.create(analyse_muscle(muscle_rows(noise_mm=0.2)))
    assert [first["id"], second["id"], sweep["id"]] == ["jaw-1", "jaw-2", "muscle-1"]
    store.activate("jaw-2")
    active = store.active()
    assert active["jaw"]["id"] == "jaw-2" and active["muscle"]["id"] == "paper-eq9"
    models = store.active_calibrations()
    assert models.jaw.profile_id == "jaw-2"
    assert models.jaw.f == pytest.approx(second["fit"]["coefficients"]["c6"])
    store.activate("muscle-1")
    assert store.active_calibrations().muscle.max_contraction_mm == pytest.approx(
        sweep["fit"]["max_contraction_mm"]
    )
    flags = {p["id"]: p["active"] for p in store.list()}
    assert flags == {
        "paper-eq7": False,
        "jaw-1": False,
        "jaw-2": True,
        "paper-eq9": False,
        "muscle-1": True,
    }


def test_a_draft_that_is_no_usable_model_is_refused_and_nothing_stored(
    store: CalibrationStore,
) -> None:
    draft = analyse_muscle(muscle_rows())
    draft["fit"]["coefficients"]["c1"] = -1.0  # falls from dr = 0: not monotone
    with pytest.raises(InvalidCalibration, match="not a usable muscle model"):
        store.create(draft)
    assert [p["id"] for p in store.list("muscle")] == ["paper-eq9"]
    with pytest.raises(ProfileNotFound):
        store.activate("muscle-7")
    assert store.active()["muscle"]["id"] == "paper-eq9"
