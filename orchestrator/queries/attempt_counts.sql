SELECT a.outcome AS outcome, COUNT(*) AS n
FROM sweep_jobs s JOIN attempts a ON a.job_hash = s.job_hash
WHERE s.sweep_id = ?1
GROUP BY a.outcome;
