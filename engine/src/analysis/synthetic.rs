//! Synthetic beds for validating and benchmarking the analysis: seeded random sequential
//! insertion of non-overlapping spheres, carved craters of known shape, placed ejecta.
//!
//! These are test fixtures, not physical targets (no contacts, no relaxation; the targets of
//! the simulations come from [`crate::scenes`]). Random sequential insertion jams near
//! φ ≈ 0.38 for spheres, so φ = 0.36 is reachable but slow at the end; the generator refuses
//! filling factors at or above 0.375.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::geometry::Lateral;
use crate::error::{EngineError, ParamError};
use crate::io::dump::{Snapshot, TYPE_TARGET};

/// A box of randomly inserted, non-overlapping grains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedSpec {
    /// Edge of the square periodic cross-section (m).
    pub side_m: f64,
    /// Height of the bed (m): centres lie in [R, H − R], the box spans z ∈ [0, H].
    pub height_m: f64,
    /// Filling factor φ = N (4/3)πR³ / (L² H).
    pub filling: f64,
    /// Grain radius R (m).
    pub grain_radius_m: f64,
    /// RNG seed (ChaCha8).
    pub seed: u64,
}

impl BedSpec {
    /// A bed of the paper's grains (R = 0.76 µm) at φ = 0.36.
    pub fn silica(side_m: f64, height_m: f64, seed: u64) -> Self {
        Self { side_m, height_m, filling: 0.36, grain_radius_m: 0.76e-6, seed }
    }

    /// Number of grains N = round(φ L² H / v_g).
    pub fn grains(&self) -> usize {
        let vg = 4.0 / 3.0 * std::f64::consts::PI * self.grain_radius_m.powi(3);
        (self.filling * self.side_m * self.side_m * self.height_m / vg).round() as usize
    }
}

