-- Attempts of every job of a sweep (for tests and `sweep status --json`).
SELECT a.job_hash, a.number, a.resumed, a.exit_code, a.outcome, a.error
FROM sweep_jobs s JOIN attempts a ON a.job_hash = s.job_hash
WHERE s.sweep_id = ?1
ORDER BY s.position, a.number;
