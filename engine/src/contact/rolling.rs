//! Rolling: a spring on the rolling displacement that yields at D_r = 2 f_adh ξ_yield ([P Eq. 4]).

use super::{Vec3, faxpy};
use super::sliding::{SpringStep, cap_vector};

/// Rolling spring–slider (physics.md §3). The rolling displacement ρ integrates
/// w = R_red(ω_i − ω_j) × n; the resisting torque pseudo-vector is q = −k_r ρ, applied as
/// τ_i = n × q, τ_j = −n × q (the LAMMPS `rolling sds` convention).
///
/// k_r = D_r/ξ_yield = 2 f_adh, so rolling yields when |ρ| = ξ_yield exactly: the meaning of
/// ξ_yield in Dominik & Tielens 1997 and [P Eq. 4].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RollingSpring {
    /// k_r (N): torque per metre of rolling displacement.
    pub stiffness_n: f64,
    /// D_r (N m).
    pub yield_torque_n_m: f64,
    /// 1/R_red (1/m): converts ½ k_r |ρ|² into stored energy (the torque does work on the
    /// relative rotation ρ/R_red).
    pub inv_reduced_radius_m: f64,
    /// False switches yielding off.
    pub yielding: bool,
}

impl RollingSpring {
    /// Integrates ρ += w Δt and caps |q| at D_r; returns q (N m).
    #[inline(always)]
    pub fn update(&self, spring_m: &mut Vec3, rolling_m_s: &Vec3, dt_s: f64) -> SpringStep<Vec3> {
        *spring_m = faxpy(rolling_m_s, dt_s, spring_m);
        let (yield_dissipation_j, yielded, lambda) = if self.yielding {
            cap_vector(spring_m, self.stiffness_n, self.yield_torque_n_m, self.inv_reduced_radius_m)
        } else {
            (0.0, false, 1.0)
        };
        SpringStep { load: -*spring_m * self.stiffness_n, yield_dissipation_j, yielded, lambda }
    }

    /// Stored energy ½ (k_r/R_red) |ρ|² (J).
    #[inline]
    pub fn energy_j(&self, spring_m: &Vec3) -> f64 {
        0.5 * self.stiffness_n * self.inv_reduced_radius_m * spring_m.norm_squared()
    }
}
