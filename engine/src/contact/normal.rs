//! Normal elasticity: Hertz, the δ^{3/2} part of [P Eq. 1] (Pöschel & Schwager 2005).

/// Hertz repulsion of two equal spheres, f_el = k_H δ^{3/2} with k_H = (4/3) M √R_red
/// ([P Eq. 1]; physics.md §1–§2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzElastic {
    /// k_H (N m^-3/2).
    pub prefactor_n_m1_5: f64,
}

impl HertzElastic {
    /// Elastic force k_H δ √δ (N), given δ and √δ (both already needed by the caller).
    #[inline]
    pub fn force_n(&self, overlap_m: f64, sqrt_overlap: f64) -> f64 {
        self.prefactor_n_m1_5 * overlap_m * sqrt_overlap
    }

    /// Elastic energy (2/5) k_H δ^{5/2} (J), the potential of [`Self::force_n`].
    #[inline]
    pub fn energy_j(&self, overlap_m: f64, sqrt_overlap: f64) -> f64 {
        0.4 * self.prefactor_n_m1_5 * overlap_m * overlap_m * sqrt_overlap
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn energy_is_the_potential_of_the_force() {
        let h = HertzElastic { prefactor_n_m1_5: 2.2852e7 };
        let (d, e) = (3e-9, 1e-13);
        let numeric = (h.energy_j(d + e, (d + e).sqrt()) - h.energy_j(d - e, (d - e).sqrt())) / (2.0 * e);
        assert!((numeric / h.force_n(d, d.sqrt()) - 1.0).abs() < 1e-6);
    }
}
