//! The simulation box: periodic in x and y, free in z ([P §2.1]: "at the sides we employ periodic
//! boundary conditions"; top and bottom are free).

use serde::{Deserialize, Serialize};

use crate::contact::Vec3;
use crate::error::ParamError;

/// Periodic lateral box [0, Lx) × [0, Ly); z is unbounded.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Domain {
    /// Period in x (m).
    pub period_x_m: f64,
    /// Period in y (m).
    pub period_y_m: f64,
}

impl Domain {
    /// A square box of side `side_m`.
    pub fn square(side_m: f64) -> Result<Self, ParamError> {
        crate::material::positive("side_m", side_m)?;
        Ok(Self { period_x_m: side_m, period_y_m: side_m })
    }

    /// Wraps x and y into [0, L).
    #[inline]
    pub fn wrap(&self, p: &mut Vec3) {
        p.x = wrap_coordinate(p.x, self.period_x_m);
        p.y = wrap_coordinate(p.y, self.period_y_m);
    }

    /// Wraps x and y into [0, L) exactly as [`Self::wrap`], and returns the image (k_x, k_y) the
    /// point came from: p_before ≈ p_after + (k_x L_x, k_y L_y, 0). A simulation wraps its
    /// positions often enough ([`crate::neighbor::wrap`]) that |k| ≤ 1 between wraps; the image
    /// saturates at ±127 (only the first wrap of a far-flung input may reach it, and there is no
    /// list yet to follow it then).
    #[inline]
    pub fn wrap_image(&self, p: &mut Vec3) -> [i8; 2] {
        let before = *p;
        self.wrap(p);
        let image = |moved: f64, period: f64| (moved / period).round() as i8;
        [image(before.x - p.x, self.period_x_m), image(before.y - p.y, self.period_y_m)]
    }

    /// Minimum-image separation a − b in x and y.
    #[inline]
    pub fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = a - b;
        d.x -= self.period_x_m * (d.x / self.period_x_m).round();
        d.y -= self.period_y_m * (d.y / self.period_y_m).round();
        d
    }
}

/// x mod L in [0, L), robust to values several periods away.
#[inline]
pub fn wrap_coordinate(x: f64, period: f64) -> f64 {
    let w = x - period * (x / period).floor();
    // floor can round up to exactly `period` for tiny negative x.
    if w >= period { w - period } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_and_minimum_image() {
        let d = Domain::square(10.0).unwrap();
        let mut p = Vec3::new(-0.5, 23.0, 7.0);
        d.wrap(&mut p);
        assert_eq!(p, Vec3::new(9.5, 3.0, 7.0));
        let s = d.separation(&Vec3::new(0.5, 9.5, 0.0), &Vec3::new(9.5, 0.5, 1.0));
        assert_eq!(s, Vec3::new(1.0, -1.0, -1.0));
        assert!(wrap_coordinate(-1e-18, 10.0) < 10.0);
        let mut q = Vec3::new(-0.5, 23.0, 7.0);
        assert_eq!(d.wrap_image(&mut q), [-1, 2]);
        assert_eq!(q, p);
        assert_eq!(d.wrap_image(&mut q), [0, 0]);
        assert_eq!(q, p, "a point inside the box is left exactly as it is");
        assert!(Domain::square(-1.0).is_err());
    }
}
