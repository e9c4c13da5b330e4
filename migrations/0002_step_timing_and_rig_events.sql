-- Loop timing per step (period error, overruns) and a log of rig-level events (e-stops).
ALTER TABLE steps ADD COLUMN wall_time REAL;      -- seconds since the trial's first step
ALTER TABLE steps ADD COLUMN overrun INTEGER NOT NULL DEFAULT 0;  -- 1 if the step missed its deadline
ALTER TABLE steps ADD COLUMN obj_x REAL;          -- true object centre when the rig knows it
ALTER TABLE steps ADD COLUMN obj_y REAL;
ALTER TABLE steps ADD COLUMN obj_z REAL;
ALTER TABLE trials ADD COLUMN overruns INTEGER NOT NULL DEFAULT 0;

CREATE TABLE rig_events (
    id INTEGER PRIMARY KEY AUTOINCREMENT,
    rig TEXT NOT NULL,
    at TEXT NOT NULL,
    kind TEXT NOT NULL,      -- 'estop', 'connected', 'error', ...
    trial_id INTEGER REFERENCES trials (id),
    detail TEXT
);
