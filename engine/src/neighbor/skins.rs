//! Velocity-adaptive Verlet skins: every grain has its own half-skin, so the few fast grains
//! (projectile, ejecta) no longer set the rebuild rate of a bed at rest.
//!
//! The classic criterion — one skin s, rebuild when any grain has moved s/2 — lets the fastest
//! grain decide for all: at 150 m/s a grain crosses s/2 = 0.05 R in 5 steps of 50 ps. Measured on
//! the bench scene (bench-step, 69,000 grains, N_p = 50 at 150 m/s): in its first 1000 steps every
//! one of the 172 rebuilds was triggered by projectile grains only.
//!
//! The generalisation is exact (no contact can be missed) for any choice of the skins:
//! - **Active list.** At a build, pair (i, j) is listed iff |r_ij| < 2R + h_i + h_j. While every
//!   grain has moved less than its own h_i, an unlisted pair stays farther apart than
//!   2R + h_i + h_j − d_i − d_j > 2R: not touching. So a rebuild is due when some d_i ≥ h_i.
//! - **Candidates.** At a cell search, pair (i, j) is a candidate iff |r_ij| < 2R + H_i + H_j. A
//!   later re-filter with half-skins h_i lists every pair it must iff d'_i + h_i ≤ H_i for every
//!   grain (d'_i: displacement since the search), by the same argument. Nothing in it needs the
//!   references x0_i of one time: a local search (`PairList::search_locally`) renews the
//!   reference and H of the few grains that outran theirs and lists their pairs against the
//!   others' old references, and the list stays exact.
//!
//! Only the cost depends on the choice. A grain gets the half-skin that its present speed needs
//! for `reach_time_s` of flight (at least the classic s/2), and the candidate half-skin for
//! `reach_time_s + candidate_reach_time_s` (at least S/2, at most R, so that a fast grain's
//! search stays within two cells). With both times zero every grain has s/2 and S/2: the classic
//! two-level list. A listed pair that does not touch adds an exact zero (pipeline.rs), so the
//! loads do not depend on which extra pairs are listed, and positions are wrapped into the box on
//! the classic list's schedule whatever the skins ([`super::wrap`]): the trajectory is the same,
//! bit for bit, for every choice (tested: `scenes::adaptive_and_classic_skins_give_the_same_bits`).
//! Before that schedule, wrapping at this list's own cell searches moved the trajectory at
//! round-off (first seen after 2682 steps of the 30 µm bench scene, a grain at y = −1.5e-10 m
//! wrapped in one run and not yet in the other), which kept these skins an option.

use crate::contact::Vec3;

/// How the per-grain half-skins are chosen (all lengths in m, times in s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkinPolicy {
    /// Centre distance below which two grains touch: 2R.
    pub contact_distance_m: f64,
    /// Smallest active half-skin: s/2 of the classic list.
    pub min_half_skin_m: f64,
    /// Smallest candidate half-skin: S/2 of the classic list (≥ `min_half_skin_m`).
    pub min_candidate_half_skin_m: f64,
    /// Largest candidate half-skin (a cap on the cost of a fast grain's search).
    pub max_candidate_half_skin_m: f64,
    /// Flight time an active half-skin should cover at the grain's present speed.
    pub reach_time_s: f64,
    /// Further flight time the candidate half-skin should cover.
    pub candidate_reach_time_s: f64,
}

impl SkinPolicy {
    /// One cutoff for every pair and no velocity dependence: pairs closer than `cutoff_m`, every
    /// rebuild a cell search (for static neighbour queries).
    pub fn fixed(cutoff_m: f64) -> Self {
        Self {
            contact_distance_m: cutoff_m,
            min_half_skin_m: 0.0,
            min_candidate_half_skin_m: 0.0,
            max_candidate_half_skin_m: 0.0,
            reach_time_s: 0.0,
            candidate_reach_time_s: 0.0,
        }
    }

    /// True when some grain may get more than the smallest skins.
    pub fn adaptive(&self) -> bool {
        self.reach_time_s > 0.0 || self.candidate_reach_time_s > 0.0
    }

    /// The active half-skin a grain moving at `vel` asks for.
    #[inline]
    pub fn wanted_half_skin_m(&self, vel: &Vec3) -> f64 {
        self.min_half_skin_m.max(vel.norm() * self.reach_time_s)
    }

    /// The candidate half-skin of a grain moving at `vel`, capped at `cap_m` (at least the
    /// smallest one).
    #[inline]
    pub fn candidate_half_skin_m(&self, vel: &Vec3, cap_m: f64) -> f64 {
        let wanted = vel.norm() * (self.reach_time_s + self.candidate_reach_time_s);
        self.min_candidate_half_skin_m.max(wanted.min(cap_m))
    }
}

/// The silica grains' policy with the default adaptive skins at 50 ps (tests).
#[cfg(test)]
pub(crate) fn test_policy() -> SkinPolicy {
    SkinPolicy {
        contact_distance_m: 1.52e-6,
        min_half_skin_m: 0.038e-6,
        min_candidate_half_skin_m: 0.19e-6,
        max_candidate_half_skin_m: 0.76e-6,
        reach_time_s: 50.0 * 5e-11,
        candidate_reach_time_s: 100.0 * 5e-11,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A grain at rest gets the classic skins; one at 150 m/s what 50 (active) and 150 (candidate)
    /// steps of flight need, the latter capped.
    #[test]
    fn skins_follow_the_speed_between_their_bounds() {
        let p = test_policy();
        assert_eq!(p.wanted_half_skin_m(&Vec3::zeros()), 0.038e-6);
        assert_eq!(p.candidate_half_skin_m(&Vec3::zeros(), p.max_candidate_half_skin_m), 0.19e-6);
        let fast = Vec3::new(0.0, 0.0, -150.0);
        assert!((p.wanted_half_skin_m(&fast) - 150.0 * 50.0 * 5e-11).abs() < 1e-20);
        assert_eq!(p.candidate_half_skin_m(&fast, p.max_candidate_half_skin_m), 0.76e-6);
        let moderate = Vec3::new(40.0, 0.0, 0.0);
        assert!((p.candidate_half_skin_m(&moderate, 1.0) - 40.0 * 150.0 * 5e-11).abs() < 1e-20);
        assert_eq!(p.candidate_half_skin_m(&Vec3::new(10.0, 0.0, 0.0), 1.0), 0.19e-6);
        assert!(!SkinPolicy::fixed(1e-6).adaptive() && p.adaptive());
    }
}
