-- What each job of a sweep cost, or is planned to: the work-left forecast (`forecast.rs`). Reads
-- columns only (no result JSON), so it stays cheap when `sweep run` asks after every job.
SELECT j.hash, j.np, j.v_m_s, j.steps, j.state,
       r.steps AS run_steps, r.target_grains, r.particle_steps_per_s
FROM sweep_jobs s
JOIN jobs j ON j.hash = s.job_hash
LEFT JOIN results r ON r.job_hash = j.hash
WHERE s.sweep_id = ?1
ORDER BY s.position;
