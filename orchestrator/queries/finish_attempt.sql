UPDATE attempts SET ended_ms = ?3, exit_code = ?4, outcome = ?5, error = ?6
WHERE job_hash = ?1 AND number = ?2;
