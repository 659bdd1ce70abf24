//! Probe-accessible exterior on a voxel grid: the native route (b) of physics.md §9 ("Crater
//! volume V"), standing in for OVITO's alpha-shape ConstructSurfaceMesh [P §3.2] with a probe
//! sphere of radius r_probe = 3 µm.
//!
//! 1. A voxel is *probe-allowed* when its centre lies at a distance ≥ r_probe from every grain
//!    centre (each grain forbids a ball of radius r_probe, rasterised row span by row span).
//! 2. Flood fill (6-connected, periodic in x and y) from the top layer, which lies in the vacuum
//!    above the target, gives the set P of reachable probe centres.
//! 3. The exterior E is P dilated by r_probe: a voxel belongs to E when its centre is within
//!    r_probe of the centre of a P voxel. This uses an exact separable distance transform
//!    ([`super::edt`]): first a capped integer distance along z, then per layer the parabola
//!    envelope along x and y (periodic).
//! 4. Solid = not E. Porous material is solid; only cavities the probe can enter are exterior.
//!
//! The grid tiles the periodic cross-section exactly (h_x = L_x / n_x ≈ h), so both snapshots of
//! an analysis share the same voxels and their solid volumes can be subtracted voxel by voxel.

use rayon::prelude::*;

use super::edt;

const FORBIDDEN: u8 = 1;
const PROBE: u8 = 2;
const EXTERIOR: u8 = 4;

/// Geometry of a voxel grid: periodic in x and y, open in z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GridSpec {
    /// Voxels along x, y, z.
    pub n: [usize; 3],
    /// Lower corner (m): box lower bounds in x and y, grid bottom in z.
    pub origin: [f64; 3],
    /// Voxel edges (m); h_x = L_x / n_x, h_y = L_y / n_y, h_z = the requested voxel size.
    pub h: [f64; 3],
}

impl GridSpec {
    /// A grid of nominal voxel size `voxel_m` over the periodic cross-section starting at
    /// `lo_xy` with edges `len_xy`, spanning `z_lo..z_hi` (rounded up to whole voxels).
    pub fn new(lo_xy: [f64; 2], len_xy: [f64; 2], z_lo: f64, z_hi: f64, voxel_m: f64) -> Self {
        let nx = ((len_xy[0] / voxel_m).round() as usize).max(1);
        let ny = ((len_xy[1] / voxel_m).round() as usize).max(1);
        let nz = (((z_hi - z_lo) / voxel_m).ceil() as usize).max(1);
        Self { n: [nx, ny, nz], origin: [lo_xy[0], lo_xy[1], z_lo], h: [len_xy[0] / nx as f64, len_xy[1] / ny as f64, voxel_m] }
    }

    /// Number of voxels in one z layer.
    pub fn layer_len(&self) -> usize {
        self.n[0] * self.n[1]
    }

    /// Volume of one voxel (m³).
    pub fn voxel_volume_m3(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    /// Height of the centre of layer `iz` (m).
    pub fn layer_centre_z(&self, iz: usize) -> f64 {
        self.origin[2] + (iz as f64 + 0.5) * self.h[2]
    }

    /// Voxel indices (x, y wrapped periodically) of the point `p`; `None` when outside in z.
    pub fn voxel_of(&self, p: [f64; 3]) -> Option<[usize; 3]> {
        let iz = ((p[2] - self.origin[2]) / self.h[2]).floor();
        if !(iz >= 0.0 && iz < self.n[2] as f64) {
            return None;
        }
        let wrap = |k: usize| {
            let i = ((p[k] - self.origin[k]) / self.h[k]).floor() as i64;
            i.rem_euclid(self.n[k] as i64) as usize
        };
        Some([wrap(0), wrap(1), iz as usize])
    }
}

/// The probe-accessible exterior of one set of grain centres.
pub struct Exterior {
    /// The grid.
    pub spec: GridSpec,
    state: Vec<u8>,
}

impl Exterior {
    /// Computes the exterior of the grains at `centres` (x, y in any periodic image) for a probe
    /// of radius `probe_radius_m`. The top layer of `spec` must lie at least r_probe above every
    /// centre, so that the flood fill starts in the vacuum.
    pub fn compute(spec: GridSpec, centres: &[[f64; 3]], probe_radius_m: f64) -> Self {
        let mut state = vec![0u8; spec.layer_len() * spec.n[2]];
        rasterise_forbidden(&spec, centres, probe_radius_m, &mut state);
        flood_fill_from_top(&spec, &mut state);
        dilate(&spec, probe_radius_m, &mut state);
        Self { spec, state }
    }

