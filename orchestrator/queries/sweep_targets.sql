-- The targets of a sweep's jobs with what `impact target --json` printed about them.
SELECT t.hash, t.params_json, t.info_json
FROM targets t
WHERE t.hash IN (SELECT j.target_hash FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash WHERE s.sweep_id = ?1)
ORDER BY t.hash;
