//! The Verlet pair list with per-contact history and a per-grain incidence list.

use rayon::prelude::*;

use super::cells::{CellGrid, wrap_cell};
use super::skins::SkinPolicy;
use crate::contact::{ContactHistory, Vec3};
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


/// All pairs within their cutoff 2R + h_i + h_j (per-grain half-skins, [`super::skins`]),
/// sorted by (i, j), with their contact state.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// The pairs, sorted by (i, j).
    pub pairs: Vec<Pair>,
    /// Contact history of each pair (zero when not touching).
    pub history: Vec<ContactHistory>,
    /// The load on grain j of each pair at the last force evaluation (the i side is summed while
    /// the pairs are evaluated, row by row).
    pub load_j: Vec<JLoad>,
    /// Rows: the pairs with i = g are `row_start[g]..row_start[g + 1]` (the list is sorted by i).
    pub row_start: Vec<u32>,
    /// j-incidence CSR: the pairs with j = g are `j_pairs[j_start[g]..j_start[g + 1]]`, in
    /// ascending order, so the per-grain sum has a fixed order.
    pub j_start: Vec<u32>,
    /// See [`Self::j_start`].
    pub j_pairs: Vec<u32>,
    /// The grain j of each j-incidence entry (`pairs[j_pairs[e]].j`, stored so that the gather
    /// reads it in sequence).
    pub j_of: Vec<u32>,
    /// Positions at the last build of the active list (for the skin criterion).
    pub reference_pos: Vec<Vec3>,
    /// Number of active-list builds so far.
    pub builds: u64,
    /// Candidate pairs: every pair closer than the candidate cutoff (2R + candidate skin) at the
    /// last cell search, sorted by (i, j). The active list is filtered from it, so most rebuilds
    /// need no cell search (see [`Self::refilter`]).
    pub candidates: Vec<Pair>,
    /// Positions at the last cell search.
    pub candidate_pos: Vec<Vec3>,
    /// Number of cell searches so far.
    pub searches: u64,
    /// Active half-skin h_i of each grain, chosen at the last build ([`super::skins`]).
    pub half_skin_m: Vec<f64>,
    /// Candidate half-skin H_i of each grain, chosen at the last cell search.
    pub candidate_half_skin_m: Vec<f64>,
    /// Number of local searches so far ([`Self::update`]): cell searches around the few grains
    /// that outran their candidate skin only. Not checkpointed (a count of this process's work).
    pub local_searches: u64,
    /// Makes [`Self::update`] search all cells whenever the candidates no longer hold, as the
    /// engines before local searches did (tests that emulate them).
    pub full_searches_only: bool,
    cells: CellGrid,
    /// The local searches' view of the cell grid: whether it bins the grains' candidate
    /// positions (false before the first search and after a restore), and the grains whose
    /// candidate position has moved since it was binned (`moved_in_grid`, flagged in
    /// `moved_flag`): their cells are stale, so the local search checks them one by one.
    grid_current: bool,
    moved_in_grid: Vec<u32>,
    moved_flag: Vec<bool>,
    // The grains a local search renews (flags, all false between searches).
    renew_flag: Vec<bool>,
    // The image of each grain's position at the last cell search (reused).
    images: Vec<[i8; 2]>,
    // Buffers of the previous build, reused so that rebuilds do not page in fresh memory.
    spare_pairs: Vec<Pair>,
    spare_history: Vec<ContactHistory>,
}

/// Force and torque on the j grain of a pair (the force on i is −`force_n`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JLoad {
    /// Force on j (N).
    pub force_n: Vec3,
    /// Torque on j (N m).
    pub torque_n_m: Vec3,
}


