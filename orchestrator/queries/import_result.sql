-- The stored result of an imported job, as it was (first ingestion time and count included). A
-- result already in the database is kept: values never change once ingested.
INSERT INTO results (job_hash, ingested_ms, impact_energy_j, volume_m3, depth_m, radius_m, aspect_ratio,
                     ellipsoid_volume_m3, ejecta_yield, from_projectile, from_target, spectrum_u_j,
                     mean_origin_depth_m, energy_fraction, target_grains, target_filling_factor,
                     target_mean_coordination, surface_z_m, steps, wall_s, particle_steps_per_s,
                     engine_version, result_json, ingestions)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, ?19, ?20, ?21, ?22, ?23, ?24)
ON CONFLICT (job_hash) DO NOTHING;
