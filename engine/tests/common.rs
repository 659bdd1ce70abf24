//! Shared builders for the engine's integration tests.

use engine::contact::{ContactOptions, Vec3};
use engine::domain::Domain;
use engine::grains::{Grains, kind};
use engine::material::Material;
use engine::pipeline::{Simulation, StepSettings};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A connected random aggregate of `n` grains, each new grain attached to a random earlier one at
/// the equilibrium overlap (no deeper overlap with any other grain), centred in a box of side
/// `box_m`. Velocities: random with rms `v_rms_m_s` (zero net momentum), spins `w_rms_rad_s`.
pub fn aggregate(n: usize, seed: u64, v_rms_m_s: f64, w_rms_rad_s: f64) -> Grains {
    let m = Material::silica();
    let r = m.grain_radius_m;
    let bond = 2.0 * r - m.equilibrium_overlap_m();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut pos: Vec<Vec3> = vec![Vec3::zeros()];
    while pos.len() < n {
        let c = pos[rng.random_range(0..pos.len())];
        let u = random_unit(&mut rng);
        let p = c + u * bond;
        if pos.iter().all(|q| (q - p).norm() >= bond * (1.0 - 1e-9)) {
            pos.push(p);
        }
    }
    let centre = pos.iter().fold(Vec3::zeros(), |a, p| a + p) / n as f64;
    let mut g = Grains::default();
    for (k, p) in pos.iter().enumerate() {
        let v = random_unit(&mut rng) * v_rms_m_s * rng.random::<f64>();
        let w = random_unit(&mut rng) * w_rms_rad_s * rng.random::<f64>();
        g.push(k as u64 + 1, kind::TARGET, p - centre + Vec3::new(25e-6, 25e-6, 25e-6), v, w);
    }
    let mean_v = g.velocity_sum() / n as f64;
    for v in &mut g.vel {
        *v -= mean_v;
    }
    g
}

/// A uniformly distributed unit vector.
pub fn random_unit(rng: &mut ChaCha8Rng) -> Vec3 {
    loop {
        let v = Vec3::new(rng.random::<f64>() * 2.0 - 1.0, rng.random::<f64>() * 2.0 - 1.0, rng.random::<f64>() * 2.0 - 1.0);
        let n = v.norm();
        if n > 1e-3 && n <= 1.0 {
            return v / n;
        }
    }
}

/// A simulation of `grains` in a 50 µm box (large enough that nothing crosses the periodic
/// boundary in these tests).
pub fn simulation(grains: Grains, options: ContactOptions, dt_s: f64) -> Simulation {
    Simulation::new(
        Material::silica(),
        options,
        Domain::square(50e-6).unwrap(),
        grains,
        StepSettings { dt_s, ..StepSettings::default() },
    )
    .unwrap()
}
