-- A target the sweep needs; its build state is the cached dump file.
INSERT INTO targets (hash, params_json) VALUES (?1, ?2)
ON CONFLICT (hash) DO NOTHING;
