-- Engines with stored sticking velocities at a time step, most recently computed first.
SELECT engine_version, compat_version FROM two_grain_sticking WHERE dt_s = ?1
GROUP BY engine_version, compat_version
ORDER BY MAX(computed_ms) DESC, engine_version, compat_version;
