-- Targets of the sweep's unfinished jobs.
SELECT DISTINCT t.hash, t.params_json
FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash JOIN targets t ON t.hash = j.target_hash
WHERE s.sweep_id = ?1 AND j.state IN ('pending', 'running')
ORDER BY t.hash;
