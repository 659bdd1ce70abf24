//! The projectile: a porous aggregate of N_p grains cut from an independent target realisation
//! ([P §2.1]: "cut out of the target with approximately spherical shape, and has hence the same
//! porosity as the target"; physics.md §8), placed just out of reach above the impact point.

use serde::{Deserialize, Serialize};

use super::target::{TargetSpec, build_target};
use crate::contact::Vec3;
use crate::domain::Domain;
use crate::error::ParamError;
use crate::grains::{Grains, kind};
use crate::material::Material;

/// Largest N_p this engine cuts (the paper's range is 1–500 [P §2.1]).
pub const MAX_PROJECTILE_GRAINS: usize = 5000;

/// What projectile to make and how to launch it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectileSpec {
    /// Number of grains N_p.
    pub grains: usize,
    /// Impact speed v (m/s), along −z.
    pub speed_m_s: f64,
    /// Lateral shift of the impact point from the box centre (m) ([P §2.2] error estimate).
    pub shift_m: [f64; 2],
    /// Seed of the source realisation the projectile is cut from (independent of the target's).
    pub seed: u64,
}

/// Radius of a sphere of N_p grains at filling factor φ: r_p = R (N_p/φ)^{1/3} (physics.md §1).
pub fn projectile_radius_m(grains: usize, filling: f64, grain_radius_m: f64) -> f64 {
    grain_radius_m * (grains as f64 / filling).cbrt()
}

/// Cuts the N_p grains nearest to the centre of an independent, relaxed realisation of the
/// target material; returns their positions relative to their centroid. N_p = 1 is one grain.
///
/// The source block is a cube of side 2 r_p + 12 µm (at least 12 µm): the cut sphere then lies
/// more than 6 µm (8 grain radii) from the source's free faces, in homogeneous material.
pub fn cut_projectile(material: &Material, grains: usize, filling: f64, seed: u64) -> Result<Vec<Vec3>, ParamError> {
    if grains == 0 || grains > MAX_PROJECTILE_GRAINS {
        return Err(ParamError::new("np", format!("{grains} is outside 1..={MAX_PROJECTILE_GRAINS}")));
    }
    if grains == 1 {
        return Ok(vec![Vec3::zeros()]);
    }
    let r_p = projectile_radius_m(grains, filling, material.grain_radius_m);
    let side = (2.0 * r_p + 12e-6).max(12e-6);
    let mut spec = TargetSpec::cube(side, seed ^ 0x0005_eed0_f9a0_7ec7);
    spec.filling = filling;
    let source = build_target(material, &spec, &mut |_, _| {})?;
    let centre = Vec3::new(0.5 * side, 0.5 * side, material.grain_radius_m + 0.5 * side);
    let mut by_distance: Vec<(f64, usize)> = source
        .grains
        .pos
        .iter()
        .enumerate()
        .map(|(k, p)| (source.domain.separation(p, &centre).norm_squared(), k))
        .collect();
    by_distance.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let cut: Vec<Vec3> = by_distance[..grains].iter().map(|&(_, k)| centre + source.domain.separation(&source.grains.pos[k], &centre)).collect();
    let centroid = cut.iter().fold(Vec3::zeros(), |a, p| a + p) / grains as f64;
    Ok(cut.iter().map(|p| p - centroid).collect())
}

/// Adds the projectile to `target` (grains of kind [`kind::PROJECTILE`], ids after the target's),
/// centred laterally on the impact point (box centre + shift), lifted so that no projectile grain
/// comes closer than 2.1 R to any target grain (a 0.1 R gap: "no interaction" [P §2.1]), each with
/// velocity −v ẑ and no spin. Returns the impact point (x, y).
pub fn launch(target: &mut Grains, domain: &Domain, material: &Material, shape: &[Vec3], spec: &ProjectileSpec) -> Result<[f64; 2], ParamError> {
    launch_grains_of_radius(target, domain, material, shape, spec, material.grain_radius_m)
}

/// As [`launch`] for projectile grains of radius `radius_m` (one sphere of a few grain radii,
/// [`crate::large_grain`]): the same 0.1 R gap, now R_p + 1.1 R between centres.
pub fn launch_grains_of_radius(target: &mut Grains, domain: &Domain, material: &Material, shape: &[Vec3], spec: &ProjectileSpec, radius_m: f64) -> Result<[f64; 2], ParamError> {
    crate::material::positive("v", spec.speed_m_s)?;
    for (k, s) in spec.shift_m.iter().enumerate() {
        let name = if k == 0 { "shift-x" } else { "shift-y" };
        if !s.is_finite() {
            return Err(ParamError::new(name, format!("must be finite, got {s}")));
        }
        // Beyond half the period the impact point would lie outside the box: the analysis' impact
        // axis (box centre + shift) would miss the crater (the sweep files refuse it too).
        let half = 0.5 * if k == 0 { domain.period_x_m } else { domain.period_y_m };
        if s.abs() >= half {
            return Err(ParamError::new(name, format!("{s} m puts the impact point outside the box: |shift| must be below half the side ({half:e} m)")));
        }
    }
    let r = material.grain_radius_m;
    crate::material::positive("projectile grain radius", radius_m)?;
    let extent = shape.iter().map(|p| (p.x * p.x + p.y * p.y).sqrt()).fold(0.0, f64::max) + radius_m;
    if 2.0 * extent + 4.0 * r > domain.period_x_m.min(domain.period_y_m) {
        return Err(ParamError::new(
            "np",
            format!(
                "a projectile of {} grains ({:.2e} m across) does not fit the {:.2e} m target: it would touch its own periodic image",
                shape.len(),
                2.0 * extent,
                domain.period_x_m
            ),
        ));
    }
    let impact = [0.5 * domain.period_x_m + spec.shift_m[0], 0.5 * domain.period_y_m + spec.shift_m[1]];
    let base = Vec3::new(impact[0], impact[1], 0.0);
    // (2.1 R written as such for equal grains: the launch of every earlier run, to the bit.)
    let gap_distance = if radius_m == r { 2.1 * r } else { radius_m + 1.1 * r };
    // Minimal lift: for every close lateral pair, z_p − z_t ≥ √((2.1R)² − lateral²).
    let mut lift = f64::NEG_INFINITY;
    for p in shape {
        let pp = base + p;
        for t in &target.pos {
            let d = domain.separation(&pp, t);
            let lateral_sq = d.x * d.x + d.y * d.y;
            if lateral_sq < gap_distance * gap_distance {
                lift = lift.max(t.z + (gap_distance * gap_distance - lateral_sq).sqrt() - p.z);
            }
        }
    }
    if !lift.is_finite() {
        // Nothing below the footprint (an empty target): start just above the highest grain.
        lift = target.pos.iter().map(|t| t.z).fold(0.0, f64::max) + gap_distance - shape.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
    }
    let first_id = target.id.iter().copied().max().unwrap_or(0) + 1;
    for (k, p) in shape.iter().enumerate() {
        let mut x = base + p + Vec3::new(0.0, 0.0, lift);
        domain.wrap(&mut x);
        target.push(first_id + k as u64, kind::PROJECTILE, x, Vec3::new(0.0, 0.0, -spec.speed_m_s), Vec3::zeros());
    }
    Ok(impact)
}

/// Total impact energy E_tot = ½ N_p m v² (J) (physics.md §1).
pub fn impact_energy_j(grains: usize, speed_m_s: f64, material: &Material) -> f64 {
    0.5 * grains as f64 * material.grain_mass_kg() * speed_m_s * speed_m_s
}
