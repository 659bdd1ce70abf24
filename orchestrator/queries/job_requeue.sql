-- Back to pending (to be retried or resumed); ?2 = 1 if this counts against the retry budget.
UPDATE jobs
SET state = 'pending', failures = failures + ?2, owner = NULL, owner_pid = NULL, owner_host = NULL,
    last_error = COALESCE(?3, last_error), updated_ms = ?4
WHERE hash = ?1;
