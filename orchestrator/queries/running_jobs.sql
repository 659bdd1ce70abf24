-- Every claimed job (of any sweep), for recovery after a crash.
SELECT hash, params_json, attempt, failures, max_attempts, owner, owner_pid, owner_host, heartbeat_ms
FROM jobs WHERE state = 'running' ORDER BY hash;