    /// True when voxel (ix, iy, iz) belongs to the exterior E.
    pub fn is_exterior(&self, ix: usize, iy: usize, iz: usize) -> bool {
        self.state[(iz * self.spec.n[1] + iy) * self.spec.n[0] + ix] & EXTERIOR != 0
    }

    /// True when voxel (ix, iy, iz) is a reachable probe centre (the set P).
    pub fn is_probe(&self, ix: usize, iy: usize, iz: usize) -> bool {
        self.state[(iz * self.spec.n[1] + iy) * self.spec.n[0] + ix] & PROBE != 0
    }

    /// Number of solid (non-exterior) voxels in each z layer.
    pub fn solid_per_layer(&self) -> Vec<usize> {
        self.state.par_chunks(self.spec.layer_len()).map(|l| l.iter().filter(|&&s| s & EXTERIOR == 0).count()).collect()
    }

    /// For each (ix, iy) column, the height (m) of the top face of its highest solid voxel, or
    /// `None` when the column holds no solid voxel in the grid.
    pub fn column_tops(&self) -> Vec<Option<f64>> {
        let nl = self.spec.layer_len();
        let mut tops: Vec<Option<f64>> = vec![None; nl];
        let mut open = nl;
        for iz in (0..self.spec.n[2]).rev() {
            let layer = &self.state[iz * nl..(iz + 1) * nl];
            let top = self.spec.origin[2] + (iz + 1) as f64 * self.spec.h[2];
            for (t, &s) in tops.iter_mut().zip(layer) {
                if t.is_none() && s & EXTERIOR == 0 {
                    *t = Some(top);
                    open -= 1;
                }
            }
            if open == 0 {
                break;
            }
        }
        tops
    }

