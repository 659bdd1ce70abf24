UPDATE jobs
SET state = 'failed', failures = failures + ?2, owner = NULL, owner_pid = NULL, owner_host = NULL,
    last_error = ?3, updated_ms = ?4
WHERE hash = ?1;
