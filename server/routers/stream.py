"""``WS /trials/{id}/stream``: a running trial's steps live, or a finished trial's replay.

Messages (JSON text): ``{"type": "trial", "trial": ..., "neuron_names": [...],
"command_neurons": [...]}`` first; then ``{"type": "steps", "steps": [...]}`` batches
replayed from the log and ``{"type": "step", "step": {...}}`` for each live step, in
``seq`` order without gaps or repeats; finally ``{"type": "end", "trial": ...}`` and a
normal close. A subscriber that falls too far behind is closed with code 1013.
"""

from __future__ import annotations

import asyncio
import json

from fastapi import APIRouter, WebSocket, WebSocketDisconnect
from fastapi.responses import JSONResponse

from server.auth import websocket_access
from server.feeds import TrialFeed
from server.routers.trials import trial_out
from server.supervisor import Supervisor
from server.trial_store import FINAL_STATUSES, TrialRow

router = APIRouter(tags=["trials"])
REPLAY_BATCH = 500
FEED_POLL_S = 0.02


async def _deny(websocket: WebSocket, status: int, message: str) -> None:
    await websocket.send_denial_response(
        JSONResponse({"error": "stream_refused", "message": message}, status_code=status)
    )


def _header(row: TrialRow) -> str:
    controller = row.config.get("controller", {})
    return json.dumps(
        {
            "type": "trial",
            "trial": trial_out(row).model_dump(mode="json"),
            "neuron_names": row.neuron_names,
            "command_neurons": controller.get("command_neurons", []),
        }
    )


async def _replay(websocket: WebSocket, sup: Supervisor, trial_id: int, up_to: int | None) -> None:
    """Send the logged steps in batches, read and encoded off the event loop."""

    def batch(after: int) -> tuple[int, str | None]:
        steps = sup.store.steps(trial_id, after_seq=after, up_to_seq=up_to, limit=REPLAY_BATCH)
        if not steps:
            return after, None
        return steps[-1]["seq"], json.dumps({"type": "steps", "steps": steps})

    after = -1
    while True:
        after, text = await asyncio.to_thread(batch, after)
        if text is None:
            return
        await websocket.send_text(text)


async def _live_feed(sup: Supervisor, trial_id: int) -> TrialFeed | None:
    """The feed of a queued or running trial once its run has started (None once it ended)."""
    while True:
        feed = sup.feeds.get(trial_id)
        if feed is not None:
            return feed
        row = sup.store.get(trial_id)
        if row is None or row.status in FINAL_STATUSES:
            return None
        await asyncio.sleep(FEED_POLL_S)


@router.websocket("/trials/{trial_id}/stream")
async def stream_trial(websocket: WebSocket, trial_id: str) -> None:
    """``trial_id`` is parsed here, so that a malformed one is refused with a JSON body."""
    sup: Supervisor = websocket.app.state.supervisor
    refusal, subprotocol = websocket_access(websocket)
    if refusal is not None:
        await _deny(websocket, *refusal)
        return
    digits = trial_id.isascii() and trial_id.isdigit() and len(trial_id) <= 19
    number = int(trial_id) if digits else 0
    if not 1 <= number <= 2**62 or sup.store.get(number) is None:
        await _deny(websocket, 404, f"no trial with id {trial_id[:40]!r}")
        return
    await _serve(websocket, sup, number, subprotocol)


async def _serve(
    websocket: WebSocket, sup: Supervisor, trial_id: int, subprotocol: str | None
) -> None:
    await websocket.accept(subprotocol=subprotocol)
    try:
        feed = await _live_feed(sup, trial_id)
        if feed is None:
            row = sup.trial(trial_id)
            await websocket.send_text(_header(row))
            await _replay(websocket, sup, trial_id, None)
        else:
            sub = feed.subscribe()
            try:
                await websocket.send_text(_header(sup.trial(trial_id)))
                await asyncio.to_thread(sup.writer.sync)
                await _replay(websocket, sup, trial_id, sub.start_seq)
                while (item := await sub.queue.get()) is not None:
                    await websocket.send_text(item[1])
            finally:
                feed.unsubscribe(sub)
            if sub.dropped:
                await websocket.close(1013, "subscriber fell too far behind the trial")
                return
        final = sup.trial(trial_id)
        await websocket.send_text(
            json.dumps({"type": "end", "trial": trial_out(final).model_dump(mode="json")})
        )
        await websocket.close(1000)
    except WebSocketDisconnect:
        return
