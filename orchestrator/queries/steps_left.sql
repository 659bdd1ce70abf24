-- Planned steps of the jobs of a sweep that are still to finish (pending or running): what the
-- progress display's ETA scales with, since the jobs of one study differ in length (snapshot
-- runs of 1e4 steps beside impacts of 4e5).
SELECT COALESCE(SUM(j.steps), 0)
FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash
WHERE s.sweep_id = ?1 AND j.state IN ('pending', 'running');
