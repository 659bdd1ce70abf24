INSERT OR REPLACE INTO two_grain_collisions
    (engine_version, compat_version, adhesion, dt_s, v_m_s, v_out_m_s, cor, stuck, contact_time_s, output_json, computed_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11);
