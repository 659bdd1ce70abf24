//! The limits of an impact's parameters that are known before anything runs: one source of
//! truth for `impact run`, which refuses a run beyond them (exit 2), and for the orchestrator,
//! which refuses a whole study beyond them before it creates its database. The target's limits
//! (side, height, filling factor, grain count) are [`crate::scenes::target::TargetSpec::validate`].

use crate::error::ParamError;
use crate::material::Material;
use crate::scenes::impact::RunPlan;
use crate::scenes::projectile::{MAX_PROJECTILE_GRAINS, projectile_radius_m};

/// Most steps one command may take: 2 500 × the paper's 400 000 ([P §2.1]). A longer run is a
/// mistyped duration or time step, not a simulation that could finish.
pub const MAX_STEPS: u64 = 1_000_000_000;

/// Filling factor of the material projectiles are cut from: the target's, [P §2.1] ("has hence
/// the same porosity as the target"), φ = 0.36. `impact run` cuts every projectile at it.
pub const PROJECTILE_FILLING: f64 = 0.36;

/// Largest monomer projectile in grain radii (`impact run --monomer-radius`; RBU12b's is 3
/// [P §3.3]): beyond ~10 its pair list, searched over all grains at each list update
/// ([`crate::large_grain`]), would dominate the step, and a paper target is only 46 R wide.
pub const MAX_MONOMER_RADIUS: f64 = 10.0;

/// Refuses a monomer radius (in grain radii) of `field` outside (1, [`MAX_MONOMER_RADIUS`]].
pub fn check_monomer_radius(field: &'static str, factor: f64) -> Result<(), ParamError> {
    if factor.is_finite() && factor > 1.0 && factor <= MAX_MONOMER_RADIUS {
        Ok(())
    } else {
        Err(ParamError::new(field, format!("must lie in (1, {MAX_MONOMER_RADIUS}] grain radii, got {factor}")))
    }
}

/// Refuses a step count of `field` above [`MAX_STEPS`].
pub fn check_steps(field: &'static str, steps: u64) -> Result<(), ParamError> {
    if steps > MAX_STEPS { Err(ParamError::new(field, format!("{steps} exceeds {MAX_STEPS} steps"))) } else { Ok(()) }
}

/// The fastest impact the model covers (m/s): the relative head-on speed at which an elastic
/// grain collision overlaps by the run guard's limit (`RunPlan::max_overlap_fraction`, 0.3 R,
/// where Hertz theory and the time step stop holding; physics.md §4). ≈ 497 m/s for silica.
pub fn max_speed_m_s(material: &Material) -> f64 {
    material.speed_for_hertz_overlap_m_s(RunPlan::default().max_overlap_fraction * material.grain_radius_m)
}

/// Refuses an impact speed above [`max_speed_m_s`]: such a run could only end as unstable.
pub fn check_speed(material: &Material, v: f64) -> Result<(), ParamError> {
    let limit = max_speed_m_s(material);
    if v > limit {
        let fraction = RunPlan::default().max_overlap_fraction;
        return Err(ParamError::new(
            "v",
            format!("{v} m/s exceeds {limit:.0} m/s, where a head-on grain collision overlaps by {fraction} R (the model's validity limit, physics.md §4)"),
        ));
    }
    Ok(())
}

/// The longest time step that resolves a collision at relative speed v (s): a tenth of the
/// elastic Hertz contact time (physics.md §4), so a contact spans at least 10 steps. 162 ps at
/// 200 m/s; the paper's 50 ps [P §2.1] gives 32 steps there. It shrinks as v^{-1/5}, so the
/// fastest impact of a study sets the study's limit.
pub fn max_time_step_s(material: &Material, v: f64) -> f64 {
    material.hertz_contact_time_s(v) / 10.0
}

/// Refuses a time step above [`max_time_step_s`] at speed v.
pub fn check_time_step(material: &Material, v: f64, dt: f64) -> Result<(), ParamError> {
    let limit = max_time_step_s(material, v);
    if dt > limit {
        return Err(ParamError::new(
            "dt",
            format!("{dt:e} s exceeds the stability limit {limit:.3e} s at {v} m/s (a tenth of the {:.3e} s contact time)", material.hertz_contact_time_s(v)),
        ));
    }
    Ok(())
}

/// Refuses an N_p outside 1..=[`MAX_PROJECTILE_GRAINS`] (the paper's range is 1–500, [P §2.1]).
pub fn check_projectile_grains(np: usize) -> Result<(), ParamError> {
    if (1..=MAX_PROJECTILE_GRAINS).contains(&np) {
        Ok(())
    } else {
        Err(ParamError::new("np", format!("{np} is outside 1..={MAX_PROJECTILE_GRAINS}")))
    }
}

/// Refuses an N_p whose aggregate clearly cannot fit a periodic box of lateral side `side_m`:
/// the test of `launch` (2 × extent + 4 R ≤ side, or the projectile touches its own periodic
/// image), with the extent estimated from the nominal radius r_p = R (N_p/φ)^{1/3} (physics.md
/// §1), 10 % smaller so that only hopeless sizes are refused before the projectile is cut.
/// `launch` still refuses, on the real cut shape, sizes within those 10 % of the limit.
pub fn check_projectile_fits(material: &Material, np: usize, side_m: f64) -> Result<(), ParamError> {
    let r = material.grain_radius_m;
    let r_p = projectile_radius_m(np, PROJECTILE_FILLING, r);
    if np > 1 && 2.0 * (0.9 * r_p + r) + 4.0 * r > side_m {
        return Err(ParamError::new(
            "np",
            format!("a projectile of {np} grains (≈ {:.2e} m across) does not fit the {side_m:.2e} m target: it would touch its own periodic image", 2.0 * (r_p + r)),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_at_their_documented_values() {
        let m = Material::silica();
        assert_eq!(max_speed_m_s(&m).round(), 497.0);
        assert!(check_speed(&m, 496.7).is_ok() && check_speed(&m, 496.8).unwrap_err().field == "v");
        assert!((max_time_step_s(&m, 200.0) - 162e-12).abs() < 1e-12);
        assert!(check_time_step(&m, 200.0, 1.6e-10).is_ok() && check_time_step(&m, 200.0, 1.7e-10).unwrap_err().field == "dt");
        assert!(check_steps("steps", MAX_STEPS).is_ok() && check_steps("steps", MAX_STEPS + 1).is_err());
        assert!(check_projectile_grains(0).is_err() && check_projectile_grains(5000).is_ok() && check_projectile_grains(5001).is_err());
        // The paper's largest projectile fits its 70.7 µm box; one grain always fits.
        assert!(check_projectile_fits(&m, 500, 70.7e-6).is_ok() && check_projectile_fits(&m, 1, 1e-9).is_ok());
        assert_eq!(check_projectile_fits(&m, 5000, 20e-6).unwrap_err().field, "np");
    }
}
