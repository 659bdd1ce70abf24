SELECT id, name, spec_path, compat_version, engine_version, updated_ms FROM sweeps ORDER BY updated_ms DESC, id DESC;
