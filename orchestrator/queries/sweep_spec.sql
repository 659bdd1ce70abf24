SELECT spec_path, spec_toml FROM sweeps WHERE id = ?1;
