-- Records what `impact target --json` printed once the dump is in the cache.
UPDATE targets SET info_json = ?2, built_ms = ?3 WHERE hash = ?1;
