-- Registers a study (or updates it when its file changed); returns its id.
INSERT INTO sweeps (name, spec_path, spec_sha256, spec_toml, compat_version, engine_version, created_ms, updated_ms)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?7)
ON CONFLICT (name) DO UPDATE SET
    spec_path = excluded.spec_path,
    spec_sha256 = excluded.spec_sha256,
    spec_toml = excluded.spec_toml,
    compat_version = excluded.compat_version,
    engine_version = excluded.engine_version,
    updated_ms = excluded.updated_ms
RETURNING id;
