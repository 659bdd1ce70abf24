-- A target that cannot be built fails every pending job of the sweep that needs it.
UPDATE jobs SET state = 'failed', last_error = ?3, updated_ms = ?4
WHERE target_hash = ?2 AND state = 'pending'
  AND hash IN (SELECT job_hash FROM sweep_jobs WHERE sweep_id = ?1);
