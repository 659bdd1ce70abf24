INSERT OR REPLACE INTO two_grain_sticking
    (engine_version, compat_version, adhesion, dt_s, v_stick_m_s, stuck_m_s, bounces_m_s, tolerance_m_s, collisions, computed_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10);
