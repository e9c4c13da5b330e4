"""The server's side of a running trial: what its rig process reports, stored and served.

The trial runs in its rig's process (``server.rig_process``); each step arrives here as
one row and goes to the batched writer (``StepWriter``), the trial's live feed and the 3D
view. The run's configuration and its outcome go to the trial log. Messages of one rig
process arrive in order, so a trial's steps are queued to the writer before its end is
recorded, and the end waits (bounded) for them to be committed: a trial whose steps could
not be stored ends ``failed`` naming the log. A rig process that dies mid-trial leaves
every step it sent stored and the trial ``failed`` with the reason (``lost``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from server import rig_protocol as p
from server.feeds import Feeds
from server.rig_jobs import StepRow
from server.step_writer import StepWriter
from server.steps import SEQ_INDEX, to_message
from server.trial_store import FINAL_STATUSES, TrialStore
from server.viewer import GantryViewer


@dataclass(frozen=True, slots=True)
class TrialSink:
    store: TrialStore
    writer: StepWriter
    feeds: Feeds
    viewer: GantryViewer | None

    def handle(self, message: tuple[Any, ...]) -> None:
        """One trial message of a rig process (``rig_protocol``'s trial tags)."""
        tag = message[0]
        if tag == p.STEP:
            self.step(message[1], message[2])
        elif tag == p.RECORD_RUN:
            self.store.record_run(message[1], message[2], message[3])
        elif tag == p.OPEN_FEED:
            self.feeds.open(message[1])
        elif tag == p.SHOW_TASK:
            if self.viewer is not None:
                task = message[1]
                obj, at, target = task["object"], task["object_position"], task["target_position"]
                self.viewer.show_task(obj, at, target)
        elif tag == p.FINISH:
            self.finish(*message[1:])
        else:
            raise ValueError(f"not a trial message: {tag!r}")

    def step(self, trial_id: int, row: StepRow) -> None:
        self.writer.submit(trial_id, row)
        message = to_message(row)
        text = json.dumps({"type": "step", "step": message})
        self.feeds.publish(trial_id, row[SEQ_INDEX], text)
        if self.viewer is not None:
            self.viewer.show_step(message)

    def finish(
        self,
        trial_id: int,
        status: str,
        reason: str | None,
        summary: dict[str, Any] | None,
        overruns: int,
    ) -> None:
        self.writer.sync()
        unstored = self.writer.take_failure(trial_id)
        if unstored is not None:
            status, reason = "failed", unstored
            if summary is not None:
                summary = {**summary, "success": False}
        self.store.finish(trial_id, status, reason, summary, overruns)
        self.feeds.close(trial_id)

    def lost(self, trial_id: int, reason: str, status: str = "failed") -> None:
        """The trial's rig process ended before the trial did: keep its steps, record why."""
        self.writer.sync()
        row = self.store.get(trial_id)
        if row is not None and row.status not in FINAL_STATUSES:
            self.store.finish(trial_id, status, reason, None)
        self.feeds.close(trial_id)
