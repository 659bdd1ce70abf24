-- `sweep run --retry-failed`: failed jobs of the sweep get a fresh retry budget.
UPDATE jobs SET state = 'pending', failures = 0, last_error = NULL, updated_ms = ?2
WHERE state = 'failed' AND hash IN (SELECT job_hash FROM sweep_jobs WHERE sweep_id = ?1);
