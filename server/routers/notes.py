"""Free-text notes on trials: read with the trials list, written from the dashboard."""

from __future__ import annotations

from fastapi import APIRouter
from pydantic import BaseModel, Field

from server import trial_notes
from server.deps import MUTATION, SupervisorDep
from server.routers.trials import NOT_FOUND, TrialId

router = APIRouter(tags=["trials"])


class NoteIn(BaseModel):
    note: str = Field(
        max_length=trial_notes.MAX_NOTE_CHARS, description="free text; empty removes the note"
    )


class NoteOut(BaseModel):
    trial_id: int
    note: str
    updated_at: str | None = Field(description="when the note was last written (UTC)")


@router.get("/notes")
def list_notes(sup: SupervisorDep) -> dict[int, str]:
    """Every trial's note, by trial id (trials without a note are left out)."""
    return trial_notes.all_notes(sup.store.path)


@router.get("/trials/{trial_id}/note", responses=NOT_FOUND)
def get_note(trial_id: TrialId, sup: SupervisorDep) -> NoteOut:
    sup.trial(trial_id)
    note, updated_at = trial_notes.get_note(sup.store.path, trial_id)
    return NoteOut(trial_id=trial_id, note=note, updated_at=updated_at)


@router.put("/trials/{trial_id}/note", dependencies=MUTATION, responses=NOT_FOUND)
def put_note(trial_id: TrialId, body: NoteIn, sup: SupervisorDep) -> NoteOut:
    """Replace the trial's note (any status, also while it runs)."""
    sup.trial(trial_id)
    text = body.note.strip()
    written = trial_notes.set_note(sup.store.path, trial_id, text)
    return NoteOut(trial_id=trial_id, note=text, updated_at=written)
