//! Uniform cell grid, periodic in x and y, clamped in z.

use crate::contact::Vec3;
use crate::domain::Domain;

/// Grains binned into cubic-ish cells of side ≥ the list cutoff (counting sort).
///
/// z is free: the grid spans [z_min, z_min + nz·h) with nz capped so the grid never exceeds a few
/// cells per grain; grains outside (far ejecta) are clamped into the top or bottom layer. Clamping
/// is monotone, so two grains within one cell side are still in the same or adjacent layers and
/// no pair is missed; the outer layers simply hold more grains.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    /// Cells along x, y, z.
    pub dims: [usize; 3],
    /// Cell side lengths (m).
    pub side_m: [f64; 3],
    /// Lower z edge of the grid (m).
    pub z_min_m: f64,
    /// CSR offsets: grains of cell c are `grains[start[c]..start[c + 1]]`.
    pub start: Vec<u32>,
    /// Grain indices sorted by cell (ascending index within a cell).
    pub grains: Vec<u32>,
    /// Cell of each grain.
    pub cell_of: Vec<u32>,
}

impl CellGrid {
    /// Bins `pos` with cells of side ≥ `min_side_m`, each grain by its position wrapped into the
    /// box in x and y (positions may lie outside it: [`super::wrap`]).
    pub fn build(&mut self, pos: &[Vec3], domain: &Domain, min_side_m: f64) {
        let nx = ((domain.period_x_m / min_side_m).floor() as usize).max(1);
        let ny = ((domain.period_y_m / min_side_m).floor() as usize).max(1);
        let (mut z_lo, mut z_hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for p in pos {
            z_lo = z_lo.min(p.z);
            z_hi = z_hi.max(p.z);
        }
        if pos.is_empty() {
            (z_lo, z_hi) = (0.0, 0.0);
        }
        let layers_needed = ((z_hi - z_lo) / min_side_m).floor() as usize + 1;
        // At most ~4 cells per grain overall: far ejecta are clamped instead of growing the grid.
        let cap = (4 * pos.len() / (nx * ny)).max(3);
        let nz = layers_needed.min(cap).max(1);
        self.dims = [nx, ny, nz];
        self.side_m = [domain.period_x_m / nx as f64, domain.period_y_m / ny as f64, min_side_m];
        self.z_min_m = z_lo;
        let n_cells = nx * ny * nz;

        let mut cell_of = std::mem::take(&mut self.cell_of);
        cell_of.clear();
        cell_of.extend(pos.iter().map(|p| {
            let mut w = *p;
            domain.wrap(&mut w);
            self.cell_index(&w) as u32
        }));
        self.cell_of = cell_of;
        self.start.clear();
        self.start.resize(n_cells + 1, 0);
        for &c in &self.cell_of {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..n_cells {
            self.start[c + 1] += self.start[c];
        }
        self.grains.clear();
        self.grains.resize(pos.len(), 0);
        let mut fill: Vec<u32> = self.start[..n_cells].to_vec();
        for (g, &c) in self.cell_of.iter().enumerate() {
            self.grains[fill[c as usize] as usize] = g as u32;
            fill[c as usize] += 1;
        }
    }

    /// The grains of cell `c`.
    #[inline]
    pub fn members(&self, c: usize) -> &[u32] {
        &self.grains[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Cell coordinates of a position (x, y wrapped; z clamped).
    #[inline]
    pub fn coords(&self, p: &Vec3) -> [usize; 3] {
        let cx = ((p.x / self.side_m[0]) as usize).min(self.dims[0] - 1);
        let cy = ((p.y / self.side_m[1]) as usize).min(self.dims[1] - 1);
        let z = ((p.z - self.z_min_m) / self.side_m[2]).floor();
        let cz = if z <= 0.0 { 0 } else { (z as usize).min(self.dims[2] - 1) };
        [cx, cy, cz]
    }

    /// Linear cell index.
    #[inline]
    pub fn cell_index(&self, p: &Vec3) -> usize {
        let [cx, cy, cz] = self.coords(p);
        self.linear(cx, cy, cz)
    }

    /// Calls `visit(cell, image)` for every cell within `reach_m` of `p` (wrapped into the box)
    /// along each axis, with the periodic image (−1, 0, +1 in x and y) the cell was reached
    /// through. `reach_m` must span at most ⌊(cells − 1)/2⌋ cells in x and y, so that no cell is
    /// visited twice.
    pub fn visit_cells_near(&self, p: &Vec3, reach_m: f64, mut visit: impl FnMut(usize, [i8; 2])) {
        let [nx, ny, nz] = self.dims;
        let k = |side: f64| (reach_m / side).ceil() as i64;
        let (kx, ky, kz) = (k(self.side_m[0]), k(self.side_m[1]), k(self.side_m[2]));
        let [cx, cy, cz] = self.coords(p);
        let (z_lo, z_hi) = ((cz as i64 - kz).max(0) as usize, (cz as i64 + kz).min(nz as i64 - 1) as usize);
        for z in z_lo..=z_hi {
            for dy in -ky..=ky {
                let (y, sy) = wrap_cell(cy as i64 + dy, ny);
                for dx in -kx..=kx {
                    let (x, sx) = wrap_cell(cx as i64 + dx, nx);
                    visit(self.linear(x, y, z), [sx, sy]);
                }
            }
        }
    }

    #[inline]
    fn linear(&self, cx: usize, cy: usize, cz: usize) -> usize {
        (cz * self.dims[1] + cy) * self.dims[0] + cx
    }
}

/// Periodic cell index and the image crossed: −1 below 0, +1 at n, 0 inside.
#[inline]
pub(super) fn wrap_cell(c: i64, n: usize) -> (usize, i8) {
    if c < 0 {
        ((c + n as i64) as usize, -1)
    } else if c >= n as i64 {
        ((c - n as i64) as usize, 1)
    } else {
        (c as usize, 0)
    }
}
