-- A job that failed for good where it ran, imported as failed unless this database got further.
UPDATE jobs SET state = 'failed', attempt = ?2, failures = ?3, last_error = ?4, updated_ms = ?5
WHERE hash = ?1 AND state = 'pending';
