-- A job of the grid. An existing job (from this or another sweep) keeps its state and results;
-- only the retry budget follows the latest spec.
INSERT INTO jobs (hash, params_json, target_hash, np, v_m_s, shift_x_m, shift_y_m, seed, steps, dt_s,
                  max_attempts, created_ms, updated_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?12)
ON CONFLICT (hash) DO UPDATE SET max_attempts = excluded.max_attempts;