/// The grains at cell-order slots a and b as a pair (i < j) if |x_a − x_b + shift·L| < cutoff.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn pair_if_close(cell_pos: &[Vec3], grain_of: &[u32], a: usize, b: usize, shift: [i8; 2], lx: f64, ly: f64, cutoff_sq: f64) -> Option<Pair> {
    let (pa, pb) = (&cell_pos[a], &cell_pos[b]);
    let dx = pa.x - pb.x + shift[0] as f64 * lx;
    let dy = pa.y - pb.y + shift[1] as f64 * ly;
    let dz = pa.z - pb.z;
    if dx * dx + dy * dy + dz * dz < cutoff_sq {
        let (a, b) = (grain_of[a], grain_of[b]);
        Some(if a < b { Pair { i: a, j: b, shift } } else { Pair { i: b, j: a, shift: [-shift[0], -shift[1]] } })
    } else {
        None
    }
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

    /// Pairs closer than `cutoff_m`, from one cell search (a static neighbour query).
    pub fn within(pos: &[Vec3], domain: &Domain, cutoff_m: f64) -> PairList {
        let mut list = PairList::default();
        list.rebuild(pos, &[], domain, &SkinPolicy::fixed(cutoff_m));
        list
    }

    /// Follows a wrap of the positions ([`super::wrap`]): grain g moved by −(k_x L_x, k_y L_y, 0)
    /// for its image k = `images[g]`, so its reference positions move with it and every pair's
    /// shift gains k_i − k_j (r_ij = x_i − x_j + shift·L stays the same vector).
    pub fn shift_images(&mut self, images: &[[i8; 2]], domain: &Domain) {
        if images.iter().all(|k| *k == [0, 0]) {
            return;
        }
        let offset = |k: [i8; 2]| Vec3::new(k[0] as f64 * domain.period_x_m, k[1] as f64 * domain.period_y_m, 0.0);
        for refs in [&mut self.reference_pos, &mut self.candidate_pos] {
            if refs.len() == images.len() {
                for (x0, &k) in refs.iter_mut().zip(images) {
                    if k != [0, 0] {
                        *x0 -= offset(k);
                    }
                }
            }
        }
        for p in self.pairs.iter_mut().chain(self.candidates.iter_mut()) {
            let (ki, kj) = (images[p.i as usize], images[p.j as usize]);
            p.shift = [p.shift[0] + ki[0] - kj[0], p.shift[1] + ki[1] - kj[1]];
        }
    }

    /// Cell search: rebuilds the candidate list for `pos` (x, y anywhere: the cells bin copies
    /// wrapped into the box, and the shifts are those of the unwrapped positions),
    /// with each grain's candidate half-skin H_i chosen from its velocity in `vel` by `policy`
    /// (`vel` is not read when the policy is not adaptive), then filters the active list from
    /// it ([`Self::refilter`]). Grain indices must not have changed since the last build. The box
    /// must be at least three smallest candidate cutoffs (2R + 2 min H) wide.
    ///
    /// Search: cells of side ≥ 2R + 2 min H, a half stencil (the cell itself and 13 of its 26
    /// neighbours), so each pair is examined once; periodic images come from the cell wrap, with
    /// no rounding per candidate. Pairs with a *fast* grain (H above the smallest) are left to a
    /// second, serial search around each fast grain with the pair's own cutoff 2R + H_i + H_j
    /// (H is capped so that it stays within ⌊(cells − 1)/2⌋ cells: no cell is visited twice and
    /// the image is the nearest). The pairs are then put in (i, j) order by a counting sort on i
    /// and a sort of each (short) row on j, which makes the order independent of how the search
    /// was split over threads.
    pub fn rebuild(&mut self, pos: &[Vec3], vel: &[Vec3], domain: &Domain, policy: &SkinPolicy) {
        let two_r = policy.contact_distance_m;
        let base_cutoff = two_r + 2.0 * policy.min_candidate_half_skin_m;
        let wrapped = |p: &Vec3| {
            let mut w = *p;
            domain.wrap(&mut w);
            w
        };
        self.images.clear();
        self.images.par_extend(pos.par_iter().with_min_len(4096).map(|p| domain.wrap_image(&mut p.clone())));
        let outside = self.images.iter().any(|k| *k != [0, 0]);
        self.cells.build(pos, domain, base_cutoff);
        let cells = &self.cells;
        let [nx, ny, nz] = cells.dims;
        let n = pos.len();
        let (lx, ly) = (domain.period_x_m, domain.period_y_m);

        let cap = candidate_cap_m(cells, policy);
        let min_h = policy.min_candidate_half_skin_m;
        self.candidate_half_skin_m.clear();
        if policy.adaptive() {
            self.candidate_half_skin_m.par_extend(vel.par_iter().with_min_len(4096).map(|v| policy.candidate_half_skin_m(v, cap)));
        } else {
            self.candidate_half_skin_m.resize(n, min_h);
        }
        let big_h = &self.candidate_half_skin_m[..];
        // Fast grains, by cell-order slot.
        let fast: Vec<bool> = cells.grains.iter().map(|&g| big_h[g as usize] > min_h).collect();
        let fast = &fast[..];

        let cutoff_sq = base_cutoff * base_cutoff;
        // Positions in cell order, so that the candidate loops read memory sequentially, wrapped
        // into the box (the shifts found between them are corrected by the images below).
        let cell_pos: Vec<Vec3> = cells.grains.iter().map(|&g| wrapped(&pos[g as usize])).collect();
        let cell_pos = &cell_pos[..];
        let grain_of = &cells.grains[..];
        let start = &cells.start;
        // A pair of two slow grains, if close.
        let push_slow = |out: &mut Vec<Pair>, a: usize, b: usize, shift: [i8; 2]| {
            if let Some(p) = pair_if_close(cell_pos, grain_of, a, b, shift, lx, ly, cutoff_sq) {
                if !(fast[a] || fast[b]) {
                    out.push(p);
                }
            }
        };
        // The grains of cells x0..=x1 of row (y, z): consecutive cells are consecutive in the
        // cell order, so a run of a row is one slice.
        let run = |x0: usize, x1: usize, y: usize, z: usize| {
            let row = (z * ny + y) * nx;
            start[row + x0] as usize..start[row + x1 + 1] as usize
        };
        let mut found: Vec<Vec<Pair>> = (0..nz)
            .into_par_iter()
            .map(|cz| {
                let mut out = Vec::new();
                // The half stencil (the 13 of the 26 neighbour cells after the own one in
                // (z, y, x) order) as runs along x: (x+1) in the own row,
                // (x−1..x+1) in the row y+1, and in the rows y−1..y+1 of the layer z+1. A run
                // that crosses the periodic x boundary is split in two, each with its shift.
                let scan = |home: std::ops::Range<usize>, x_lo: i64, x_hi: i64, y: i64, z: usize, out: &mut Vec<Pair>| {
                    let (y, sy) = wrap_cell(y, ny);
                    let mut x = x_lo;
                    while x <= x_hi {
                        let (xw, sx) = wrap_cell(x, nx);
                        // The longest stretch of this run inside one periodic image.
                        let last = if sx == 0 { x_hi.min(nx as i64 - 1) } else { x };
                        let xw_last = xw + (last - x) as usize;
                        for a_slot in home.clone() {
                            for b_slot in run(xw, xw_last, y, z) {
                                push_slow(out, a_slot, b_slot, [-sx, -sy]);
                            }
                        }
                        x = last + 1;
                    }
                };
                for cy in 0..ny {
                    for cx in 0..nx {
                        let home = (cz * ny + cy) * nx + cx;
                        let (hs, he) = (cells.start[home] as usize, cells.start[home + 1] as usize);
                        if hs == he {
                            continue;
                        }
                        // Same cell: every unordered pair once.
                        for a in hs..he {
                            for b in a + 1..he {
                                push_slow(&mut out, a, b, [0, 0]);
                            }
                        }
                        let (x, y) = (cx as i64, cy as i64);
                        scan(hs..he, x + 1, x + 1, y, cz, &mut out);
                        scan(hs..he, x - 1, x + 1, y + 1, cz, &mut out);
                        if cz + 1 < nz {
                            for dy in -1..=1 {
                                scan(hs..he, x - 1, x + 1, y + dy, cz + 1, &mut out);
                            }
                        }
                    }
                }
                out
            })
            .collect();

        // Around each fast grain a, every grain b within 2R + H_a + H_b (a pair of two fast
        // grains from the lower index).
        let h_max = big_h.iter().copied().fold(min_h, f64::max);
        let mut fast_pairs = Vec::new();
        for a in (0..fast.len()).filter(|&a| fast[a]) {
            let ga = grain_of[a];
            let h_a = big_h[ga as usize];
            cells.visit_cells_near(&cell_pos[a], two_r + h_a + h_max, |c, [sx, sy]| {
                for b in start[c] as usize..start[c + 1] as usize {
                    let gb = grain_of[b];
                    if b == a || (fast[b] && gb < ga) {
                        continue;
                    }
                    let c = two_r + h_a + big_h[gb as usize];
                    if let Some(p) = pair_if_close(cell_pos, grain_of, a, b, [-sx, -sy], lx, ly, c * c) {
                        fast_pairs.push(p);
                    }
                }
            });
        }
        found.push(fast_pairs);

        // Counting sort on i, then each row on j.
        let mut sorted = std::mem::take(&mut self.candidates);
        sorted.clear();
        let total: usize = found.iter().map(|v| v.len()).sum();
        sorted.resize(total, Pair { i: 0, j: 0, shift: [0, 0] });
        let mut row_start = vec![0u32; n + 1];
        for p in found.iter().flatten() {
            row_start[p.i as usize + 1] += 1;
        }
        for g in 0..n {
            row_start[g + 1] += row_start[g];
        }
        let mut fill = row_start.clone();
        let images = &self.images[..];
        for p in found.iter().flatten() {
            let mut q = *p;
            if outside {
                // Found between wrapped copies w = x − k·L: r_ij = w_i − w_j + s·L
                // = x_i − x_j + (s − k_i + k_j)·L.
                let (ki, kj) = (images[q.i as usize], images[q.j as usize]);
                q.shift = [q.shift[0] - ki[0] + kj[0], q.shift[1] - ki[1] + kj[1]];
            }
            sorted[fill[q.i as usize] as usize] = q;
            fill[q.i as usize] += 1;
        }
        for g in 0..n {
            sorted[row_start[g] as usize..row_start[g + 1] as usize].sort_unstable_by_key(|p| p.j);
        }

        self.candidates = sorted;
        self.candidate_pos.clear();
        self.candidate_pos.extend_from_slice(pos);
        self.searches += 1;
        self.grid_current = true;
        self.moved_in_grid.clear();
        self.moved_flag.clear();
        self.moved_flag.resize(n, false);
        self.refilter(pos, vel, domain, policy);
    }

    /// Brings the active list up to date for `pos` (it is due: some grain has moved its
    /// half-skin). While the candidates hold ([`Self::candidates_hold`]) it re-filters them; when
    /// some grains have outran their candidate half-skin and few need renewing (at most 1/64 of
    /// them: the projectile, fast ejecta and the grains the impact sets moving) it searches the
    /// cells around those grains alone ([`Self::search_locally`]) and re-filters; otherwise it
    /// searches all cells ([`Self::rebuild`]). On the relaxed paper target (N_p = 50 at 150 m/s,
    /// first 1000 steps) this turned 14 searches of all cells into 1 and 19 local ones, the
    /// neighbour phase from 13 % to 9.5 % of a step, bit for bit the same trajectory
    /// (results/bench/local-search-2026-12-15.log).
    ///
    /// Which of the three happens depends only on the list's state and `pos` (not on the cell
    /// grid the local search keeps), so a list restored from a checkpoint evolves exactly as the
    /// uninterrupted one: the same candidates, skins and builds.
    pub fn update(&mut self, pos: &[Vec3], vel: &[Vec3], domain: &Domain, policy: &SkinPolicy) {
        let Some((outran, renew)) = self.outran_candidates(pos, policy) else {
            return self.rebuild(pos, vel, domain, policy);
        };
        if !outran {
            self.refilter(pos, vel, domain, policy);
        } else if !self.full_searches_only && renew.len() * LOCAL_SEARCH_MAX_FRACTION <= pos.len() {
            self.search_locally(&renew, pos, vel, domain, policy);
            self.refilter(pos, vel, domain, policy);
        } else {
            self.rebuild(pos, vel, domain, policy);
        }
    }

    /// Whether some grain no longer satisfies [`Self::candidates_hold`]'s criterion, and the
    /// grains a local search would renew, in index order: those that have used up more than
    /// [`LOCAL_SEARCH_RENEW`] of their margin (renewing only the grains that outran it left the
    /// others with ever smaller active skins: twice the list builds on the paper target).
    /// `None` when there has been no cell search for these grains yet.
    fn outran_candidates(&self, pos: &[Vec3], policy: &SkinPolicy) -> Option<(bool, Vec<u32>)> {
        if self.searches == 0 || self.candidate_half_skin_m.len() != pos.len() || self.candidate_pos.len() != pos.len() {
            return None;
        }
        let used = |(x, x0): (&Vec3, &Vec3), h: f64| {
            let margin = h - policy.min_half_skin_m;
            let d2 = (x - x0).norm_squared();
            let outran = !(margin > 0.0 && d2 < margin * margin);
            (outran, outran || d2 >= LOCAL_SEARCH_RENEW * LOCAL_SEARCH_RENEW * margin * margin)
        };
        let grains = pos.par_iter().zip(&self.candidate_pos).zip(&self.candidate_half_skin_m).with_min_len(4096);
        let outran = grains.clone().any(|(x, &h)| used(x, h).0);
        if !outran {
            return Some((false, Vec::new()));
        }
        let renew = grains.enumerate().filter_map(|(k, (x, &h))| used(x, h).1.then_some(k as u32));
        Some((true, renew.collect()))
    }

    /// Local search: each grain a of `renew` (sorted) gets a new candidate reference (its position now)
    /// and candidate half-skin H_a (from its velocity, as at a cell search); its candidate pairs
    /// are dropped and found again — every grain b with |x0_a − x0_b| < 2R + H_a + H_b (minimum
    /// image), b's reference x0_b and H_b being whatever they are.
    ///
    /// Exact by the candidates' argument of [`super::skins`], which never needs the references to
    /// be of one time: a later re-filter lists every pair within 2R + h_i + h_j as long as each
    /// grain keeps d'_i + h_i ≤ H_i against its *own* reference. So the candidate list is always
    /// exactly the set of pairs within 2R + H_i + H_j of the current references, whichever
    /// searches made it.
    ///
    /// The grains b are found in the cell grid of the last cell search, around x0_a within
    /// 2R + H_a + max H. Grains whose reference has moved since that grid was binned are checked
    /// one by one instead (the grid is binned anew from the references when they become many, or
    /// after a restore: a matter of cost only).
    pub fn search_locally(&mut self, renew: &[u32], pos: &[Vec3], vel: &[Vec3], domain: &Domain, policy: &SkinPolicy) {
        let n = pos.len();
        let two_r = policy.contact_distance_m;
        let base_cutoff = two_r + 2.0 * policy.min_candidate_half_skin_m;
        if !self.grid_current || self.moved_in_grid.len() * GRID_REBIN_FRACTION > n {
            self.cells.build(&self.candidate_pos, domain, base_cutoff);
            self.grid_current = true;
            self.moved_in_grid.clear();
            self.moved_flag.clear();
            self.moved_flag.resize(n, false);
        }
        let cap = candidate_cap_m(&self.cells, policy);
        for &a in renew {
            let a = a as usize;
            self.candidate_pos[a] = pos[a];
            self.candidate_half_skin_m[a] = if policy.adaptive() { policy.candidate_half_skin_m(&vel[a], cap) } else { policy.min_candidate_half_skin_m };
            if !self.moved_flag[a] {
                self.moved_flag[a] = true;
                self.moved_in_grid.push(a as u32);
            }
        }
        self.renew_flag.resize(n, false);
        for &a in renew {
            self.renew_flag[a as usize] = true;
        }
        let flag = &self.renew_flag[..];
        let renewed = |b: u32| flag[b as usize];
        let (x0, big_h) = (&self.candidate_pos[..], &self.candidate_half_skin_m[..]);
        let h_max = big_h.iter().copied().fold(policy.min_candidate_half_skin_m, f64::max);
        let (lx, ly) = (domain.period_x_m, domain.period_y_m);
        let cells = &self.cells;
        let mut found = Vec::new();
        for &a in renew {
            let (ga, h_a) = (a as usize, big_h[a as usize]);
            let mut consider = |b: u32| {
                // A pair of two renewed grains is found from its lower one only.
                if b == a || (b < a && renewed(b)) {
                    return;
                }
                let r0 = x0[ga] - x0[b as usize];
                let shift = [-(r0.x / lx).round() as i8, -(r0.y / ly).round() as i8];
                let r = Vec3::new(r0.x + shift[0] as f64 * lx, r0.y + shift[1] as f64 * ly, r0.z);
                let c = two_r + h_a + big_h[b as usize];
                if r.norm_squared() < c * c {
                    found.push(if a < b { Pair { i: a, j: b, shift } } else { Pair { i: b, j: a, shift: [-shift[0], -shift[1]] } });
                }
            };
            let mut wa = x0[ga];
            domain.wrap(&mut wa);
            // (The image is found from the references below, not from the cell wrap.)
            cells.visit_cells_near(&wa, two_r + h_a + h_max, |c, _| {
                for &b in cells.members(c) {
                    if !self.moved_flag[b as usize] {
                        consider(b);
                    }
                }
            });
            for &b in &self.moved_in_grid {
                consider(b);
            }
        }
        found.sort_unstable_by_key(|p| (p.i, p.j));
        // The candidates without the renewed grains' pairs, merged with the new ones in (i, j)
        // order, in place: the kept pairs to the front, then a merge from the back into the room
        // made at the end (no pair is in both: every new one has a renewed grain).
        self.candidates.retain(|p| !(renewed(p.i) || renewed(p.j)));
        let (kept, added) = (self.candidates.len(), found.len());
        self.candidates.resize(kept + added, Pair { i: 0, j: 0, shift: [0, 0] });
        let c = &mut self.candidates[..];
        let (mut a, mut b) = (kept, added);
        while b > 0 {
            let w = a + b - 1;
            if a > 0 && (c[a - 1].i, c[a - 1].j) > (found[b - 1].i, found[b - 1].j) {
                c[w] = c[a - 1];
                a -= 1;
            } else {
                c[w] = found[b - 1];
                b -= 1;
            }
        }
        for &a in renew {
            self.renew_flag[a as usize] = false;
        }
        self.local_searches += 1;
    }

    /// True while a re-filter can still list every pair it must: no grain has come within the
    /// smallest active half-skin of its candidate half-skin (d'_i < H_i − min h).
    pub fn candidates_hold(&self, pos: &[Vec3], policy: &SkinPolicy) -> bool {
        matches!(self.outran_candidates(pos, policy), Some((false, _)))
    }

    /// Rebuilds the active list from the candidates: each grain's half-skin h_i is what its
    /// velocity asks for, within what its candidate half-skin still covers (h_i ≤ H_i − d'_i);
    /// the pairs now closer than 2R + h_i + h_j are listed, in (i, j) order, with every contact
    /// history carried over. Valid while [`Self::candidates_hold`]. Costs one pass over the
    /// candidates.
    pub fn refilter(&mut self, pos: &[Vec3], vel: &[Vec3], domain: &Domain, policy: &SkinPolicy) {
        let adaptive = policy.adaptive();
        let two_r = policy.contact_distance_m;
        let mut h = std::mem::take(&mut self.half_skin_m);
        h.clear();
        let mut active = std::mem::take(&mut self.spare_pairs);
        active.clear();
        if adaptive {
            h.par_extend(pos.par_iter().zip(&self.candidate_pos).zip(&self.candidate_half_skin_m).enumerate().with_min_len(4096).map(
                |(k, ((x, x0), &big_h))| policy.wanted_half_skin_m(&vel[k]).min(big_h - (x - x0).norm()),
            ));
            active.extend(self.candidates.iter().filter(|p| {
                let c = two_r + h[p.i as usize] + h[p.j as usize];
                Self::separation(pos, p, domain).norm_squared() < c * c
            }));
        } else {
            // Classic skin: every h is s/2 (what `candidates_hold` leaves), one cutoff 2R + s.
            h.resize(pos.len(), policy.min_half_skin_m);
            let c = two_r + 2.0 * policy.min_half_skin_m;
            active.extend(self.candidates.iter().filter(|p| Self::separation(pos, p, domain).norm_squared() < c * c));
        }
        self.half_skin_m = h;
        let mut history = std::mem::take(&mut self.spare_history);
        carry_over(&self.pairs, &self.history, &active, &mut history);
        self.spare_pairs = std::mem::replace(&mut self.pairs, active);
        self.spare_history = std::mem::replace(&mut self.history, history);
        self.load_j.clear();
        self.load_j.resize(self.pairs.len(), JLoad::default());
        self.build_incidence(pos.len());
        self.reference_pos.clear();
        self.reference_pos.extend_from_slice(pos);
        self.builds += 1;
    }

    fn build_incidence(&mut self, n: usize) {
        self.row_start.clear();
        self.row_start.resize(n + 1, 0);
        self.j_start.clear();
        self.j_start.resize(n + 1, 0);
        for p in &self.pairs {
            self.row_start[p.i as usize + 1] += 1;
            self.j_start[p.j as usize + 1] += 1;
        }
        for g in 0..n {
            self.row_start[g + 1] += self.row_start[g];
            self.j_start[g + 1] += self.j_start[g];
        }
        self.j_pairs.clear();
        self.j_pairs.resize(self.pairs.len(), 0);
        self.j_of.clear();
        self.j_of.resize(self.pairs.len(), 0);
        let mut fill = self.j_start[..n].to_vec();
        for (k, p) in self.pairs.iter().enumerate() {
            let e = fill[p.j as usize] as usize;
            self.j_pairs[e] = k as u32;
            self.j_of[e] = p.j;
            fill[p.j as usize] += 1;
        }
    }

    /// Number of pairs currently in contact.
    pub fn contacts(&self) -> usize {
        self.load_j.iter().filter(|l| l.force_n != Vec3::zeros()).count()
    }

    /// Heap memory held by the list, its spare buffers and its cell grid (bytes).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.pairs.capacity() * size_of::<Pair>()
            + self.history.capacity() * size_of::<ContactHistory>()
            + self.load_j.capacity() * size_of::<JLoad>()
            + (self.row_start.capacity() + self.j_start.capacity() + self.j_pairs.capacity() + self.j_of.capacity()) * size_of::<u32>()
            + (self.reference_pos.capacity() + self.candidate_pos.capacity()) * size_of::<Vec3>()
            + self.images.capacity() * size_of::<[i8; 2]>()
            + (self.half_skin_m.capacity() + self.candidate_half_skin_m.capacity()) * size_of::<f64>()
            + self.candidates.capacity() * size_of::<Pair>()
            + self.moved_in_grid.capacity() * size_of::<u32>()
            + self.moved_flag.capacity()
            + self.renew_flag.capacity()
            + self.spare_pairs.capacity() * size_of::<Pair>()
            + self.spare_history.capacity() * size_of::<ContactHistory>()
            + (self.cells.start.capacity() + self.cells.grains.capacity() + self.cells.cell_of.capacity()) * size_of::<u32>()
    }

    /// Restores a list from a checkpoint; the incidence is recomputed. Loads are left zero: they
    /// are rewritten by the next step before they are read.
    pub fn restore(&mut self, saved: SavedList) {
        let n = saved.reference_pos.len();
        self.candidates = saved.candidates;
        self.candidate_pos = saved.candidate_pos;
        self.candidate_half_skin_m = saved.candidate_half_skin_m;
        self.searches = saved.searches;
        self.pairs = saved.pairs;
        self.history = saved.history;
        self.load_j.clear();
        self.load_j.resize(self.pairs.len(), JLoad::default());
        self.build_incidence(n);
        self.reference_pos = saved.reference_pos;
        self.half_skin_m = saved.half_skin_m;
        self.builds = saved.builds;
        // The cell grid is not saved: the next local search bins one from the references.
        self.grid_current = false;
    }
}

