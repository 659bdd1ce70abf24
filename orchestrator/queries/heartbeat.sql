-- The orchestrator instance ?1 is alive and still runs its claimed jobs.
UPDATE jobs SET heartbeat_ms = ?2 WHERE owner = ?1 AND state = 'running';
