INSERT INTO spectrum_fits (sweep_id, np, v_m_s, u_j, ci_lo, ci_hi, ejecta, impacts, computed_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9);
