-- Two-grain head-on collisions (`impact collide`) run by `sweep report`, so that a report can be
-- regenerated from the database alone: coefficients of restitution at chosen speeds and the
-- sticking velocity found by bisection, per engine, adhesion preset and time step. They describe
-- the engine's contact model, not one sweep, so they are not tied to a sweep.

-- Every collision that was run (the COR table and the bisection steps alike).
CREATE TABLE two_grain_collisions (
    engine_version  TEXT    NOT NULL,
    compat_version  INTEGER NOT NULL,
    -- `impact collide --adhesion`: eq2 or dmt-reduced.
    adhesion        TEXT    NOT NULL,
    dt_s            REAL    NOT NULL,
    -- Relative approach speed (m/s).
    v_m_s           REAL    NOT NULL,
    v_out_m_s       REAL    NOT NULL,
    cor             REAL    NOT NULL,
    stuck           INTEGER NOT NULL,
    contact_time_s  REAL,
    -- The engine's whole JSON answer.
    output_json     TEXT    NOT NULL,
    computed_ms     INTEGER NOT NULL,
    PRIMARY KEY (engine_version, compat_version, adhesion, dt_s, v_m_s)
);

-- The head-on sticking velocity: the pair sticks at stuck_m_s and bounces at bounces_m_s, with
-- bounces_m_s − stuck_m_s ≤ tolerance_m_s; v_stick_m_s is the midpoint.
CREATE TABLE two_grain_sticking (
    engine_version  TEXT    NOT NULL,
    compat_version  INTEGER NOT NULL,
    adhesion        TEXT    NOT NULL,
    dt_s            REAL    NOT NULL,
    v_stick_m_s     REAL    NOT NULL,
    stuck_m_s       REAL    NOT NULL,
    bounces_m_s     REAL    NOT NULL,
    tolerance_m_s   REAL    NOT NULL,
    collisions      INTEGER NOT NULL,
    computed_ms     INTEGER NOT NULL,
    PRIMARY KEY (engine_version, compat_version, adhesion, dt_s)
);
