INSERT INTO sweep_jobs (sweep_id, job_hash, position, impact_index, spectrum, snapshot)
VALUES (?1, ?2, ?3, ?4, ?5, ?6)
ON CONFLICT (sweep_id, job_hash) DO UPDATE SET
    position = excluded.position, impact_index = excluded.impact_index, spectrum = excluded.spectrum,
    snapshot = excluded.snapshot;