/// Random sequential insertion of `spec.grains()` non-overlapping spheres (periodic in x, y;
/// centres in z ∈ [R, H − R]); ids 1..=N, type 1, at rest.
///
/// Trial centres are drawn uniformly from the sub-cells (edge ≈ R/2) not yet known to lie
/// entirely inside the exclusion ball (radius 2R) of a placed grain. A trial in a dead sub-cell
/// would be rejected anyway, so this is exact random sequential insertion, only without most of
/// the futile trials near the jamming limit.
pub fn random_bed(spec: &BedSpec) -> Result<Snapshot, EngineError> {
    let r = spec.grain_radius_m;
    if !(spec.filling > 0.0 && spec.filling < 0.375) {
        return Err(ParamError::new("filling", format!("{} is outside (0, 0.375): random insertion jams near 0.38", spec.filling)).into());
    }
    if !(r > 0.0 && spec.side_m >= 4.0 * r && spec.height_m >= 4.0 * r) {
        return Err(ParamError::new("side_m", "bed must be at least two grain diameters in every direction").into());
    }
    let (l, h) = (spec.side_m, spec.height_m);
    let n = spec.grains();
    let d2 = 4.0 * r * r;
    let lat = Lateral { lo: [0.0, 0.0], len: [l, l] };
    // Neighbour cells of at least one diameter: overlaps only occur between neighbouring cells.
    let nc = [(l / (2.0 * r)).floor().max(1.0) as usize, (l / (2.0 * r)).floor().max(1.0) as usize, (h / (2.0 * r)).floor().max(1.0) as usize];
    let cs = [l / nc[0] as f64, l / nc[1] as f64, h / nc[2] as f64];
    let mut cells: Vec<Vec<u32>> = vec![Vec::new(); nc[0] * nc[1] * nc[2]];
    // Sampling sub-cells over the allowed centre region x, y ∈ [0, L), z ∈ [R, H − R].
    let zspan = h - 2.0 * r;
    let ns = [(l / (0.5 * r)).ceil() as usize, (l / (0.5 * r)).ceil() as usize, ((zspan / (0.5 * r)).ceil() as usize).max(1)];
    let ss = [l / ns[0] as f64, l / ns[1] as f64, zspan / ns[2] as f64];
    let mut dead = vec![false; ns[0] * ns[1] * ns[2]];
    let mut alive: Vec<u32> = (0..dead.len() as u32).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    let mut s = Snapshot::empty(0, [0.0, 0.0, 0.0], [l, l, h]);
    let mut rejected = 0u64;
    while s.len() < n {
        if alive.is_empty() || rejected > 50_000_000 {
            return Err(ParamError::new("filling", format!("random insertion jammed at {} of {n} grains", s.len())).into());
        }
        let k = rng.random_range(0..alive.len());
        let sc = alive[k] as usize;
        if dead[sc] {
            alive.swap_remove(k);
            continue;
        }
        let si = [sc % ns[0], (sc / ns[0]) % ns[1], sc / (ns[0] * ns[1])];
        let p = [
            (si[0] as f64 + rng.random::<f64>()) * ss[0],
            (si[1] as f64 + rng.random::<f64>()) * ss[1],
            r + (si[2] as f64 + rng.random::<f64>()) * ss[2],
        ];
        let c = [0, 1, 2].map(|k| ((p[k] / cs[k]) as usize).min(nc[k] - 1));
        let mut free = true;
        'search: for dz in -1i64..=1 {
            let z = c[2] as i64 + dz;
            if z < 0 || z >= nc[2] as i64 {
                continue;
            }
            for dy in -1i64..=1 {
                let y = (c[1] as i64 + dy).rem_euclid(nc[1] as i64) as usize;
                for dx in -1i64..=1 {
                    let x = (c[0] as i64 + dx).rem_euclid(nc[0] as i64) as usize;
                    for &j in &cells[(z as usize * nc[1] + y) * nc[0] + x] {
                        let d = lat.separation(p, s.pos[j as usize]);
                        if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < d2 {
                            free = false;
                            break 'search;
                        }
                    }
                }
            }
        }
        if !free {
            rejected += 1;
            continue;
        }
        cells[(c[2] * nc[1] + c[1]) * nc[0] + c[0]].push(s.len() as u32);
        let id = s.len() as u64 + 1;
        s.push(id, TYPE_TARGET, p, [0.0; 3], [0.0; 3], r);
        // Kill the sub-cells whose farthest corner lies within 2R of p.
        let lo_off = [p[0], p[1], p[2] - r];
        let range = [0, 1, 2].map(|k| ((2.0 * r / ss[k]).ceil() as i64) + 1);
        let base = [0, 1, 2].map(|k| (lo_off[k] / ss[k]).floor() as i64);
        for oz in -range[2]..=range[2] {
            let iz = base[2] + oz;
            if iz < 0 || iz >= ns[2] as i64 {
                continue;
            }
            let fz = far(lo_off[2], iz as f64 * ss[2], ss[2]);
            if fz >= d2 {
                continue;
            }
            for oy in -range[1]..=range[1] {
                let fy = far(lo_off[1], (base[1] + oy) as f64 * ss[1], ss[1]);
                if fz + fy >= d2 {
                    continue;
                }
                let iy = (base[1] + oy).rem_euclid(ns[1] as i64) as usize;
                for ox in -range[0]..=range[0] {
                    let fx = far(lo_off[0], (base[0] + ox) as f64 * ss[0], ss[0]);
                    if fz + fy + fx < d2 {
                        let ix = (base[0] + ox).rem_euclid(ns[0] as i64) as usize;
                        dead[(iz as usize * ns[1] + iy) * ns[0] + ix] = true;
                    }
                }
            }
        }
    }
    Ok(s)
}

/// Squared distance from `c` to the farther end of the interval [lo, lo + w].
fn far(c: f64, lo: f64, w: f64) -> f64 {
    let d = (c - lo).abs().max((lo + w - c).abs());
    d * d
}

/// Removes the target grains whose centres lie inside the ellipsoid of lateral semi-axis
/// `a_m` and vertical semi-axis `c_m` centred at `centre` (minimum image in x, y). Centred at
/// the surface, this carves a half-ellipsoidal crater of volume (2/3)π a² c (a hemisphere when
/// a = c). Returns the carved snapshot and the removed grains' indices in `s`.
pub fn carve_ellipsoid(s: &Snapshot, centre: [f64; 3], a_m: f64, c_m: f64) -> (Snapshot, Vec<usize>) {
    let lat = Lateral { lo: [s.box_lo[0], s.box_lo[1]], len: [s.box_len()[0], s.box_len()[1]] };
    let inside = |i: usize| {
        let d = lat.separation(s.pos[i], centre);
        s.kind[i] == TYPE_TARGET && (d[0] * d[0] + d[1] * d[1]) / (a_m * a_m) + d[2] * d[2] / (c_m * c_m) < 1.0
    };
    let removed: Vec<usize> = (0..s.len()).filter(|&i| inside(i)).collect();
    (s.filtered(|i| !inside(i)), removed)
}

/// Removes every grain whose centre lies above `z_m`: a flat cut through the packing. A cut
/// surface has the statistics of a carved crater wall (unlike the insertion box's top wall,
/// against which centres pile up), so the probe reaches equally far into both.
pub fn cut_above(s: &Snapshot, z_m: f64) -> Snapshot {
    s.filtered(|i| s.pos[i][2] <= z_m)
}
