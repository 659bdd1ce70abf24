-- An imported finished job: done, with the launches and retryable failures it took where it ran.
UPDATE jobs
SET state = 'done', attempt = ?2, failures = ?3, owner = NULL, owner_pid = NULL, owner_host = NULL,
    last_error = NULL, updated_ms = ?4
WHERE hash = ?1;