/// What a checkpoint keeps of a [`PairList`] (the fields of the same names).
#[derive(Clone, Debug, Default)]
#[allow(missing_docs)]
pub struct SavedList {
    pub candidates: Vec<Pair>,
    pub candidate_pos: Vec<Vec3>,
    pub candidate_half_skin_m: Vec<f64>,
    pub searches: u64,
    pub pairs: Vec<Pair>,
    pub history: Vec<ContactHistory>,
    pub reference_pos: Vec<Vec3>,
    pub half_skin_m: Vec<f64>,
    pub builds: u64,
}

/// A local search is made when at most 1/this of the grains need renewing
/// (more, and the cell search of all grains is cheaper than the merge and the one-by-one checks).
const LOCAL_SEARCH_MAX_FRACTION: usize = 64;

/// A local search renews every grain that has moved more than this fraction of its candidate
/// margin H − min h.
const LOCAL_SEARCH_RENEW: f64 = 0.5;

/// The local searches bin the grid anew when more than 1/this of the grains have moved their
/// candidate reference since it was binned.
const GRID_REBIN_FRACTION: usize = 16;

/// The cap on candidate half-skins, so that a fast pair's cutoff 2R + H_i + H_j spans at most
/// ⌊(cells − 1)/2⌋ cells of `cells` in x and y: no cell is visited twice around a grain, and the
/// image found is the nearest. Depends on the box and the policy only.
fn candidate_cap_m(cells: &CellGrid, policy: &SkinPolicy) -> f64 {
    let [nx, ny, _] = cells.dims;
    let side_min = cells.side_m.iter().copied().fold(f64::INFINITY, f64::min);
    let k_max = (nx.min(ny).saturating_sub(1) / 2).max(1);
    policy.max_candidate_half_skin_m.min(0.5 * (k_max as f64 * side_min - policy.contact_distance_m))
}

