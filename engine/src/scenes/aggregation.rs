//! Homogeneous placement and geometric de-overlap: steps 1–2 of target algorithm T (physics.md §8),
//! the paper's "filling grains homogeneously into a box until the required filling factor is
//! reached" [P §2.1] read literally.
//!
//! 1. N centres uniform in the box, periodic in x, y and z (period H), as [`super::placement`]
//!    is, so that the material is homogeneous up to the faces [`super::target`] opens.
//! 2. Gauss–Seidel sweeps over the pairs closer than the bond length d_c = 2R − δ_eq: each sweep
//!    moves both members of such a pair symmetrically apart along their line of centres until
//!    d = d_c, in a fixed pair order. The sweeps stop when no pair overlaps by more than
//!    [`TOLERANCE_OF_BOND_OVERLAP`] δ_eq beyond d_c. Every contact left is then (nearly) at
//!    equilibrium overlap; physics.md §8 measured ⟨C⟩ ≈ 2.33 and 7 % isolated grains at this point.
//!
//! Step 3, the adhesive aggregation at random velocities that raises ⟨C⟩, is the full contact
//! model's and runs in [`super::target::build_target`].
//!
//! Unlike sticky insertion, the contacts here come from the random geometry itself, so the
//! network's loops are those of a random packing and not those of a grown tree with a share of
//! double attachments.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::contact::Vec3;
use crate::domain::{Domain, wrap_coordinate};
use crate::error::ParamError;

/// The sweeps stop once every pair is at least d_c − this × δ_eq apart (physics.md §8, T step 2:
/// "stop when the maximum excess is below 1e-3 δ_eq").
pub const TOLERANCE_OF_BOND_OVERLAP: f64 = 1e-3;

/// Most Gauss–Seidel sweeps before the de-overlap gives up (a filling factor near jamming).
pub const MAX_SWEEPS: usize = 20_000;

/// Parameters of the homogeneous placement and its de-overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Deoverlap {
    /// Number of grains.
    pub grains: usize,
    /// The periodic box (x, y).
    pub domain: Domain,
    /// Period H in z (m): centres in z ∈ [0, H).
    pub height_m: f64,
    /// Bond length d_c = 2R − δ_eq (m).
    pub bond_m: f64,
    /// Equilibrium overlap δ_eq (m): the unit of the stopping tolerance.
    pub equilibrium_overlap_m: f64,
    /// RNG seed.
    pub seed: u64,
}

impl Deoverlap {
    fn periods(&self) -> [f64; 3] {
        [self.domain.period_x_m, self.domain.period_y_m, self.height_m]
    }

