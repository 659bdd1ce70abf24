//! Normal dissipation: viscoelastic damping, the A δ̇ part of [P Eq. 1] (Brilliantov et al. 1996).

/// Viscoelastic damping. [P Eq. 1] reads f_rep = k_H √δ (δ + A δ̇): the dissipative force is
/// k_H A √δ δ̇. Brilliantov's form writes (3/2)A_B for A; [`Self::factor`] = 1 implements Eq. 1
/// literally (default, physics.md §2), 1.5 the Brilliantov reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViscoelasticDamping {
    /// k_H A × factor (N s m^-3/2): the force per √δ δ̇.
    pub coefficient: f64,
    /// Clamp the total repulsion f_rep ≥ 0 during fast separation (physics.md §2: off by default,
    /// as LAMMPS `limit_damping`).
    pub clamp_repulsion: bool,
}

impl ViscoelasticDamping {
    /// Damping force k_H A √δ δ̇ (N); positive (repulsive) while approaching.
    #[inline]
    pub fn force_n(&self, sqrt_overlap: f64, approach_rate_m_s: f64) -> f64 {
        self.coefficient * sqrt_overlap * approach_rate_m_s
    }

    /// The total repulsion f_rep = f_el + f_damp, clamped at zero if asked.
    #[inline]
    pub fn repulsion_n(&self, elastic_n: f64, damping_n: f64) -> f64 {
        let f = elastic_n + damping_n;
        if self.clamp_repulsion { f.max(0.0) } else { f }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn damping_opposes_motion_and_clamp_limits_pull() {
        let d = ViscoelasticDamping { coefficient: 2.2852e7 * 0.5e-9, clamp_repulsion: false };
        assert!(d.force_n(1e-5, 1.0) > 0.0);
        assert!(d.force_n(1e-5, -1.0) < 0.0);
        assert_eq!(d.repulsion_n(1e-7, -3e-7), -2e-7);
        let c = ViscoelasticDamping { clamp_repulsion: true, ..d };
        assert_eq!(c.repulsion_n(1e-7, -3e-7), 0.0);
    }
}