/// Pairs per parallel unit of [`carry_over`].
const CARRY_CHUNK: usize = 8192;

/// History of each new pair: the old pair's if it was listed, zero otherwise (both sorted).
/// In parallel over chunks of the new list; each chunk finds its start in the old list by
/// binary search, so the result does not depend on the split.
fn carry_over(old_pairs: &[Pair], old_history: &[ContactHistory], new_pairs: &[Pair], out: &mut Vec<ContactHistory>) {
    out.clear();
    out.resize(new_pairs.len(), ContactHistory::ZERO);
    out.par_chunks_mut(CARRY_CHUNK).zip(new_pairs.par_chunks(CARRY_CHUNK)).for_each(|(out, new_pairs)| {
        let Some(first) = new_pairs.first() else { return };
        let mut k = old_pairs.partition_point(|p| (p.i, p.j) < (first.i, first.j));
        for (h, p) in out.iter_mut().zip(new_pairs) {
            let key = (p.i, p.j);
            while k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) < key {
                k += 1;
            }
            if k < old_pairs.len() && (old_pairs[k].i, old_pairs[k].j) == key {
                *h = old_history[k];
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Every pair (i < j) whose minimum-image distance is below `cutoff(i, j)`, by brute force.
    fn brute_force_pairs(domain: &Domain, pos: &[Vec3], cutoff: &dyn Fn(usize, usize) -> f64) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                if domain.separation(&pos[i], &pos[j]).norm() < cutoff(i, j) {
                    out.push((i as u32, j as u32));
                }
            }
        }
        out
    }

    /// The list equals a brute-force O(N²) search, periodic in x and y.
    #[test]
    fn matches_brute_force() {
        let domain = Domain::square(10e-6).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pos: Vec<Vec3> = (0..400)
            .map(|_| Vec3::new(rng.random::<f64>() * 10e-6, rng.random::<f64>() * 10e-6, rng.random::<f64>() * 30e-6))
            .collect();
        let cutoff = 1.7e-6;
        let list = PairList::within(&pos, &domain, cutoff);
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
        // Rows hold exactly the pairs of their i; the j-incidence exactly those of their j.
        assert_eq!(list.j_pairs.len(), list.pairs.len());
        for g in 0..pos.len() {
            for k in list.row_start[g]..list.row_start[g + 1] {
                assert_eq!(list.pairs[k as usize].i, g as u32);
            }
            for e in list.j_start[g] as usize..list.j_start[g + 1] as usize {
                assert_eq!(list.pairs[list.j_pairs[e] as usize].j, g as u32);
                assert_eq!(list.j_of[e], g as u32);
            }
        }
    }

    /// With velocity-adaptive skins the candidates are exactly the pairs within 2R + H_i + H_j
    /// and the active pairs those within 2R + h_i + h_j (brute force, minimum image), for a mix
    /// of grains at rest, fast grains (some near the periodic edges, some far above the bed where
    /// the cell grid clamps its layers) and a re-filter after every grain has moved.
    #[test]
    fn adaptive_skins_list_exactly_the_pairs_within_their_cutoffs() {
        let domain = Domain::square(12e-6).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let n = 900;
        let mut pos: Vec<Vec3> = (0..n)
            .map(|_| Vec3::new(rng.random::<f64>() * 12e-6, rng.random::<f64>() * 12e-6, rng.random::<f64>() * 12e-6))
            .collect();
        for p in pos.iter_mut().take(40) {
            p.z += 60e-6 * rng.random::<f64>();
        }
        let vel: Vec<Vec3> = (0..n)
            .map(|k| {
                let speed = if k % 9 == 0 { 200.0 * rng.random::<f64>() } else { 0.01 };
                Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5).normalize() * speed
            })
            .collect();
        let policy = super::super::skins::test_policy();
        let brute = |pos: &[Vec3], cutoff: &dyn Fn(usize, usize) -> f64| brute_force_pairs(&domain, pos, cutoff);
        let mut list = PairList::default();
        list.rebuild(&pos, &vel, &domain, &policy);
        let big_h = list.candidate_half_skin_m.clone();
        assert!(big_h.iter().filter(|&&h| h > 0.19e-6).count() > 50, "some grains must be fast");
        assert!(big_h.iter().all(|&h| (0.19e-6..=0.76e-6).contains(&h)));
        let got: Vec<(u32, u32)> = list.candidates.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(got, brute(&pos, &|i, j| 1.52e-6 + big_h[i] + big_h[j]), "candidates");
        for p in &list.candidates {
            let r = PairList::separation(&pos, p, &domain);
            assert!((r - domain.separation(&pos[p.i as usize], &pos[p.j as usize])).norm() < 1e-18, "nearest image");
        }
        // Move every grain by less than its candidate half-skin minus the smallest half-skin.
        let moved: Vec<Vec3> = pos
            .iter()
            .zip(&big_h)
            .map(|(p, &h)| p + Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5).normalize() * 0.99 * (h - 0.038e-6))
            .collect();
        assert!(list.candidates_hold(&moved, &policy));
        list.refilter(&moved, &vel, &domain, &policy);
        let h = list.half_skin_m.clone();
        for k in 0..n {
            let d = (moved[k] - pos[k]).norm();
            assert!(h[k] >= 0.038e-6 * (1.0 - 1e-12) && h[k] + d <= big_h[k] * (1.0 + 1e-12), "grain {k}: h {} d {d} H {}", h[k], big_h[k]);
        }
        let got: Vec<(u32, u32)> = list.pairs.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(got, brute(&moved, &|i, j| 1.52e-6 + h[i] + h[j]), "active pairs");
        // One more small step of a fast grain past its reserve: the candidates no longer hold.
        let mut beyond = moved.clone();
        let k = (0..n).find(|&k| big_h[k] > 0.3e-6).unwrap();
        beyond[k] = pos[k] + Vec3::new(big_h[k], 0.0, 0.0);
        assert!(!list.candidates_hold(&beyond, &policy));

        // Positions need not be in the box (they are wrapped on their own schedule): grains a
        // period or so outside it give the same pairs with the shifts of their true positions,
        // and a wrap afterwards ([`PairList::shift_images`]) keeps every separation.
        let outside: Vec<Vec3> = moved
            .iter()
            .map(|p| p + Vec3::new(rng.random_range(-1..=1) as f64 * 12e-6, rng.random_range(-1..=1) as f64 * 12e-6, 0.0))
            .collect();
        let mut far = PairList::default();
        far.rebuild(&outside, &vel, &domain, &policy);
        let big_h = far.candidate_half_skin_m.clone();
        let got: Vec<(u32, u32)> = far.candidates.iter().map(|p| (p.i, p.j)).collect();
        assert_eq!(got, brute(&outside, &|i, j| 1.52e-6 + big_h[i] + big_h[j]), "candidates of grains outside the box");
        let nearest = |list: &PairList, pos: &[Vec3], what: &str| {
            for p in list.candidates.iter().chain(&list.pairs) {
                let r = PairList::separation(pos, p, &domain);
                assert!((r - domain.separation(&pos[p.i as usize], &pos[p.j as usize])).norm() < 1e-17, "{what}: nearest image");
            }
        };
        nearest(&far, &outside, "outside");
        let mut wrapped = outside.clone();
        let images: Vec<[i8; 2]> = wrapped.iter_mut().map(|p| domain.wrap_image(p)).collect();
        assert!(images.iter().filter(|k| **k != [0, 0]).count() > n / 2);
        let before: Vec<Vec3> = far.candidates.iter().map(|p| PairList::separation(&outside, p, &domain)).collect();
        far.shift_images(&images, &domain);
        nearest(&far, &wrapped, "after the wrap");
        for (p, r) in far.candidates.iter().zip(&before) {
            assert!((PairList::separation(&wrapped, p, &domain) - r).norm() < 1e-17, "the wrap changed a separation");
        }
        for (k, (x0, x)) in far.candidate_pos.iter().zip(&wrapped).enumerate() {
            assert!((x0 - x).norm() < 1e-17, "grain {k}: the reference position did not follow the wrap");
        }
    }

    /// Local searches keep the lists exact: 2400 grains (6 fast, 60 slow, the rest nearly at
    /// rest; some far above the bed, all free to leave the box) moved for 400 rounds with the
    /// adaptive and then the classic policy, the list brought up to date by [`PairList::update`]
    /// each round. After every 8th round the candidates are exactly the pairs within 2R + H_i + H_j
    /// of the grains' own candidate references (which local searches leave of different times),
    /// with the nearest image, and the active pairs exactly those within 2R + h_i + h_j now. Most
    /// searches must be local; a list restored without its cell grid (as from a checkpoint) bins
    /// one from the references, makes the same choices and keeps the same lists (every round).
    #[test]
    fn local_searches_keep_both_lists_exact() {
        let domain = Domain::square(20e-6).unwrap();
        let n = 2400;
        let brute = |pos: &[Vec3], cutoff: &dyn Fn(usize, usize) -> f64| brute_force_pairs(&domain, pos, cutoff);
        for policy in [super::super::skins::test_policy(), SkinPolicy { reach_time_s: 0.0, candidate_reach_time_s: 0.0, ..super::super::skins::test_policy() }] {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
            let mut pos: Vec<Vec3> = (0..n)
                .map(|_| Vec3::new(rng.random::<f64>() * 20e-6, rng.random::<f64>() * 20e-6, rng.random::<f64>() * 12e-6))
                .collect();
            for p in pos.iter_mut().step_by(50) {
                p.z += 30e-6 * rng.random::<f64>();
            }
            let mut vel: Vec<Vec3> = (0..n)
                .map(|k| {
                    let speed = match k % 400 {
                        0 => 50.0 + 100.0 * rng.random::<f64>(),
                        k if k % 40 == 5 => 2.0 + 13.0 * rng.random::<f64>(),
                        _ => 0.01,
                    };
                    Vec3::new(rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5).normalize() * speed
                })
                .collect();
            let mut list = PairList::default();
            list.rebuild(&pos, &vel, &domain, &policy);
            let mut restored: Option<PairList> = None;
            for round in 0..400 {
                // 10 steps of 50 ps; the slow grains set off one after the other, the fast ones
                // turn now and then.
                for (k, (x, v)) in pos.iter_mut().zip(vel.iter_mut()).enumerate() {
                    if k % 40 == 5 && round < (k * 7) % 300 {
                        continue;
                    }
                    *x += *v * 5e-10;
                    if k % 400 == 0 && rng.random::<f64>() < 0.05 {
                        *v = Vec3::new(v.y, -v.x, v.z);
                    }
                }
                list.update(&pos, &vel, &domain, &policy);
                if round == 200 {
                    // A copy that lost its cell grid, as a restored checkpoint does.
                    let mut copy = list.clone();
                    copy.grid_current = false;
                    copy.moved_in_grid.clear();
                    copy.moved_flag.clear();
                    restored = Some(copy);
                } else if let Some(copy) = restored.as_mut() {
                    copy.update(&pos, &vel, &domain, &policy);
                    assert!((&copy.candidates, &copy.pairs, &copy.half_skin_m) == (&list.candidates, &list.pairs, &list.half_skin_m), "round {round}: the restored list went its own way");
                }
                if round % 8 != 7 {
                    continue;
                }
                let (x0, big_h, h) = (&list.candidate_pos, &list.candidate_half_skin_m, &list.half_skin_m);
                let got: Vec<(u32, u32)> = list.candidates.iter().map(|p| (p.i, p.j)).collect();
                let want = brute(x0, &|i, j| 1.52e-6 + big_h[i] + big_h[j]);
                assert_eq!(got, want, "round {round}: candidates");
                for p in &list.candidates {
                    let r = PairList::separation(&pos, p, &domain);
                    assert!((r - domain.separation(&pos[p.i as usize], &pos[p.j as usize])).norm() < 1e-17, "round {round}: nearest image");
                }
                let got: Vec<(u32, u32)> = list.pairs.iter().map(|p| (p.i, p.j)).collect();
                assert_eq!(got, brute(&pos, &|i, j| 1.52e-6 + h[i] + h[j]), "round {round}: active pairs");
            }
            eprintln!("local searches {}, cell searches {}", list.local_searches, list.searches);
            assert!(list.local_searches > 2 * list.searches, "local searches {}, cell searches {}", list.local_searches, list.searches);
            assert!(restored.unwrap().local_searches > 0);
        }
    }

    /// The chunked carry-over equals a plain lookup, across many chunk boundaries.
    #[test]
    fn carry_over_matches_a_lookup_across_chunks() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let all: Vec<Pair> = (0..30_000u32).flat_map(|i| (1..4u32).map(move |d| Pair { i, j: i + d, shift: [0, 0] })).collect();
        let old: Vec<Pair> = all.iter().copied().filter(|_| rng.random::<f64>() < 0.6).collect();
        let new: Vec<Pair> = all.iter().copied().filter(|_| rng.random::<f64>() < 0.6).collect();
        let old_history: Vec<ContactHistory> =
            old.iter().map(|p| ContactHistory { twist_rad: (p.i * 4 + p.j) as f64, ..ContactHistory::ZERO }).collect();
        assert!(new.len() > 4 * CARRY_CHUNK);
        let mut out = Vec::new();
        carry_over(&old, &old_history, &new, &mut out);
        let lookup: std::collections::HashMap<(u32, u32), f64> = old.iter().map(|p| ((p.i, p.j), (p.i * 4 + p.j) as f64)).collect();
        assert_eq!(out.len(), new.len());
        let mut carried = 0;
        for (p, h) in new.iter().zip(&out) {
            match lookup.get(&(p.i, p.j)) {
                Some(&t) => {
                    assert_eq!(h.twist_rad, t);
                    carried += 1;
                }
                None => assert_eq!(*h, ContactHistory::ZERO),
            }
        }
        assert!(carried > new.len() / 2);
    }

    #[test]
    fn history_survives_rebuild() {
        let domain = Domain::square(10e-6).unwrap();
        let pos = vec![Vec3::new(1e-6, 1e-6, 1e-6), Vec3::new(2.4e-6, 1e-6, 1e-6), Vec3::new(9.9e-6, 1e-6, 1e-6)];
        let mut list = PairList::default();
        list.rebuild(&pos, &[], &domain, &SkinPolicy::fixed(1.7e-6));
        assert_eq!(list.len(), 2); // (0,1) direct and (0,2) through the periodic boundary.
        list.history[1].twist_rad = 0.25;
        let moved = vec![pos[0], pos[1] + Vec3::new(0.0, 5e-6, 0.0), pos[2]];
        list.rebuild(&moved, &[], &domain, &SkinPolicy::fixed(1.7e-6));
        assert_eq!(list.pairs.iter().map(|p| (p.i, p.j)).collect::<Vec<_>>(), vec![(0, 2)]);
        assert_eq!(list.history[0].twist_rad, 0.25);
    }
}
