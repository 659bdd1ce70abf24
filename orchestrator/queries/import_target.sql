-- A target of an imported archive; what `impact target --json` printed is kept if the database
-- has nothing yet.
INSERT INTO targets (hash, params_json, info_json, built_ms) VALUES (?1, ?2, ?3, CASE WHEN ?3 IS NULL THEN NULL ELSE ?4 END)
ON CONFLICT (hash) DO UPDATE SET info_json = COALESCE(targets.info_json, excluded.info_json),
                                 built_ms = COALESCE(targets.built_ms, excluded.built_ms);
