"""Calibration profiles: fit measurements into profiles, list and inspect them, activate one.

``POST /calibrations/jaw`` and ``/calibrations/muscle`` take the measurements as
``text/csv`` (a header line, one reading per row) or JSON (a list of row objects, or
``{"rows": [...], "note": "..."}``), fit them and store the result as the kind's next
profile. ``.../preview`` fits without storing (what the wizard shows before saving; it
needs the token too, since a fit costs CPU). Bad
data answer 422 naming the problem and store nothing. The active profile of each kind is
what trials starting afterwards run with.
"""

from __future__ import annotations

import json
from typing import Annotated, Any, Literal

from fastapi import APIRouter, Depends, Path, Query, Request
from fastapi.concurrency import run_in_threadpool
from fastapi.responses import Response

from calibration.errors import CalibrationError
from calibration.figures import FIGURES, figure_svg
from calibration.profiles import analyse
from calibration.tables import parse_csv, parse_json_rows
from server.calibration_store import CalibrationStore
from server.deps import MUTATION
from server.errors import InvalidCalibration
from server.models import ErrorOut
from server.routers import calibration_sweeps, jaw_runs

router = APIRouter(prefix="/calibrations", tags=["calibrations"])
router.include_router(calibration_sweeps.router, prefix="/muscle/sweeps")
router.include_router(jaw_runs.router, prefix="/jaw/runs")
Kind = Literal["jaw", "muscle"]
ProfileId = Annotated[str, Path(min_length=1, max_length=64, description="profile id")]
MAX_BODY_BYTES = 5_000_000
_JSON_ROWS = {"type": "array", "items": {"type": "object", "additionalProperties": True}}
MEASUREMENTS: dict[str, Any] = {
    "requestBody": {
        "required": True,
        "description": "The measurements: CSV with a header (jaw: pressure_psig,"
        " indentation_mm, force_n[, repeat]; muscle: pressure_psig, diameter_mm), or JSON"
        " rows. Other unambiguous spellings and units are converted (pressure_kpa,"
        " indentation_m, ...).",
        "content": {
            "text/csv": {"schema": {"type": "string"}},
            "application/json": {
                "schema": {
                    "oneOf": [
                        _JSON_ROWS,
                        {
                            "type": "object",
                            "properties": {"rows": _JSON_ROWS, "note": {"type": "string"}},
                            "required": ["rows"],
                        },
                    ]
                }
            },
        },
    }
}
ERRORS: dict[int | str, dict[str, Any]] = {
    422: {"model": ErrorOut, "description": "data that cannot be read or fitted"}
}
NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such profile"}
}


def get_store(request: Request) -> CalibrationStore:
    return CalibrationStore(request.app.state.settings.db)


StoreDep = Annotated[CalibrationStore, Depends(get_store)]


async def _rows(request: Request) -> tuple[list[dict[str, Any]], str | None]:
    """The body's rows, and the note a JSON body carries."""
    body = await request.body()
    if len(body) > MAX_BODY_BYTES:
        raise InvalidCalibration(f"the data are larger than {MAX_BODY_BYTES} bytes")
    media = request.headers.get("content-type", "").split(";")[0].strip().lower()
    try:
        if media in ("text/csv", "text/plain", "application/csv"):
            return parse_csv(body.decode("utf-8-sig")), None
        if media == "application/json":
            payload = json.loads(body)
            note = payload.get("note") if isinstance(payload, dict) else None
            return parse_json_rows(payload), note if isinstance(note, str) else None
    except UnicodeDecodeError:
        raise InvalidCalibration("the CSV is not UTF-8 text", problem="invalid_data") from None
    except json.JSONDecodeError as exc:
        raise InvalidCalibration(f"the body is not JSON: {exc}", problem="invalid_data") from None
    except CalibrationError as exc:
        raise InvalidCalibration(exc.message, problem=exc.problem) from None
    raise InvalidCalibration(
        f"unsupported content type {media or 'none'!r}: send text/csv or application/json",
        problem="invalid_data",
    )


async def _analyse(kind: str, request: Request) -> tuple[dict[str, Any], str | None]:
    rows, note = await _rows(request)
    try:
        return await run_in_threadpool(analyse, kind, rows), note
    except CalibrationError as exc:
        raise InvalidCalibration(exc.message, problem=exc.problem) from None


@router.post(
    "/{kind}/preview",
    dependencies=MUTATION,  # stores nothing, but a fit costs CPU: not for anyone who asks
    openapi_extra=MEASUREMENTS,
    responses=ERRORS,
    summary="Fit measurements without storing them",
)
async def preview(
    kind: Kind,
    request: Request,
    figures: Annotated[bool, Query(description="include the SVG figures")] = False,
) -> dict[str, Any]:
    """What was read, the fit with its statistics, the model comparison and the plot data."""
    draft, _ = await _analyse(kind, request)
    if figures:
        draft["figures"] = await run_in_threadpool(
            lambda: {name: figure_svg(draft, name) for name in FIGURES[kind]}
        )
    return draft


@router.post(
    "/{kind}",
    status_code=201,
    dependencies=MUTATION,
    openapi_extra=MEASUREMENTS,
    responses=ERRORS,
    summary="Fit measurements and store them as a new profile",
)
async def create(
    kind: Kind,
    request: Request,
    store: StoreDep,
    note: Annotated[str | None, Query(max_length=500)] = None,
    activate: Annotated[bool, Query(description="make it the active profile")] = False,
) -> dict[str, Any]:
    draft, body_note = await _analyse(kind, request)
    profile = await run_in_threadpool(store.create, draft, note or body_note or "")
    if activate:
        profile = await run_in_threadpool(store.activate, profile["id"])
    return profile


@router.get("", summary="List the profiles (without their data)")
def list_profiles(store: StoreDep, kind: Kind | None = None) -> list[dict[str, Any]]:
    return store.list(kind)


@router.get("/active", summary="The active jaw and muscle profiles")
def active(store: StoreDep) -> dict[str, dict[str, Any]]:
    return store.active()


@router.get("/{profile_id}", responses=NOT_FOUND, summary="One profile with data and statistics")
def get_profile(profile_id: ProfileId, store: StoreDep) -> dict[str, Any]:
    return store.get(profile_id)


@router.get(
    "/{profile_id}/figures/{name}.svg",
    responses={**NOT_FOUND, 200: {"content": {"image/svg+xml": {}}}},
    response_class=Response,
    summary="A figure of a profile: fit, residuals, stiffness (jaw)",
)
def figure(profile_id: ProfileId, name: str, store: StoreDep) -> Response:
    profile = store.get(profile_id)
    try:
        svg = figure_svg(profile, name)
    except CalibrationError as exc:
        raise InvalidCalibration(exc.message, problem=exc.problem) from None
    return Response(svg, media_type="image/svg+xml")


@router.post(
    "/{profile_id}/activate",
    dependencies=MUTATION,
    responses=NOT_FOUND,
    summary="Make a profile the active one of its kind (from the next trial on)",
)
def activate_profile(profile_id: ProfileId, store: StoreDep) -> dict[str, Any]:
    return store.activate(profile_id)
