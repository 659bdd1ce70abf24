//! Adhesion: a constant attractive force while δ > 0 ([P Eq. 2]; Derjaguin et al. 1975).

/// Constant adhesion f_adh while the grains overlap, zero otherwise: a DMT-like step at δ = 0
/// with no hysteresis ([P §2.2]; physics.md §2). The potential −f_adh δ is continuous at δ = 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstantAdhesion {
    /// f_adh (N): 8πγR_red by [P Eq. 2], or a preset (physics.md §6).
    pub force_n: f64,
}

impl ConstantAdhesion {
    /// Adhesive potential −f_adh δ (J).
    #[inline]
    pub fn energy_j(&self, overlap_m: f64) -> f64 {
        -self.force_n * overlap_m
    }
}
