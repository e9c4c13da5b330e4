"""``GET /trials/{id}/figure.svg|pdf``: the paper's Fig. 7 and Fig. 9 panels of stored trials.

Drawing takes matplotlib a second or so, so the endpoint is synchronous (thread pool).
``compare`` overlays further trials on the first one.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query
from fastapi.responses import Response

from server.deps import SupervisorDep
from server.errors import InvalidTrial
from server.figure import FigureFormat, TrialSeries, render_figure
from server.models import ErrorOut
from server.routers.trials import TrialId

router = APIRouter(tags=["trials"])
MAX_TRIALS = 6
MEDIA = {"svg": "image/svg+xml", "pdf": "application/pdf"}


def parse_ids(text: str) -> list[int]:
    """``"3,5"`` as ``[3, 5]``; anything else is a 422 naming the ``compare`` field."""
    try:
        ids = [int(part) for part in text.split(",") if part.strip()]
    except ValueError:
        raise InvalidTrial("compare", "trial ids separated by commas, e.g. 3,5") from None
    if not all(1 <= i <= 2**62 for i in ids) or len(ids) >= MAX_TRIALS:
        raise InvalidTrial("compare", f"1 to {MAX_TRIALS - 1} trial ids")
    return ids


@router.get(
    "/trials/{trial_id}/figure.{fmt}",
    response_class=Response,
    responses={
        200: {"content": {m: {} for m in MEDIA.values()}, "description": "the figure"},
        404: {"model": ErrorOut, "description": "no such trial"},
        422: {"model": ErrorOut, "description": "bad compare list or a trial without steps"},
    },
)
def trial_figure(
    trial_id: TrialId,
    fmt: FigureFormat,
    sup: SupervisorDep,
    compare: Annotated[str, Query(max_length=200, description="more trial ids: 3,5")] = "",
) -> Response:
    """Fig. 7 (command neurons) and Fig. 9 (position, radial, pressures, forces) panels."""
    series: list[TrialSeries] = []
    for tid in [trial_id, *parse_ids(compare)]:
        row = sup.trial(tid)
        trial = TrialSeries.load(row, sup.store.iter_step_rows(tid))
        if not trial.columns["t"]:
            raise InvalidTrial("trial_id", f"trial {tid} has no logged steps to draw")
        series.append(trial)
    name = "-".join(str(s.row.id) for s in series)
    headers: dict[str, Any] = {"Content-Disposition": f'inline; filename="trial-{name}.{fmt}"'}
    return Response(render_figure(series, fmt), media_type=MEDIA[fmt], headers=headers)
