-- Moves the claim of a running job from an orchestrator that is gone (?6, the old owner) to
-- this one: the SLURM backend re-attaches to an array task still queued or running in the
-- cluster instead of starting the job again. Matching the old owner keeps two orchestrators
-- recovering at once from both taking it.
UPDATE jobs
SET owner = ?2, owner_pid = ?3, owner_host = ?4, heartbeat_ms = ?5, updated_ms = ?5
WHERE hash = ?1 AND state = 'running' AND owner IS ?6;
