SELECT engine_version, compat_version, adhesion, dt_s, v_stick_m_s, stuck_m_s, bounces_m_s, tolerance_m_s, collisions
FROM two_grain_sticking
WHERE engine_version = ?1 AND compat_version = ?2 AND dt_s = ?3
ORDER BY adhesion;
