-- A free-text note per trial, written from the dashboard (one row per annotated trial).
CREATE TABLE trial_notes (
    trial_id INTEGER PRIMARY KEY REFERENCES trials (id) ON DELETE CASCADE,
    note TEXT NOT NULL,
    updated_at TEXT NOT NULL
);
