//! Periodic-in-x,y geometry of the target box (physics.md §4: periodic in x and y, free in z).

/// The periodic cross-section: lower bounds and edge lengths in x and y (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lateral {
    /// Lower box bounds in x and y (m).
    pub lo: [f64; 2],
    /// Box edges in x and y (m).
    pub len: [f64; 2],
}

impl Lateral {
    /// Fractional lateral coordinates of `p`, wrapped into [0, 1).
    pub fn fractions(&self, p: [f64; 3]) -> [f64; 2] {
        [0, 1].map(|k| {
            let f = ((p[k] - self.lo[k]) / self.len[k]).rem_euclid(1.0);
            // rem_euclid can round up to exactly 1.0 for tiny negative inputs.
            if f >= 1.0 { 0.0 } else { f }
        })
    }

    /// `p` with x and y wrapped into the box.
    pub fn wrap(&self, p: [f64; 3]) -> [f64; 3] {
        let f = self.fractions(p);
        [self.lo[0] + f[0] * self.len[0], self.lo[1] + f[1] * self.len[1], p[2]]
    }

    /// Minimum-image lateral separation `a − b` in x and y.
    pub fn min_image(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 2] {
        [0, 1].map(|k| {
            let d = a[k] - b[k];
            d - (d / self.len[k]).round() * self.len[k]
        })
    }

    /// Minimum-image 3D separation `a − b` (z not periodic).
    pub fn separation(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        let [dx, dy] = self.min_image(a, b);
        [dx, dy, a[2] - b[2]]
    }

    /// Squared lateral distance of `p` from the vertical axis through `axis` (minimum image).
    pub fn axis_dist2(&self, p: [f64; 3], axis: [f64; 2]) -> f64 {
        let [dx, dy] = self.min_image(p, [axis[0], axis[1], 0.0]);
        dx * dx + dy * dy
    }
}
