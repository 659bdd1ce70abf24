-- When the newest result of a sweep was ingested (ms), and the sweep's spec hash.
SELECT (SELECT MAX(r.ingested_ms) FROM results r JOIN sweep_jobs s ON s.job_hash = r.job_hash WHERE s.sweep_id = ?1),
       (SELECT spec_sha256 FROM sweeps WHERE id = ?1);
