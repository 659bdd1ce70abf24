-- A reanalysed result (`sweep reanalyze`): the same run's observables from a newer analysis
-- replace the stored ones; the ingestion is counted.
UPDATE results
SET ingested_ms = ?2, ingestions = ingestions + 1, impact_energy_j = ?3, volume_m3 = ?4, depth_m = ?5, radius_m = ?6,
    aspect_ratio = ?7, ellipsoid_volume_m3 = ?8, ejecta_yield = ?9, from_projectile = ?10, from_target = ?11,
    spectrum_u_j = ?12, mean_origin_depth_m = ?13, energy_fraction = ?14, target_grains = ?15,
    target_filling_factor = ?16, target_mean_coordination = ?17, surface_z_m = ?18, steps = ?19, wall_s = ?20,
    particle_steps_per_s = ?21, engine_version = ?22, result_json = ?23
WHERE job_hash = ?1;
