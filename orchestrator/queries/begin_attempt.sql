INSERT INTO attempts (job_hash, number, owner, backend, resumed, started_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6)
ON CONFLICT (job_hash, number) DO UPDATE SET
    owner = excluded.owner, backend = excluded.backend, resumed = excluded.resumed,
    started_ms = excluded.started_ms, outcome = 'running', ended_ms = NULL, exit_code = NULL, error = NULL;
