//! The Verlet pair list with per-contact history and a per-grain incidence list.

use rayon::prelude::*;

use super::cells::CellGrid;
use crate::contact::{ContactHistory, PairLoad, Vec3};
use crate::domain::Domain;

/// One listed pair i < j, with the periodic image of j to use while this list lives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Pair {
    /// Lower grain index.
    pub i: u32,
    /// Higher grain index.
    pub j: u32,
    /// r_ij = x_i − x_j + (shift_x Lx, shift_y Ly, 0): the minimum image at build time.
    pub shift: [i8; 2],
}

/// Grains per work unit of the parallel build. Fixed, so the output never depends on threads.
const BUILD_BLOCK: usize = 512;

/// All pairs within the cutoff, sorted by (i, j), with their contact state.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// The pairs, sorted by (i, j).
    pub pairs: Vec<Pair>,
    /// Contact history of each pair (zero when not touching).
    pub history: Vec<ContactHistory>,
    /// Loads of the last force evaluation of each pair.
    pub load: Vec<PairLoad>,
    /// Incidence CSR: entries of grain g are `incidence[offsets[g]..offsets[g + 1]]`; an entry is
    /// `pair_index << 1 | role` with role 0 when g is the pair's i and 1 when it is j. Ascending
    /// pair order, so the per-grain sum has a fixed order.
    pub offsets: Vec<u32>,
    /// See [`Self::offsets`].
    pub incidence: Vec<u32>,
    /// Positions at the last build (for the skin criterion).
    pub reference_pos: Vec<Vec3>,
    /// Number of builds so far.
    pub builds: u64,
    cells: CellGrid,
}

impl PairList {
    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// True when no pair is listed.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
    }

    /// Separation r_ij of a listed pair.
    #[inline]
    pub fn separation(pos: &[Vec3], pair: &Pair, domain: &Domain) -> Vec3 {
        let mut r = pos[pair.i as usize] - pos[pair.j as usize];
        r.x += pair.shift[0] as f64 * domain.period_x_m;
        r.y += pair.shift[1] as f64 * domain.period_y_m;
        r
    }

    /// Rebuilds the list for `pos` (x, y already wrapped into the box) with cutoff `cutoff_m`,
    /// carrying over the history of every pair that is still listed. Grain indices must not have
    /// changed since the last build.
    pub fn rebuild(&mut self, pos: &[Vec3], domain: &Domain, cutoff_m: f64) {
        self.cells.build(pos, domain, cutoff_m);
        let cells = &self.cells;
        let cutoff_sq = cutoff_m * cutoff_m;
        let n = pos.len();
        let blocks: Vec<Vec<Pair>> = (0..n.div_ceil(BUILD_BLOCK))
            .into_par_iter()
            .map(|b| {
                let mut out = Vec::new();
                let mut hood = Vec::with_capacity(27);
                let mut row: Vec<Pair> = Vec::with_capacity(32);
                for i in b * BUILD_BLOCK..((b + 1) * BUILD_BLOCK).min(n) {
                    row.clear();
                    cells.neighbourhood(cells.cell_of[i] as usize, &mut hood);
                    for &c in &hood {
                        for &j in &cells.grains[cells.start[c] as usize..cells.start[c + 1] as usize] {
                            if (j as usize) <= i {
                                continue;
                            }
                            let d = pos[i] - pos[j as usize];
                            let sx = -(d.x / domain.period_x_m).round();
                            let sy = -(d.y / domain.period_y_m).round();
                            let r = Vec3::new(d.x + sx * domain.period_x_m, d.y + sy * domain.period_y_m, d.z);
                            if r.norm_squared() < cutoff_sq {
                                row.push(Pair { i: i as u32, j, shift: [sx as i8, sy as i8] });
                            }
                        }
                    }
                    row.sort_unstable_by_key(|p| p.j);
                    out.extend_from_slice(&row);
                }
                out
            })
            .collect();
        let new_pairs: Vec<Pair> = blocks.concat();
        self.history = carry_over(&self.pairs, &self.history, &new_pairs);
        self.pairs = new_pairs;
        self.load.clear();
        self.load.resize(self.pairs.len(), PairLoad::default());
        self.build_incidence(n);
        self.reference_pos.clear();
        self.reference_pos.extend_from_slice(pos);
        self.builds += 1;
    }

    fn build_incidence(&mut self, n: usize) {
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for p in &self.pairs {
            self.offsets[p.i as usize + 1] += 1;
            self.offsets[p.j as usize + 1] += 1;
        }
        for g in 0..n {
            self.offsets[g + 1] += self.offsets[g];
        }
        self.incidence.clear();
        self.incidence.resize(2 * self.pairs.len(), 0);
        let mut fill = self.offsets[..n].to_vec();
        for (k, p) in self.pairs.iter().enumerate() {
            let k = k as u32;
            self.incidence[fill[p.i as usize] as usize] = k << 1;
            fill[p.i as usize] += 1;
            self.incidence[fill[p.j as usize] as usize] = (k << 1) | 1;
            fill[p.j as usize] += 1;
        }
    }

    /// Number of pairs currently in contact (non-zero load or history).
    pub fn contacts(&self) -> usize {
        self.load.iter().filter(|l| l.force_i != Vec3::zeros()).count()
    }

    /// Restores a list from a checkpoint: pairs with their histories; loads and incidence are
    /// recomputed. The caller must evaluate forces before integrating.
    pub fn restore(&mut self, pairs: Vec<Pair>, history: Vec<ContactHistory>, reference_pos: Vec<Vec3>, builds: u64) {
        let n = reference_pos.len();
        self.pairs = pairs;
        self.history = history;
        self.load.clear();
        self.load.resize(self.pairs.len(), PairLoad::default());
        self.build_incidence(n);
        self.reference_pos = reference_pos;
        self.builds = builds;
    }
}

