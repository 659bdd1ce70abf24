UPDATE jobs
SET state = 'done', owner = NULL, owner_pid = NULL, owner_host = NULL, last_error = NULL, updated_ms = ?2
WHERE hash = ?1;
