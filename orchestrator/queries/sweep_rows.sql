-- One row per job of a sweep, in grid order, with its result if it has one.
SELECT j.hash, j.params_json, j.np, j.v_m_s, j.shift_x_m, j.shift_y_m, j.seed, j.steps, j.dt_s,
       j.state, j.attempt, j.failures, j.last_error, s.position, s.impact_index, s.spectrum, s.snapshot,
       r.impact_energy_j, r.volume_m3, r.depth_m, r.radius_m, r.aspect_ratio, r.ellipsoid_volume_m3,
       r.ejecta_yield, r.from_projectile, r.from_target, r.spectrum_u_j, r.mean_origin_depth_m,
       r.energy_fraction, r.target_grains, r.target_filling_factor, r.target_mean_coordination,
       r.surface_z_m, r.wall_s, r.particle_steps_per_s, r.engine_version, r.ingestions, r.result_json
FROM sweep_jobs s
JOIN jobs j ON j.hash = s.job_hash
LEFT JOIN results r ON r.job_hash = j.hash
WHERE s.sweep_id = ?1
ORDER BY s.position;
