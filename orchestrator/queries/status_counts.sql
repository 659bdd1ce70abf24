SELECT j.state AS state, COUNT(*) AS n, SUM(j.failures) AS failures
FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash
WHERE s.sweep_id = ?1
GROUP BY j.state;
