-- Trials and their control steps: the first schema of the trial log.
CREATE TABLE trials (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    rig TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN
        ('queued', 'running', 'succeeded', 'failed', 'aborted', 'interrupted')),
    reason TEXT,
    created_at TEXT NOT NULL,
    started_at TEXT,
    finished_at TEXT,
    config TEXT NOT NULL,          -- JSON: the trial's full configuration
    neuron_names TEXT NOT NULL DEFAULT '[]',  -- JSON list, the order of steps.activities
    summary TEXT                    -- JSON: outcome, phases, durations, max forces
);

CREATE INDEX trials_status_rig ON trials (status, rig, id);

-- One row per control step. activities is a JSON list aligned with trials.neuron_names.
CREATE TABLE steps (
    trial_id INTEGER NOT NULL REFERENCES trials (id) ON DELETE CASCADE,
    seq INTEGER NOT NULL,
    t REAL NOT NULL,
    phase INTEGER NOT NULL,
    x_g REAL NOT NULL, y_g REAL NOT NULL, z_g REAL NOT NULL,
    x_o REAL NOT NULL, y_o REAL NOT NULL, z_o REAL NOT NULL,
    x_t REAL NOT NULL, y_t REAL NOT NULL, z_t REAL NOT NULL,
    f1 REAL NOT NULL, f2 REAL NOT NULL, f3 REAL NOT NULL,
    activities TEXT NOT NULL,
    x_c REAL NOT NULL, y_c REAL NOT NULL, z_c REAL NOT NULL, jaw_c REAL NOT NULL,
    sent_x REAL NOT NULL, sent_y REAL NOT NULL, sent_z REAL NOT NULL, sent_jaw REAL NOT NULL,
    p_muscle REAL NOT NULL, p_jaw1 REAL NOT NULL, p_jaw2 REAL NOT NULL, p_jaw3 REAL NOT NULL,
    contraction_mm REAL NOT NULL,
    PRIMARY KEY (trial_id, seq)
) WITHOUT ROWID;
