"""Trials: create, list, inspect, abort, and their logged steps as JSON or streamed CSV.

The small reads (list, one trial) are ``async``: they take well under a millisecond of
SQLite on the event loop, which costs less than two hops through the thread pool when
twenty clients poll at once. Step reads, which can be large, run in the thread pool.
"""

from __future__ import annotations

import csv
import io
import logging
import sqlite3
from collections.abc import Iterator
from typing import Annotated, Any

from fastapi import APIRouter, Body, Path, Query
from fastapi.responses import StreamingResponse

from server.deps import MUTATION, SupervisorDep
from server.models import (
    ErrorOut,
    RigName,
    StepsOut,
    TrialOut,
    TrialPage,
    TrialRequest,
    TrialStatus,
)
from server.steps import csv_fields, csv_header
from server.trial_store import TrialRow

log = logging.getLogger(__name__)
router = APIRouter(tags=["trials"])
NOT_FOUND: dict[int | str, dict[str, Any]] = {
    404: {"model": ErrorOut, "description": "no such trial"}
}
CSV_BATCH = 500
TrialId = Annotated[int, Path(ge=1, le=2**62, description="trial id")]


class ExportCutOff(Exception):
    """Raised inside a started CSV stream; the server then drops the connection."""


def trial_out(row: TrialRow, steps: int | None = None) -> TrialOut:
    return TrialOut.model_validate(
        {
            "id": row.id,
            "rig": row.rig,
            "status": row.status,
            "reason": row.reason,
            "created_at": row.created_at,
            "started_at": row.started_at,
            "finished_at": row.finished_at,
            "config": row.config,
            "summary": row.summary,
            "overruns": row.overruns,
            "steps": steps,
        }
    )


@router.post(
    "/trials",
    status_code=201,
    dependencies=MUTATION,
    responses={
        409: {"model": ErrorOut, "description": "rig busy (running trial id in detail)"},
        422: {"model": ErrorOut, "description": "invalid request (field and reason)"},
        503: {"model": ErrorOut, "description": "the trial log cannot be written now"},
    },
)
def create_trial(
    sup: SupervisorDep, request: Annotated[TrialRequest | None, Body()] = None
) -> TrialOut:
    """Start a trial now, or queue it behind the running one when ``queue`` is true.

    Every field is optional: no body at all is the same as ``{}``.
    """
    return trial_out(sup.create_trial(request or TrialRequest.model_validate({})))


@router.get("/trials")
async def list_trials(
    sup: SupervisorDep,
    status: TrialStatus | None = None,
    rig: RigName | None = None,
    limit: Annotated[int, Query(ge=1, le=500)] = 50,
    offset: Annotated[int, Query(ge=0, le=2**31)] = 0,
) -> TrialPage:
    """Trials, newest first, filtered by status and rig."""
    rows, total = sup.store.list_trials(status=status, rig=rig, limit=limit, offset=offset)
    return TrialPage(items=[trial_out(r) for r in rows], total=total, limit=limit, offset=offset)


@router.get("/trials/{trial_id}", responses=NOT_FOUND)
async def get_trial(trial_id: TrialId, sup: SupervisorDep) -> TrialOut:
    """Status, full configuration and summary (success, phases with times, max forces)."""
    row = sup.trial(trial_id)
    return trial_out(row, sup.store.step_count(trial_id))


@router.post("/trials/{trial_id}/abort", dependencies=MUTATION, responses=NOT_FOUND)
async def abort_trial(trial_id: TrialId, sup: SupervisorDep) -> TrialOut:
    """Abort a queued or running trial (the rig is left safe); a finished trial is returned."""
    return trial_out(await sup.abort(trial_id))


@router.get("/trials/{trial_id}/steps", responses=NOT_FOUND)
def get_steps(
    trial_id: TrialId,
    sup: SupervisorDep,
    t_from: Annotated[float | None, Query(allow_inf_nan=False)] = None,
    t_to: Annotated[float | None, Query(allow_inf_nan=False)] = None,
    after_seq: Annotated[int, Query(ge=-1, le=2**62)] = -1,
    limit: Annotated[int, Query(ge=1, le=10000)] = 1000,
) -> StepsOut:
    """Logged steps in a time range (seconds of rig time), paged by ``after_seq``."""
    row = sup.trial(trial_id)
    steps = sup.store.steps(trial_id, t_from=t_from, t_to=t_to, after_seq=after_seq, limit=limit)
    next_after = steps[-1]["seq"] if len(steps) == limit else None
    return StepsOut.model_validate(
        {
            "trial_id": trial_id,
            "neuron_names": row.neuron_names,
            "steps": steps,
            "next_after_seq": next_after,
        }
    )


@router.get(
    "/trials/{trial_id}/steps.csv",
    responses={**NOT_FOUND, 200: {"content": {"text/csv": {}}, "description": "every step"}},
    response_class=StreamingResponse,
)
def export_steps_csv(trial_id: TrialId, sup: SupervisorDep) -> StreamingResponse:
    """Every logged step as CSV, streamed page by page (one ``a_<neuron>`` column per neuron).

    If reading the log fails once the answer has started, the connection is dropped
    without the final chunk, so a client can tell a cut export from a complete one.
    """
    row = sup.trial(trial_id)
    rows = sup.store.iter_step_rows(trial_id)

    def chunks() -> Iterator[str]:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(csv_header(row.neuron_names))
        try:
            for count, values in enumerate(rows, start=1):
                writer.writerow(csv_fields(values))
                if count % CSV_BATCH == 0:
                    yield buffer.getvalue()
                    buffer.seek(0)
                    buffer.truncate()
        except sqlite3.Error as exc:
            log.error("CSV export of trial %d cut off: %s", trial_id, exc)
            raise ExportCutOff(f"trial {trial_id}: {exc}") from None
        yield buffer.getvalue()

    return StreamingResponse(
        chunks(),
        media_type="text/csv",
        headers={"Content-Disposition": f'attachment; filename="trial-{trial_id}-steps.csv"'},
    )
