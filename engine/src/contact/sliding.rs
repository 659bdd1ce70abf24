//! Sliding: a Mindlin tangential spring that yields at the sliding limit of [P Eq. 3].

use super::{Vec3, faxpy, fdot};

/// Tangential spring–slider (physics.md §3, recommended model).
///
/// - Stiffness: Mindlin k_s = 8 G* a (Mindlin 1949; G* = G/[2(2−ν)]), 680 N/m at a_eq.
/// - Yield: f_slide = ½ G π a² ([P Eq. 3], Burnham & Kulik 1999), times an optional factor
///   (physics.md §11 #4: Eq. 3 may be a misprint of G a²/(2π)). Not Coulomb: independent of load.
/// - The stiffness follows a(δ) while s is held (LAMMPS `mindlin`, not `mindlin_rescale`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MindlinSliding {
    /// 8 G* (Pa): k_s = this × a.
    pub stiffness_per_radius_pa: f64,
    /// ½ G π × factor (Pa): f_slide = this × a².
    pub yield_per_area_pa: f64,
    /// False switches yielding off (elastic spring; for conservation tests).
    pub yielding: bool,
}

/// Outcome of one spring update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpringStep<T> {
    /// The load on grain i (force for sliding, torque pseudo-vector for rolling, scalar torque for
    /// twisting).
    pub load: T,
    /// Energy dissipated by yielding in this step (J).
    pub yield_dissipation_j: f64,
    /// True when the spring was truncated (the contact slips, rolls or twists plastically).
    pub yielded: bool,
    /// |spring after| / |spring before the cap|: below 1 exactly when `yielded`, else 1.
    pub lambda: f64,
}

impl MindlinSliding {
    /// Integrates s += u_t Δt, then applies the yield cap (physics.md §3, steps 2–4). The spring
    /// `s` has already been rotated into the current tangent plane. Returns F_s = −k_s s, the
    /// force on i.
    #[inline(always)]
    pub fn update(&self, spring_m: &mut Vec3, slip_m_s: &Vec3, dt_s: f64, contact_radius_m: f64) -> SpringStep<Vec3> {
        *spring_m = faxpy(slip_m_s, dt_s, spring_m);
        let k = self.stiffness_per_radius_pa * contact_radius_m;
        let limit = self.yield_per_area_pa * contact_radius_m * contact_radius_m;
        let (yield_dissipation_j, yielded, lambda) = if self.yielding { cap_vector(spring_m, k, limit, 1.0) } else { (0.0, false, 1.0) };
        SpringStep { load: -*spring_m * k, yield_dissipation_j, yielded, lambda }
    }

    /// Stored energy ½ k_s |s|² (J).
    #[inline]
    pub fn energy_j(&self, spring_m: &Vec3, contact_radius_m: f64) -> f64 {
        0.5 * self.stiffness_per_radius_pa * contact_radius_m * spring_m.norm_squared()
    }
}

/// Truncates a vector spring so that |k s| ≤ limit; returns (dissipated energy, yielded, λ).
/// `compliance` converts ½k|s|² into the stored energy (1 for forces; 1/R_red for rolling).
#[inline(always)]
pub(crate) fn cap_vector(spring: &mut Vec3, k: f64, limit: f64, compliance: f64) -> (f64, bool, f64) {
    // Without branches and with one division and one root (the SIMD batch runs it): the test
    // k|s| > limit, and λ = limit/(k|s|) = |s_max|/|s|.
    let s_sq = fdot(spring, spring);
    let ks = k * s_sq.sqrt();
    let yielded = ks > limit;
    let lambda = if yielded { limit / ks } else { 1.0 };
    // ½ k c (|s|² − s_max²) = ½ k c |s|² (1 − λ²).
    let dissipated = if yielded { 0.5 * k * compliance * s_sq * (1.0 - lambda * lambda) } else { 0.0 };
    *spring *= lambda;
    (dissipated, yielded, lambda)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silica() -> MindlinSliding {
        let m = crate::Material::silica();
        MindlinSliding {
            stiffness_per_radius_pa: 8.0 * m.pair_shear_modulus_pa(),
            yield_per_area_pa: 0.5 * m.shear_modulus_pa() * std::f64::consts::PI,
            yielding: true,
        }
    }

    #[test]
    fn elastic_below_and_capped_above_the_yield_force() {
        let law = silica();
        let a = 13.48e-9;
        let k = law.stiffness_per_radius_pa * a;
        let f_slide = law.yield_per_area_pa * a * a;
        let mut s = Vec3::zeros();
        let small = law.update(&mut s, &Vec3::new(0.5 * f_slide / k, 0.0, 0.0), 1.0, a);
        assert!(!small.yielded);
        assert!((small.load.x + 0.5 * f_slide).abs() < 1e-12 * f_slide);
        let big = law.update(&mut s, &Vec3::new(f_slide / k, 0.0, 0.0), 1.0, a);
        assert!(big.yielded);
        assert!((big.load.norm() - f_slide).abs() < 1e-12 * f_slide);
        // Dissipated = ½k(s_trial² − s_max²) with s_trial = 1.5 s_max.
        let expected = 0.5 * k * (2.25 - 1.0) * (f_slide / k).powi(2);
        assert!((big.yield_dissipation_j / expected - 1.0).abs() < 1e-12);
    }
}
