-- The sweep job store. Only the orchestrator writes it; workers talk through run directories.
-- Times are integer milliseconds since the Unix epoch; physical values are SI (names say so).

-- One row per study (spec name). The spec text is kept so a database explains itself.
CREATE TABLE sweeps (
    id              INTEGER PRIMARY KEY,
    name            TEXT    NOT NULL UNIQUE,
    spec_path       TEXT    NOT NULL,
    spec_sha256     TEXT    NOT NULL,
    spec_toml       TEXT    NOT NULL,
    compat_version  INTEGER NOT NULL,
    engine_version  TEXT    NOT NULL,
    created_ms      INTEGER NOT NULL,
    updated_ms      INTEGER NOT NULL
);

-- Targets, keyed by the hash of their parameters and the compat version. The cached dump file
-- (cache/targets/<hash>.dump) is the truth about whether a target is built; this row keeps what
-- `impact target --json` printed about it.
CREATE TABLE targets (
    hash            TEXT    PRIMARY KEY,
    params_json     TEXT    NOT NULL,
    info_json       TEXT,
    built_ms        INTEGER
);

-- Jobs are global: a job is its identity (hash of canonical parameters + compat version), so a
-- job that is done is done for every sweep that contains it.
CREATE TABLE jobs (
    hash            TEXT    PRIMARY KEY,
    params_json     TEXT    NOT NULL,
    target_hash     TEXT    NOT NULL REFERENCES targets(hash),
    np              INTEGER NOT NULL,
    v_m_s           REAL    NOT NULL,
    shift_x_m       REAL    NOT NULL,
    shift_y_m       REAL    NOT NULL,
    seed            INTEGER NOT NULL,
    steps           INTEGER NOT NULL,
    dt_s            REAL    NOT NULL,
    state           TEXT    NOT NULL DEFAULT 'pending'
                    CHECK (state IN ('pending', 'running', 'done', 'failed')),
    -- Launches so far (the attempt number of the latest launch).
    attempt         INTEGER NOT NULL DEFAULT 0,
    -- Retryable failures so far; the job fails when this reaches max_attempts.
    failures        INTEGER NOT NULL DEFAULT 0,
    max_attempts    INTEGER NOT NULL,
    -- The claim: which orchestrator instance runs it, and its liveness.
    owner           TEXT,
    owner_pid       INTEGER,
    owner_host      TEXT,
    claimed_ms      INTEGER,
    heartbeat_ms    INTEGER,
    last_error      TEXT,
    created_ms      INTEGER NOT NULL,
    updated_ms      INTEGER NOT NULL
);
CREATE INDEX jobs_by_state ON jobs(state);

-- Which jobs make up which sweep, in grid order.
CREATE TABLE sweep_jobs (
    sweep_id        INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    job_hash        TEXT    NOT NULL REFERENCES jobs(hash),
    position        INTEGER NOT NULL,
    impact_index    INTEGER NOT NULL,
    spectrum        INTEGER NOT NULL DEFAULT 0,
    PRIMARY KEY (sweep_id, job_hash)
);
CREATE INDEX sweep_jobs_by_position ON sweep_jobs(sweep_id, position);

-- Every launch of a job and how it ended.
CREATE TABLE attempts (
    id              INTEGER PRIMARY KEY,
    job_hash        TEXT    NOT NULL REFERENCES jobs(hash),
    number          INTEGER NOT NULL,
    owner           TEXT    NOT NULL,
    backend         TEXT    NOT NULL,
    resumed         INTEGER NOT NULL,
    started_ms      INTEGER NOT NULL,
    ended_ms        INTEGER,
    exit_code       INTEGER,
    outcome         TEXT    NOT NULL DEFAULT 'running'
                    CHECK (outcome IN ('running', 'done', 'adopted', 'retryable', 'fatal', 'interrupted', 'lost')),
    error           TEXT,
    UNIQUE (job_hash, number)
);

-- One row per finished job: the observables as columns, the whole result.json as text.
-- `ingestions` counts how often the same result was ingested (idempotence: values never change).
CREATE TABLE results (
    job_hash                  TEXT    PRIMARY KEY REFERENCES jobs(hash),
    ingested_ms               INTEGER NOT NULL,
    ingestions                INTEGER NOT NULL DEFAULT 1,
    impact_energy_j           REAL    NOT NULL,
    volume_m3                 REAL    NOT NULL,
    depth_m                   REAL    NOT NULL,
    radius_m                  REAL    NOT NULL,
    aspect_ratio              REAL,
    ellipsoid_volume_m3       REAL,
    ejecta_yield              REAL    NOT NULL,
    from_projectile           REAL,
    from_target               REAL,
    spectrum_u_j              REAL,
    mean_origin_depth_m       REAL,
    energy_fraction           REAL,
    target_grains             REAL,
    target_filling_factor     REAL,
    target_mean_coordination  REAL,
    surface_z_m               REAL,
    steps                     REAL,
    wall_s                    REAL,
    particle_steps_per_s      REAL,
    engine_version            TEXT,
    result_json               TEXT    NOT NULL
);

-- Power-law fits of a sweep (replaced by every `sweep fit`).
CREATE TABLE fits (
    sweep_id        INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    quantity        TEXT    NOT NULL,
    against         TEXT    NOT NULL,
    regime          TEXT    NOT NULL,
    form            TEXT    NOT NULL CHECK (form IN ('single', 'joint')),
    exponent        REAL    NOT NULL,
    ci_lo           REAL,
    ci_hi           REAL,
    prefactor       REAL    NOT NULL,
    points          INTEGER NOT NULL,
    cells           INTEGER NOT NULL,
    excluded        INTEGER NOT NULL,
    r2              REAL,
    bootstrap       INTEGER NOT NULL,
    seed            INTEGER NOT NULL,
    computed_ms     INTEGER NOT NULL,
    PRIMARY KEY (sweep_id, quantity, against, regime)
);

-- Ejecta energy spectra f(E) ∝ E/(E+U)³ fitted per cell, impacts pooled (Fig. 10a).
CREATE TABLE spectrum_fits (
    sweep_id        INTEGER NOT NULL REFERENCES sweeps(id) ON DELETE CASCADE,
    np              INTEGER NOT NULL,
    v_m_s           REAL    NOT NULL,
    u_j             REAL    NOT NULL,
    ci_lo           REAL,
    ci_hi           REAL,
    ejecta          INTEGER NOT NULL,
    impacts         INTEGER NOT NULL,
    computed_ms     INTEGER NOT NULL,
    PRIMARY KEY (sweep_id, np, v_m_s)
);
