-- The study as an archive's first record (`sweep export`).
SELECT name, spec_path, spec_sha256, spec_toml, compat_version, engine_version FROM sweeps WHERE id = ?1;
