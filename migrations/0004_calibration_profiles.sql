-- Calibration profiles (jaw force Eq. 7, closure muscle Eq. 9) and which one of each kind is active.
CREATE TABLE calibration_profiles (
    id TEXT PRIMARY KEY,              -- 'paper-eq7', 'jaw-1', 'muscle-3', ...
    kind TEXT NOT NULL CHECK (kind IN ('jaw', 'muscle')),
    version INTEGER NOT NULL,         -- per kind; the shipped paper fits are version 0
    model_form TEXT NOT NULL,
    created_at TEXT NOT NULL,
    note TEXT NOT NULL DEFAULT '',
    data TEXT NOT NULL,               -- JSON rows of the measurements, canonical units
    fit TEXT NOT NULL,                -- JSON: the model and its coefficients
    statistics TEXT NOT NULL,         -- JSON: fit statistics, comparison, preview, plots
    UNIQUE (kind, version)
);

CREATE TABLE calibration_active (
    kind TEXT PRIMARY KEY CHECK (kind IN ('jaw', 'muscle')),
    profile_id TEXT NOT NULL REFERENCES calibration_profiles (id),
    activated_at TEXT NOT NULL
);

INSERT INTO calibration_profiles (id, kind, version, model_form, created_at, note, data, fit, statistics)
VALUES (
    'paper-eq7', 'jaw', 0, 'F = (c1 + c2 P^c3) (c4^(2P) l^2 + c5^P l + c6)',
    '2025-01-01T00:00:00.000+00:00',
    'the published fit (Eq. 7); its load-tester data are not included',
    '[]',
    '{"model": "eq7", "coefficients": {"c1": 0.0416, "c2": 0.505, "c3": 1.0647, "c4": 0.179, "c5": 0.891, "c6": 5.4641}}',
    '{"source": "published coefficients"}'
);

INSERT INTO calibration_profiles (id, kind, version, model_form, created_at, note, data, fit, statistics)
VALUES (
    'paper-eq9', 'muscle', 0, 'P = c6 dr^6 + c5 dr^5 + c4 dr^4 + c3 dr^3 + c2 dr^2 + c1 dr',
    '2025-01-01T00:00:00.000+00:00',
    'the published fit (Eq. 9), valid on 0..19 mm; its sweep data are not included',
    '[]',
    '{"model": "eq9", "coefficients": {"c1": 2.075, "c2": -0.364, "c3": 0.0217, "c4": 0.000937, "c5": -0.000126, "c6": 0.00000303}, "max_contraction_mm": 19.0}',
    '{"source": "published coefficients", "valid_range_mm": [0.0, 19.0], "top_pressure_psig": 9.53}'
);

INSERT INTO calibration_active (kind, profile_id, activated_at)
VALUES ('jaw', 'paper-eq7', '2025-01-01T00:00:00.000+00:00'),
       ('muscle', 'paper-eq9', '2025-01-01T00:00:00.000+00:00');
