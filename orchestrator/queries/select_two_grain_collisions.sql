SELECT engine_version, compat_version, adhesion, dt_s, v_m_s, v_out_m_s, cor, stuck, contact_time_s
FROM two_grain_collisions
WHERE engine_version = ?1 AND compat_version = ?2 AND dt_s = ?3
ORDER BY adhesion, v_m_s;