    /// True when the voxel containing `p`, or one of its 26 neighbours, is exterior: the grain
    /// centre at `p` lies on the boundary of E within the voxel resolution (a "surface grain" of
    /// physics.md §9, "Depth d").
    pub fn touches_exterior(&self, p: [f64; 3]) -> bool {
        let Some([ix, iy, iz]) = self.spec.voxel_of(p) else { return false };
        let [nx, ny, nz] = self.spec.n;
        for dz in -1i64..=1 {
            let z = iz as i64 + dz;
            if z < 0 || z >= nz as i64 {
                continue;
            }
            for dy in -1i64..=1 {
                let y = (iy as i64 + dy).rem_euclid(ny as i64) as usize;
                for dx in -1i64..=1 {
                    let x = (ix as i64 + dx).rem_euclid(nx as i64) as usize;
                    if self.is_exterior(x, y, z as usize) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// Marks every voxel whose centre is within r_probe of a grain centre. Layers are processed in
/// parallel chunks; each chunk rasterises the grains whose ball overlaps it.
fn rasterise_forbidden(spec: &GridSpec, centres: &[[f64; 3]], r: f64, state: &mut [u8]) {
    const CHUNK_LAYERS: usize = 8;
    let [_, _, nz] = spec.n;
    let nl = spec.layer_len();
    let nchunks = nz.div_ceil(CHUNK_LAYERS);
    // Layer range [lo, hi] of each grain's ball; grains entirely outside the grid are dropped.
    let mut per_chunk: Vec<Vec<u32>> = vec![Vec::new(); nchunks];
    for (g, c) in centres.iter().enumerate() {
        let zr = c[2] - spec.origin[2];
        let lo = ((zr - r) / spec.h[2] - 0.5).ceil().max(0.0);
        let hi = ((zr + r) / spec.h[2] - 0.5).floor().min(nz as f64 - 1.0);
        if hi < lo {
            continue;
        }
        for list in &mut per_chunk[lo as usize / CHUNK_LAYERS..=hi as usize / CHUNK_LAYERS] {
            list.push(g as u32);
        }
    }
    state.par_chunks_mut(CHUNK_LAYERS * nl).enumerate().for_each(|(ch, block)| {
        let iz0 = ch * CHUNK_LAYERS;
        let iz1 = iz0 + block.len() / nl; // exclusive
        for &g in &per_chunk[ch] {
            rasterise_ball(spec, centres[g as usize], r, iz0, iz1, block);
        }
    });
}

/// Rasterises one forbidden ball into the layers `iz0..iz1` held by `block`.
fn rasterise_ball(spec: &GridSpec, c: [f64; 3], r: f64, iz0: usize, iz1: usize, block: &mut [u8]) {
    let [nx, ny, _] = spec.n;
    let [hx, hy, hz] = spec.h;
    let (cx, cy, cz) = (c[0] - spec.origin[0], c[1] - spec.origin[1], c[2] - spec.origin[2]);
    let r2 = r * r;
    let z_lo = (((cz - r) / hz - 0.5).ceil() as i64).max(iz0 as i64);
    let z_hi = (((cz + r) / hz - 0.5).floor() as i64).min(iz1 as i64 - 1);
    for iz in z_lo..=z_hi {
        let dz = (iz as f64 + 0.5) * hz - cz;
        let rem_z = r2 - dz * dz;
        if rem_z < 0.0 {
            continue;
        }
        let wy = rem_z.sqrt();
        let y_lo = ((cy - wy) / hy - 0.5).ceil() as i64;
        let y_hi = ((cy + wy) / hy - 0.5).floor() as i64;
        let layer = (iz as usize - iz0) * nx * ny;
        // A ball wider than the box covers a row more than once; clamp the range to one period.
        let y_hi = y_hi.min(y_lo + ny as i64 - 1);
        for iy in y_lo..=y_hi {
            let dy = (iy as f64 + 0.5) * hy - cy;
            let rem = rem_z - dy * dy;
            if rem < 0.0 {
                continue;
            }
            let wx = rem.sqrt();
            let x_lo = ((cx - wx) / hx - 0.5).ceil() as i64;
            let x_hi = ((cx + wx) / hx - 0.5).floor() as i64;
            if x_hi < x_lo {
                continue;
            }
            let row = &mut block[layer + iy.rem_euclid(ny as i64) as usize * nx..][..nx];
            if x_hi - x_lo + 1 >= nx as i64 {
                row.fill(FORBIDDEN);
                continue;
            }
            let a = x_lo.rem_euclid(nx as i64) as usize;
            let b = x_hi.rem_euclid(nx as i64) as usize;
            if a <= b {
                row[a..=b].fill(FORBIDDEN);
            } else {
                row[a..].fill(FORBIDDEN);
                row[..=b].fill(FORBIDDEN);
            }
        }
    }
}

/// Marks as PROBE every allowed voxel 6-connected (periodic in x, y) to the top layer.
fn flood_fill_from_top(spec: &GridSpec, state: &mut [u8]) {
    let [nx, ny, nz] = spec.n;
    let nl = nx * ny;
    let mut stack: Vec<u32> = Vec::with_capacity(nl * 4);
    let top = (nz - 1) * nl;
    for (i, s) in state.iter_mut().enumerate().skip(top) {
        if *s == 0 {
            *s = PROBE;
            stack.push(i as u32);
        }
    }
    while let Some(i) = stack.pop() {
        let i = i as usize;
        let ix = i % nx;
        let iy = (i / nx) % ny;
        let iz = i / nl;
        let row = i - ix;
        let layer = i - ix - iy * nx;
        let xm = if ix == 0 { row + nx - 1 } else { i - 1 };
        let xp = if ix + 1 == nx { row } else { i + 1 };
        let ym = if iy == 0 { i + nl - nx } else { i - nx };
        let yp = if iy + 1 == ny { layer + ix } else { i + nx };
        let mut visit = |j: usize| {
            if state[j] == 0 {
                state[j] = PROBE;
                stack.push(j as u32);
            }
        };
        visit(xm);
        visit(xp);
        visit(ym);
        visit(yp);
        if iz > 0 {
            visit(i - nl);
        }
        if iz + 1 < nz {
            visit(i + nl);
        }
    }
}

/// E = P dilated by r: capped distance to P along z, then an exact 2D transform per layer.
fn dilate(spec: &GridSpec, r: f64, state: &mut [u8]) {
    let [nx, ny, nz] = spec.n;
    let nl = nx * ny;
    // Integer distance (voxels) to the nearest P voxel in the same column, capped: only
    // distances with d·h_z ≤ r can reach the exterior.
    let kmax = (r / spec.h[2]).floor().min(254.0) as u8;
    let cap = kmax.saturating_add(1);
    let mut dz = vec![cap; nl * nz];
    for iz in 0..nz {
        let (prev, cur) = dz.split_at_mut(iz * nl);
        let cur = &mut cur[..nl];
        let st = &state[iz * nl..(iz + 1) * nl];
        if iz == 0 {
            for (d, &s) in cur.iter_mut().zip(st) {
                *d = if s & PROBE != 0 { 0 } else { cap };
            }
        } else {
            let below = &prev[(iz - 1) * nl..];
            for ((d, &s), &b) in cur.iter_mut().zip(st).zip(below) {
                *d = if s & PROBE != 0 { 0 } else { b.saturating_add(1).min(cap) };
            }
        }
    }
    for iz in (0..nz.saturating_sub(1)).rev() {
        let (cur, next) = dz.split_at_mut((iz + 1) * nl);
        let cur = &mut cur[iz * nl..];
        for (d, &a) in cur.iter_mut().zip(&next[..nl]) {
            *d = (*d).min(a.saturating_add(1).min(cap));
        }
    }
    let hz = spec.h[2];
    let r2 = r * r * (1.0 + 1e-12);
    let pad = [0, 1].map(|k| ((r / spec.h[k]).ceil() as usize + 1).min(spec.n[k]));
    state.par_chunks_mut(nl).zip(dz.par_chunks(nl)).for_each_init(
        || (vec![0.0f64; nl], vec![0.0f64; ny], edt::Scratch::default()),
        |(f, col, scratch), (st, d)| {
            if d.iter().all(|&k| k > kmax) {
                return; // no P voxel within r of this layer: no exterior here
            }
            if d.iter().all(|&k| k == 0) {
                st.iter_mut().for_each(|s| *s |= EXTERIOR);
                return;
            }
            for (fi, &k) in f.iter_mut().zip(d) {
                *fi = if k <= kmax { (k as f64 * hz).powi(2) } else { f64::INFINITY };
            }
            for row in f.chunks_mut(nx) {
                if row.iter().any(|v| v.is_finite()) {
                    edt::transform_periodic(row, spec.h[0], pad[0], scratch);
                }
            }
            for ix in 0..nx {
                let mut any = false;
                for iy in 0..ny {
                    col[iy] = f[iy * nx + ix];
                    any |= col[iy] <= r2;
                }
                if !any && col.iter().all(|v| !v.is_finite()) {
                    continue;
                }
                edt::transform_periodic(col, spec.h[1], pad[1], scratch);
                for iy in 0..ny {
                    if col[iy] <= r2 {
                        st[iy * nx + ix] |= EXTERIOR;
                    }
                }
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Brute-force exterior: allowed voxels by direct distance, the same flood fill, then
    /// dilation by checking every P voxel (periodic minimum image in x, y).
    fn brute(spec: &GridSpec, centres: &[[f64; 3]], r: f64) -> Vec<bool> {
        let [nx, ny, nz] = spec.n;
        let centre = |ix: usize, iy: usize, iz: usize| {
            [0, 1, 2].map(|k| spec.origin[k] + ([ix, iy, iz][k] as f64 + 0.5) * spec.h[k])
        };
        let len = [nx as f64 * spec.h[0], ny as f64 * spec.h[1]];
        let d2 = |a: [f64; 3], b: [f64; 3]| {
            let mut s = 0.0;
            for k in 0..3 {
                let mut d = a[k] - b[k];
                if k < 2 {
                    d -= (d / len[k]).round() * len[k];
                }
                s += d * d;
            }
            s
        };
        let mut state = vec![0u8; nx * ny * nz];
        for iz in 0..nz {
            for iy in 0..ny {
                for ix in 0..nx {
                    let c = centre(ix, iy, iz);
                    if centres.iter().any(|&g| d2(c, g) < r * r) {
                        state[(iz * ny + iy) * nx + ix] = FORBIDDEN;
                    }
                }
            }
        }
        flood_fill_from_top(spec, &mut state);
        let probes: Vec<[f64; 3]> = (0..nx * ny * nz)
            .filter(|&i| state[i] & PROBE != 0)
            .map(|i| centre(i % nx, (i / nx) % ny, i / (nx * ny)))
            .collect();
        (0..nx * ny * nz)
            .map(|i| {
                let c = centre(i % nx, (i / nx) % ny, i / (nx * ny));
                probes.iter().any(|&p| d2(c, p) <= r * r * (1.0 + 1e-12))
            })
            .collect()
    }

    #[test]
    fn exterior_matches_brute_force_with_periodic_wrap() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for trial in 0..4 {
            let (l, h) = (4.0e-6, 0.25e-6);
            let r = 0.9e-6 + 0.2e-6 * trial as f64;
            // Grains in the lower part, some straddling the periodic boundary.
            let centres: Vec<[f64; 3]> = (0..40)
                .map(|_| [rng.random::<f64>() * l - 0.5e-6, rng.random::<f64>() * l, 0.5e-6 + rng.random::<f64>() * 2.0e-6])
                .collect();
            let spec = GridSpec::new([0.0, 0.0], [l, l * 0.9], 0.0, 2.5e-6 + r + 2.0 * h, h);
            let ext = Exterior::compute(spec, &centres, r);
            let want = brute(&spec, &centres, r);
            let [nx, ny, nz] = spec.n;
            let mut mismatches = 0;
            for iz in 0..nz {
                for iy in 0..ny {
                    for ix in 0..nx {
                        mismatches += (ext.is_exterior(ix, iy, iz) != want[(iz * ny + iy) * nx + ix]) as usize;
                    }
                }
            }
            // Boundary voxels exactly at distance r may differ by rounding only.
            assert_eq!(mismatches, 0, "trial {trial}: {mismatches} voxels differ from brute force");
        }
    }

    #[test]
    fn column_tops_of_a_flat_slab() {
        // A dense square lattice of centres at z = 1 µm: the probe cannot pass between grains
        // 0.5 µm apart, so the exterior boundary is 1 µm ± the dips between the probe balls.
        let mut centres = Vec::new();
        for i in 0..8 {
            for j in 0..8 {
                centres.push([i as f64 * 0.5e-6, j as f64 * 0.5e-6, 1.0e-6]);
            }
        }
        let spec = GridSpec::new([0.0, 0.0], [4e-6, 4e-6], 0.0, 5e-6, 0.1e-6);
        let ext = Exterior::compute(spec, &centres, 1e-6);
        let tops = ext.column_tops();
        // Sagitta of a 1 µm probe resting on points 0.5·√2 µm apart diagonally: 1 − √(1 − 0.125).
        let dip = 1e-6 * (1.0 - (1.0f64 - 0.125).sqrt());
        for t in tops {
            let t = t.expect("every column has solid");
            assert!(t >= 1.0e-6 - dip - 0.1e-6 && t <= 1.0e-6 + 0.1e-6, "top {t}");
        }
    }
}
