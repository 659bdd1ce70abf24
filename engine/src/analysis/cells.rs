//! Cell list for contact queries (d ≤ r_i + r_j), periodic in x and y, unbounded in z. Cells are
//! hashed rather than stored densely because ejecta may fly millimetres above the target.

use std::collections::HashMap;

use super::geometry::Lateral;

/// Points binned into cubic-ish cells of at least the query range.
pub struct CellList {
    lat: Lateral,
    ncell: [i64; 2],
    size: [f64; 3],
    cells: HashMap<[i64; 3], Vec<u32>>,
}

impl CellList {
    /// Bins `points` into cells no smaller than `range_m` (the largest distance queried).
    pub fn new(lat: Lateral, points: &[[f64; 3]], range_m: f64) -> Self {
        let ncell = [0, 1].map(|k| ((lat.len[k] / range_m).floor() as i64).max(1));
        let size = [lat.len[0] / ncell[0] as f64, lat.len[1] / ncell[1] as f64, range_m];
        let mut list = Self { lat, ncell, size, cells: HashMap::with_capacity(points.len()) };
        for (i, &p) in points.iter().enumerate() {
            let key = list.key(p);
            list.cells.entry(key).or_default().push(i as u32);
        }
        list
    }

    fn key(&self, p: [f64; 3]) -> [i64; 3] {
        let f = self.lat.fractions(p);
        [
            ((f[0] * self.ncell[0] as f64) as i64).min(self.ncell[0] - 1),
            ((f[1] * self.ncell[1] as f64) as i64).min(self.ncell[1] - 1),
            (p[2] / self.size[2]).floor() as i64,
        ]
    }

    /// Calls `f(j)` once for every binned point j in the 27 cells around `p` (periodic images
    /// deduplicated when the box holds fewer than three cells across). The caller tests distances.
    pub fn for_each_near(&self, p: [f64; 3], mut f: impl FnMut(usize)) {
        let k = self.key(p);
        let wrapped = |axis: usize| -> ([i64; 3], usize) {
            let n = self.ncell[axis];
            let mut out = [0i64; 3];
            let mut len = 0;
            for d in -1..=1 {
                let c = (k[axis] + d).rem_euclid(n);
                if !out[..len].contains(&c) {
                    out[len] = c;
                    len += 1;
                }
            }
            (out, len)
        };
        let (xs, nx) = wrapped(0);
        let (ys, ny) = wrapped(1);
        for cz in k[2] - 1..=k[2] + 1 {
            for &cy in &ys[..ny] {
                for &cx in &xs[..nx] {
                    if let Some(v) = self.cells.get(&[cx, cy, cz]) {
                        v.iter().for_each(|&j| f(j as usize));
                    }
                }
            }
        }
    }
}
