-- Experiments: stored randomised sweeps, one row per episode written as each one finishes.
CREATE TABLE experiments (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    status TEXT NOT NULL,          -- 'running', 'finished', 'aborted', 'failed', 'interrupted'
    reason TEXT,                   -- why it ended early (abort, engine failure, crash)
    created_at TEXT NOT NULL,
    finished_at TEXT,
    episodes INTEGER NOT NULL,     -- planned episodes
    seed INTEGER NOT NULL,
    engine TEXT NOT NULL,          -- 'local' or 'ray' of the latest run
    workers INTEGER NOT NULL,
    address TEXT,                  -- Ray cluster address, when given
    config TEXT NOT NULL,          -- JSON: episodes, seed, ranges, pneumatics, max_time_s
    provenance TEXT NOT NULL,      -- JSON: controller sha256, calibration profiles, version
    runner_pid INTEGER,            -- process running it; a dead one means it crashed
    abort_requested INTEGER NOT NULL DEFAULT 0,
    retried INTEGER NOT NULL DEFAULT 0   -- episodes re-run after their worker was lost
);

CREATE TABLE experiment_episodes (
    experiment_id INTEGER NOT NULL REFERENCES experiments (id) ON DELETE CASCADE,
    idx INTEGER NOT NULL,          -- episode number, 0-based; its seed is fixed by it
    seed INTEGER NOT NULL,
    outcome TEXT NOT NULL,         -- 'success', 'failure', 'error'
    failure_cause TEXT,            -- the reason without its numbers, for grouping
    reason TEXT,
    attempts INTEGER NOT NULL DEFAULT 1,
    sim_time_s REAL,
    wall_time_s REAL,
    max_jaw_force_n REAL,
    peak_f1 REAL,
    peak_f2 REAL,
    peak_f3 REAL,
    shape TEXT NOT NULL,
    size_x REAL NOT NULL,
    size_y REAL NOT NULL,
    size_z REAL NOT NULL,
    mass_kg REAL NOT NULL,
    friction REAL NOT NULL,
    obj_x REAL NOT NULL,
    obj_y REAL NOT NULL,
    obj_z REAL NOT NULL,
    target_x REAL NOT NULL,
    target_y REAL NOT NULL,
    target_z REAL NOT NULL,
    final_x REAL,
    final_y REAL,
    final_z REAL,
    calibration TEXT,              -- jaw/muscle profile ids the simulation reported
    task TEXT NOT NULL,            -- JSON TaskSpec: replays the episode as a trial
    finished_at TEXT NOT NULL,
    PRIMARY KEY (experiment_id, idx)
);
CREATE INDEX experiment_episodes_outcome ON experiment_episodes (experiment_id, outcome);
