-- Atomically claims the next pending job of a sweep, in queue order, but a job whose earlier
-- attempts were stopped rather than failed (interrupted, lost: attempt > failures) first, so that
-- started work finishes from its checkpoint before new work starts and the run directories with
-- partial state stay few, whatever the queue order became since. One statement: SQLite takes
-- the write lock for it, so two claimers can never get the same row.
UPDATE jobs
SET state = 'running',
    owner = ?2, owner_pid = ?3, owner_host = ?4,
    claimed_ms = ?5, heartbeat_ms = ?5, updated_ms = ?5,
    attempt = attempt + 1
WHERE state = 'pending'
  AND hash = (
    SELECT j.hash
    FROM sweep_jobs s JOIN jobs j ON j.hash = s.job_hash
    WHERE s.sweep_id = ?1 AND j.state = 'pending'
    ORDER BY j.attempt > j.failures DESC, s.position
    LIMIT 1)
RETURNING hash, params_json, target_hash, attempt, failures, max_attempts;
