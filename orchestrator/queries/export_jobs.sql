-- Every job of a sweep with its membership and, when done, its stored result (`sweep export`).
SELECT j.hash, j.params_json, j.target_hash, j.max_attempts, s.position, s.impact_index, s.spectrum,
       s.snapshot, j.state, j.attempt, j.failures, j.last_error, r.ingested_ms, r.ingestions, r.result_json
FROM sweep_jobs s
JOIN jobs j ON j.hash = s.job_hash
LEFT JOIN results r ON r.job_hash = j.hash
WHERE s.sweep_id = ?1
ORDER BY s.position;