/// History of each new pair: the old pair's if it was listed, zero otherwise (both sorted).
fn carry_over(old_pairs: &[Pair], old_history: &[ContactHistory], new_pairs: &[Pair]) -> Vec<ContactHistory> {
    let mut out = Vec::with_capacity(new_pairs.len());
    let mut k = 0;
    for p in new_pairs {
        let key = (p.i, p.j);
        while k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) < key {
            k += 1;
        }
        if k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) == key {
            out.push(old_history[k]);
        } else {
            out.push(ContactHistory::ZERO);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The list equals a brute-force O(N²) search, periodic in x and y.
    #[test]
    fn matches_brute_force() {
        let domain = Domain::square(10e-6).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pos: Vec<Vec3> = (0..400)
            .map(|_| Vec3::new(rng.random::<f64>() * 10e-6, rng.random::<f64>() * 10e-6, rng.random::<f64>() * 30e-6))
            .collect();
        let cutoff = 1.7e-6;
        let mut list = PairList::default();
        list.rebuild(&pos, &domain, cutoff);
        let mut brute = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if domain.separation(&pos[i], &pos[j]).norm() < cutoff {
                    brute.push((i as u32, j as u32));
                }
            }
        }
        let got: Vec<(u32, u32)> = list.pairs.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(got, brute);
        for p in &list.pairs {
            let r = PairList::separation(&pos, p, &domain);
            assert!((r - domain.separation(&pos[p.i as usize], &pos[p.j as usize])).norm() < 1e-18);
        }
        // Every pair appears exactly twice in the incidence list, with the right roles.
        assert_eq!(list.incidence.len(), 2 * list.pairs.len());
        for g in 0..pos.len() {
            for &e in &list.incidence[list.offsets[g] as usize..list.offsets[g + 1] as usize] {
                let p = list.pairs[(e >> 1) as usize];
                assert_eq!(if e & 1 == 0 { p.i } else { p.j }, g as u32);
            }
        }
    }

    #[test]
    fn history_survives_rebuild() {
        let domain = Domain::square(10e-6).unwrap();
        let pos = vec![Vec3::new(1e-6, 1e-6, 1e-6), Vec3::new(2.4e-6, 1e-6, 1e-6), Vec3::new(9.9e-6, 1e-6, 1e-6)];
        let mut list = PairList::default();
        list.rebuild(&pos, &domain, 1.7e-6);
        assert_eq!(list.len(), 2); // (0,1) direct and (0,2) through the periodic boundary.
        list.history[1].twist_rad = 0.25;
        let moved = vec![pos[0], pos[1] + Vec3::new(0.0, 5e-6, 0.0), pos[2]];
        list.rebuild(&moved, &domain, 1.7e-6);
        assert_eq!(list.pairs.iter().map(|p| (p.i, p.j)).collect::<Vec<_>>(), vec![(0, 2)]);
        assert_eq!(list.history[0].twist_rad, 0.25);
    }
}