    /// Minimum-image separation a − b, periodic in x, y and z.
    fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = self.domain.separation(a, b);
        d.z -= self.height_m * (d.z / self.height_m).round();
        d
    }

    /// Places the grains and de-overlaps them; returns their centres (x, y in [0, L), z in [0, H))
    /// and the number of sweeps it took.
    pub fn run(&self) -> Result<(Vec<Vec3>, usize), ParamError> {
        let [lx, ly, lz] = self.periods();
        // Pairs are listed out to d_c + skin and the list rebuilt every sweep, so a pair that
        // comes closer during a sweep is found at the next one; the stop test uses a fresh list.
        let cutoff_m = 1.25 * self.bond_m;
        if lx.min(ly).min(lz) < 3.0 * cutoff_m {
            return Err(ParamError::new("height_m", format!("a period below {} m (3 cells of the pair search) is too small to de-overlap", 3.0 * cutoff_m)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut pos: Vec<Vec3> =
            (0..self.grains).map(|_| Vec3::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly, rng.random::<f64>() * lz)).collect();
        let tolerance_m = TOLERANCE_OF_BOND_OVERLAP * self.equilibrium_overlap_m;
        for sweep in 0..MAX_SWEEPS {
            let pairs = self.pairs_within(&pos, cutoff_m);
            let mut worst_m: f64 = 0.0;
            for &(i, j) in &pairs {
                let d = self.separation(&pos[j], &pos[i]);
                let dist = d.norm();
                let excess = self.bond_m - dist;
                if excess <= 0.0 {
                    continue;
                }
                worst_m = worst_m.max(excess);
                // Coincident centres (probability zero, but deterministic): part along z.
                let n = if dist > 1e-12 * self.bond_m { d / dist } else { Vec3::z() };
                let push = n * (0.5 * excess);
                pos[i] -= push;
                pos[j] += push;
                for k in [i, j] {
                    let p = &mut pos[k];
                    p.x = wrap_coordinate(p.x, lx);
                    p.y = wrap_coordinate(p.y, ly);
                    p.z = wrap_coordinate(p.z, lz);
                }
            }
            if worst_m < tolerance_m {
                return Ok((pos, sweep));
            }
        }
        Err(ParamError::new("filling", format!("the de-overlap did not converge in {MAX_SWEEPS} sweeps; lower the filling factor")))
    }

    /// Pairs (i < j) with minimum-image distance below `cutoff_m`, in increasing (i, j) order.
    fn pairs_within(&self, pos: &[Vec3], cutoff_m: f64) -> Vec<(usize, usize)> {
        let periods = self.periods();
        // Cells at least `cutoff_m` wide, at least 3 per period (`run` checks the periods), so that
        // the 27 neighbours of a cell are distinct.
        let n: [usize; 3] = periods.map(|l| ((l / cutoff_m).floor() as usize).max(3));
        let cell_of = |p: &Vec3| -> [usize; 3] {
            let c = |x: f64, l: f64, k: usize| ((x / l * k as f64) as usize).min(k - 1);
            [c(p.x, periods[0], n[0]), c(p.y, periods[1], n[1]), c(p.z, periods[2], n[2])]
        };
        let index = |c: [usize; 3]| (c[2] * n[1] + c[1]) * n[0] + c[0];
        let mut cells: Vec<Vec<usize>> = vec![Vec::new(); n[0] * n[1] * n[2]];
        for (k, p) in pos.iter().enumerate() {
            cells[index(cell_of(p))].push(k);
        }
        let cutoff_sq = cutoff_m * cutoff_m;
        let mut pairs = Vec::new();
        for (i, p) in pos.iter().enumerate() {
            let c = cell_of(p);
            for dz in [n[2] - 1, 0, 1] {
                for dy in [n[1] - 1, 0, 1] {
                    for dx in [n[0] - 1, 0, 1] {
                        let nb = [(c[0] + dx) % n[0], (c[1] + dy) % n[1], (c[2] + dz) % n[2]];
                        for &j in &cells[index(nb)] {
                            if j > i && self.separation(&pos[j], p).norm_squared() < cutoff_sq {
                                pairs.push((i, j));
                            }
                        }
                    }
                }
            }
        }
        pairs.sort_unstable();
        pairs
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small() -> Deoverlap {
        let r = 0.76e-6;
        let side = 12e-6;
        let v_g = 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        Deoverlap {
            grains: (0.36 * side * side * side / v_g).round() as usize,
            domain: Domain::square(side).unwrap(),
            height_m: side,
            bond_m: 2.0 * r - 4.78e-10,
            equilibrium_overlap_m: 4.78e-10,
            seed: 3,
        }
    }

    /// Invariant of the stop: no pair (brute force over all images) is closer than d_c − tolerance.
    #[test]
    fn no_pair_overlaps_beyond_the_bond_after_the_sweeps() {
        let d = small();
        let (pos, sweeps) = d.run().unwrap();
        assert!(sweeps > 0);
        let min_allowed = d.bond_m - TOLERANCE_OF_BOND_OVERLAP * d.equilibrium_overlap_m;
        let mut at_bond = 0;
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let dist = d.separation(&pos[j], &pos[i]).norm();
                assert!(dist >= min_allowed, "pair ({i}, {j}) at {dist} m < {min_allowed} m");
                if dist <= 2.0 * 0.76e-6 {
                    at_bond += 1;
                }
            }
        }
        // Contacts exist (the random overlaps became bonds): ⟨C⟩ well above zero, below 8φ = 2.88.
        let c = 2.0 * at_bond as f64 / pos.len() as f64;
        assert!(c > 1.5 && c < 2.88, "⟨C⟩ after de-overlap = {c}");
        for p in &pos {
            assert!((0.0..12e-6).contains(&p.x) && (0.0..12e-6).contains(&p.y) && (0.0..12e-6).contains(&p.z));
        }
    }

    /// Same seed, same centres (bit for bit); another seed, another packing.
    #[test]
    fn the_placement_is_deterministic() {
        let a = small().run().unwrap().0;
        let b = small().run().unwrap().0;
        assert_eq!(a, b);
        let c = Deoverlap { seed: 4, ..small() }.run().unwrap().0;
        assert_ne!(a, c);
    }
}
