"""Calibration profiles in the trial-log database: stored fits and the active one of each kind.

Profiles are written once and never changed; activating one only moves the kind's pointer
in ``calibration_active``. Every call opens its own short-lived connection, so the API's
threads, the CLI and the rig threads (which read the active models when a trial starts)
never share one. A draft is validated (its models built) before anything is written.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from calibration.profiles import KINDS, jaw_calibration, muscle_calibration
from devices.calibration import JawCalibration, MuscleCalibration
from server import db as dbmod
from server.errors import InvalidCalibration, ProfileNotFound
from server.trial_store import utc_now

T = TypeVar("T")
SUMMARY_STATISTICS = ("rmse", "r_squared", "adj_r_squared", "valid_range_mm", "top_pressure_psig")


@dataclass(frozen=True, slots=True)
class ActiveCalibrations:
    """The models a trial starting now runs with."""

    jaw: JawCalibration
    muscle: MuscleCalibration


CalibrationSource = Callable[[], ActiveCalibrations]
"""Where a rig provider gets the models of the trial it is about to start."""


def paper_calibrations() -> ActiveCalibrations:
    return ActiveCalibrations(JawCalibration(), MuscleCalibration())


def _profile(row: sqlite3.Row, active: set[str], *, full: bool) -> dict[str, Any]:
    stats = json.loads(row["statistics"])
    profile: dict[str, Any] = {
        "id": row["id"],
        "kind": row["kind"],
        "version": row["version"],
        "model_form": row["model_form"],
        "created_at": row["created_at"],
        "note": row["note"],
        "active": row["id"] in active,
        "fit": json.loads(row["fit"]),
        "summary": {k: stats[k] for k in SUMMARY_STATISTICS if k in stats},
    }
    if full:
        profile["data"] = json.loads(row["data"])
        profile["statistics"] = stats
    return profile


def _model(
    build: Callable[[Mapping[str, Any], str], T], kind: str, fit: Mapping[str, Any], profile_id: str
) -> T:
    try:
        return build(fit, profile_id)
    except (KeyError, TypeError, ValueError) as exc:
        raise InvalidCalibration(
            f"profile {profile_id!r} is not a usable {kind} model: {exc}"
        ) from None


def jaw_model(fit: Mapping[str, Any], profile_id: str) -> JawCalibration:
    """The jaw model of a stored fit; ``InvalidCalibration`` if it cannot be one."""
    return _model(jaw_calibration, "jaw", fit, profile_id)


def muscle_model(fit: Mapping[str, Any], profile_id: str) -> MuscleCalibration:
    """The muscle model of a stored fit; ``InvalidCalibration`` if it cannot be one."""
    return _model(muscle_calibration, "muscle", fit, profile_id)


def check_model(kind: str, fit: Mapping[str, Any], profile_id: str) -> None:
    if kind == "jaw":
        jaw_model(fit, profile_id)
    else:
        muscle_model(fit, profile_id)


class CalibrationStore:
    def __init__(self, path: Path | str, *, migrate: bool = False) -> None:
        self.path = path
        if migrate:
            dbmod.connect(path, migrate=True).close()

    @contextmanager
    def _conn(self) -> Iterator[sqlite3.Connection]:
        db = dbmod.connect(self.path)
        conn = db.conn
        conn.row_factory = sqlite3.Row
        try:
            yield conn
        finally:
            conn.close()

    @staticmethod
    def _active_ids(conn: sqlite3.Connection) -> dict[str, str]:
        return {
            r["kind"]: r["profile_id"] for r in conn.execute("SELECT * FROM calibration_active")
        }

    def list(self, kind: str | None = None) -> list[dict[str, Any]]:
        with self._conn() as conn:
            active = set(self._active_ids(conn).values())
            sql = "SELECT * FROM calibration_profiles"
            rows = conn.execute(
                sql + (" WHERE kind = ?" if kind else "") + " ORDER BY kind, version",
                [kind] if kind else [],
            ).fetchall()
            return [_profile(r, active, full=False) for r in rows]

    def get(self, profile_id: str) -> dict[str, Any]:
        with self._conn() as conn:
            row = conn.execute(
                "SELECT * FROM calibration_profiles WHERE id = ?", [profile_id]
            ).fetchone()
            if row is None:
                raise ProfileNotFound(
                    f"no calibration profile {profile_id!r}", profile_id=profile_id
                )
            return _profile(row, set(self._active_ids(conn).values()), full=True)

    def create(self, draft: Mapping[str, Any], note: str = "") -> dict[str, Any]:
        """Store a draft of ``calibration.profiles.analyse`` as the kind's next version."""
        kind = draft["kind"]
        if kind not in KINDS:
            raise InvalidCalibration(
                f"unknown calibration kind {kind!r} (known: {', '.join(KINDS)})"
            )
        check_model(kind, draft["fit"], "draft")
        with self._conn() as conn:
            conn.execute("BEGIN IMMEDIATE")
            (version,) = conn.execute(
                "SELECT COALESCE(MAX(version), 0) + 1 FROM calibration_profiles WHERE kind = ?",
                [kind],
            ).fetchone()
            profile_id = f"{kind}-{version}"
            conn.execute(
                "INSERT INTO calibration_profiles (id, kind, version, model_form, created_at,"
                " note, data, fit, statistics) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                [
                    profile_id,
                    kind,
                    version,
                    draft["model_form"],
                    utc_now(),
                    note,
                    json.dumps(draft["data"]),
                    json.dumps(draft["fit"]),
                    json.dumps(draft["statistics"]),
                ],
            )
            conn.commit()
        return self.get(profile_id)

    def activate(self, profile_id: str) -> dict[str, Any]:
        profile = self.get(profile_id)
        check_model(profile["kind"], profile["fit"], profile_id)
        with self._conn() as conn:
            conn.execute(
                "INSERT INTO calibration_active (kind, profile_id, activated_at) VALUES (?, ?, ?)"
                " ON CONFLICT (kind) DO UPDATE SET profile_id = excluded.profile_id,"
                " activated_at = excluded.activated_at",
                [profile["kind"], profile_id, utc_now()],
            )
            conn.commit()
        return self.get(profile_id)

    def active(self) -> dict[str, dict[str, Any]]:
        with self._conn() as conn:
            ids = self._active_ids(conn)
        return {kind: self.get(ids[kind]) for kind in KINDS if kind in ids}

    def active_calibrations(self) -> ActiveCalibrations:
        """The active jaw and muscle models (the paper's where none is active)."""
        with self._conn() as conn:
            ids = self._active_ids(conn)
            fits = {
                r["kind"]: (r["id"], json.loads(r["fit"]))
                for r in conn.execute(
                    "SELECT id, kind, fit FROM calibration_profiles WHERE id IN (?, ?)",
                    [ids.get("jaw", ""), ids.get("muscle", "")],
                )
            }
        return ActiveCalibrations(
            jaw_model(fits["jaw"][1], fits["jaw"][0]) if "jaw" in fits else JawCalibration(),
            muscle_model(fits["muscle"][1], fits["muscle"][0])
            if "muscle" in fits
            else MuscleCalibration(),
        )
