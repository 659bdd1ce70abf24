//! Twisting: a torsion spring about the normal that yields at D_t = G a³/(3π) ([P Eq. 5]).

use super::sliding::SpringStep;

/// Twisting spring–slider (physics.md §3): θ integrates Ω_t = (ω_i − ω_j)·n, the torque is
/// M_t = −k_tw θ about n with k_tw = (16/3) G a³ (Dominik & Tielens 1996, Wada et al. 2007), and it
/// yields at D_t = G a³/(3π) ([P Eq. 5]), i.e. at the critical angle 1/(16π) rad.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwistingSpring {
    /// (16/3) G (Pa): k_tw = this × a³.
    pub stiffness_per_volume_pa: f64,
    /// G/(3π) (Pa): D_t = this × a³.
    pub yield_per_volume_pa: f64,
    /// False switches yielding off.
    pub yielding: bool,
}

impl TwistingSpring {
    /// The critical angle D_t/k_tw (rad): a³ cancels, 1/(16π) for the paper's law.
    #[inline(always)]
    pub fn critical_angle_rad(&self) -> f64 {
        self.yield_per_volume_pa / self.stiffness_per_volume_pa
    }

    /// Integrates θ += Ω_t Δt and caps |M_t| at D_t; returns M_t (N m), the torque on i about n.
    #[inline(always)]
    pub fn update(&self, angle_rad: &mut f64, twist_rate_rad_s: f64, dt_s: f64, contact_radius_m: f64) -> SpringStep<f64> {
        *angle_rad = twist_rate_rad_s.mul_add(dt_s, *angle_rad);
        let k = self.stiffness_per_volume_pa * contact_radius_m * contact_radius_m * contact_radius_m;
        // k|θ| > D_t ⇔ |θ| > D_t/k_tw (without branches: the SIMD batch runs it).
        let critical = self.critical_angle_rad();
        let yielded = self.yielding && angle_rad.abs() > critical;
        let capped = if yielded { critical.copysign(*angle_rad) } else { *angle_rad };
        let lambda = if yielded { critical / angle_rad.abs() } else { 1.0 };
        let yield_dissipation_j = if yielded { 0.5 * k * (*angle_rad * *angle_rad - capped * capped) } else { 0.0 };
        *angle_rad = capped;
        SpringStep { load: -k * capped, yield_dissipation_j, yielded, lambda }
    }

    /// Stored energy ½ k_tw θ² (J).
    #[inline]
    pub fn energy_j(&self, angle_rad: f64, contact_radius_m: f64) -> f64 {
        0.5 * self.stiffness_per_volume_pa * contact_radius_m.powi(3) * angle_rad * angle_rad
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twist_yields_at_the_critical_angle() {
        let g = crate::Material::silica().shear_modulus_pa();
        let t = TwistingSpring { stiffness_per_volume_pa: 16.0 / 3.0 * g, yield_per_volume_pa: g / (3.0 * std::f64::consts::PI), yielding: true };
        let a: f64 = 13.48e-9;
        let critical = 1.0 / (16.0 * std::f64::consts::PI);
        let mut th = 0.0;
        let s = t.update(&mut th, 0.9 * critical, 1.0, a);
        assert!(!s.yielded);
        let s = t.update(&mut th, 0.9 * critical, 1.0, a);
        assert!(s.yielded);
        assert!((th - critical).abs() < 1e-15);
        assert!((s.load.abs() / (g * a.powi(3) / (3.0 * std::f64::consts::PI)) - 1.0).abs() < 1e-12);
    }
}
