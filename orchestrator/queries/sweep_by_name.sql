SELECT id, name, spec_path, compat_version, engine_version, updated_ms FROM sweeps WHERE name = ?1;
