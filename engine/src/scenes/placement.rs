//! Random sticky insertion: the grain placement of target algorithm S (physics.md §8).
//!
//! Repeat until N grains are placed: draw a uniform random point p in the box; find the nearest
//! placed grain c; put the new grain on the line c → p touching c at the equilibrium overlap
//! δ_eq. With probability `p_double`, put it instead touching both c and the grain c₂ nearest to
//! that position (at the point of their common contact circle nearest p). A placement that
//! overlaps any other grain by more than δ_eq, or leaves the slab, is redrawn.
//!
//! Every insertion adds one contact (two for a double contact), so the mean coordination is
//! ⟨C⟩ ≈ 2(1 + n_double/N) plus rare accidental contacts: `p_double` tunes ⟨C⟩ (physics.md §8:
//! p₂ ≈ 0.295 gives the paper's 2.75 in the interior). The filling factor is exact by
//! construction: N = φ L² H / v_g.
//!
//! The placement is periodic in z too (period H): the bed is a piece of homogeneous material, so
//! its density profile is flat up to the two faces. [`super::target`] then opens the z faces.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::contact::Vec3;
use crate::domain::Domain;
use crate::error::ParamError;

/// Parameters of the placement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Number of grains.
    pub grains: usize,
    /// The periodic box.
    pub domain: Domain,
    /// Period H in z (m): centres in z ∈ [0, H).
    pub height_m: f64,
    /// Grain radius R (m).
    pub grain_radius_m: f64,
    /// Bond length 2R − δ_eq (m): centre distance of a placed contact.
    pub bond_m: f64,
    /// Probability of a double-contact insertion.
    pub p_double: f64,
    /// RNG seed.
    pub seed: u64,
}

/// Incremental uniform grid over the slab for nearest-grain queries (periodic in x and y).
struct Grid {
    n: [usize; 3],
    h: [f64; 3],
    cells: Vec<Vec<u32>>,
}

impl Grid {
    fn new(domain: &Domain, height_m: f64, min_side_m: f64) -> Self {
        let n = [
            ((domain.period_x_m / min_side_m).floor() as usize).max(1),
            ((domain.period_y_m / min_side_m).floor() as usize).max(1),
            ((height_m / min_side_m).floor() as usize).max(1),
        ];
        let h = [domain.period_x_m / n[0] as f64, domain.period_y_m / n[1] as f64, height_m / n[2] as f64];
        Self { n, h, cells: vec![Vec::new(); n[0] * n[1] * n[2]] }
    }

    fn coords(&self, p: &Vec3) -> [i64; 3] {
        [
            ((p.x / self.h[0]) as i64).clamp(0, self.n[0] as i64 - 1),
            ((p.y / self.h[1]) as i64).clamp(0, self.n[1] as i64 - 1),
            ((p.z / self.h[2]) as i64).clamp(0, self.n[2] as i64 - 1),
        ]
    }

    fn index(&self, c: [i64; 3]) -> Option<usize> {
        let x = c[0].rem_euclid(self.n[0] as i64) as usize;
        let y = c[1].rem_euclid(self.n[1] as i64) as usize;
        let z = c[2].rem_euclid(self.n[2] as i64) as usize;
        Some((z * self.n[1] + y) * self.n[0] + x)
    }

    fn insert(&mut self, p: &Vec3, id: u32) {
        let i = self.index(self.coords(p)).expect("inside the slab");
        self.cells[i].push(id);
    }

    /// Calls `f` for every grain in the cells at Chebyshev distance exactly `r` from `p`'s cell
    /// (periodic in x and y; a cell reached through two images is visited twice, which the
    /// callers tolerate: they take minima or test a predicate).
    fn ring(&self, p: &Vec3, r: i64, mut f: impl FnMut(u32)) {
        let c = self.coords(p);
        for dz in -r..=r {
            for dy in -r..=r {
                for dx in -r..=r {
                    if dx.abs().max(dy.abs()).max(dz.abs()) != r {
                        continue;
                    }
                    if let Some(i) = self.index([c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &g in &self.cells[i] {
                            f(g);
                        }
                    }
                }
            }
        }
    }
}

impl Placement {
    /// Minimum-image separation a − b, periodic in x, y and z.
    fn separation(&self, a: &Vec3, b: &Vec3) -> Vec3 {
        let mut d = self.domain.separation(a, b);
        d.z -= self.height_m * (d.z / self.height_m).round();
        d
    }

    fn wrap(&self, p: &mut Vec3) {
        self.domain.wrap(p);
        p.z = crate::domain::wrap_coordinate(p.z, self.height_m);
    }

    /// Places the grains; returns their centres (x, y in [0, L), z in [0, H)).
    pub fn run(&self) -> Result<Vec<Vec3>, ParamError> {
        let r = self.grain_radius_m;
        if self.height_m < 4.0 * r {
            return Err(ParamError::new("height_m", format!("{} m is too thin for grains of radius {r} m", self.height_m)));
        }
        if !(0.0..=1.0).contains(&self.p_double) {
            return Err(ParamError::new("p_double", format!("must be in [0, 1], got {}", self.p_double)));
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        let mut grid = Grid::new(&self.domain, self.height_m, 2.0 * r);
        let mut pos: Vec<Vec3> = Vec::with_capacity(self.grains);
        let (lx, ly) = (self.domain.period_x_m, self.domain.period_y_m);
        let lz = self.height_m;
        let draw = |rng: &mut ChaCha8Rng| Vec3::new(rng.random::<f64>() * lx, rng.random::<f64>() * ly, rng.random::<f64>() * lz);
        if self.grains == 0 {
            return Ok(pos);
        }
        let first = draw(&mut rng);
        grid.insert(&first, 0);
        pos.push(first);
        let mut attempts: u64 = 0;
        let max_attempts = 1000 * self.grains as u64 + 10_000;
        while pos.len() < self.grains {
            attempts += 1;
            if attempts > max_attempts {
                return Err(ParamError::new(
                    "filling",
                    format!("could not place {} grains ({} placed); lower the filling factor", self.grains, pos.len()),
                ));
            }
            let p = draw(&mut rng);
            let double = rng.random::<f64>() < self.p_double;
            let Some(c) = self.nearest(&grid, &pos, &p, None) else { continue };
            let to_p = self.separation(&p, &pos[c]);
            if to_p.norm() < 1e-3 * r {
                continue;
            }
            let mut q = pos[c] + to_p.normalize() * self.bond_m;
            if double {
                let Some(c2) = self.nearest(&grid, &pos, &q, Some(c)) else { continue };
                let Some(q2) = self.double_contact(&pos[c], &pos[c2], &p) else { continue };
                q = q2;
            }
            self.wrap(&mut q);
            if !self.fits(&grid, &pos, &q) {
                continue;
            }
            grid.insert(&q, pos.len() as u32);
            pos.push(q);
        }
        Ok(pos)
    }

    /// The placed grain nearest to `p` (minimum image), excluding `skip`.
    fn nearest(&self, grid: &Grid, pos: &[Vec3], p: &Vec3, skip: Option<usize>) -> Option<usize> {
        let mut best: Option<(f64, usize)> = None;
        let max_ring = grid.n.iter().copied().max().unwrap_or(1) as i64;
        let min_h = grid.h.iter().copied().fold(f64::INFINITY, f64::min);
        for ring in 0..=max_ring {
            grid.ring(p, ring, |g| {
                let g = g as usize;
                if Some(g) == skip {
                    return;
                }
                let d = self.separation(p, &pos[g]).norm_squared();
                if best.is_none_or(|(bd, bg)| d < bd || (d == bd && g < bg)) {
                    best = Some((d, g));
                }
            });
            // Every grain beyond this ring is at least ring·h away.
            if let Some((d, _)) = best {
                if (ring as f64 * min_h).powi(2) >= d {
                    break;
                }
            }
        }
        best.map(|(_, g)| g)
    }

    /// The point at bond distance from both a and b nearest to p, if a and b are close enough.
    fn double_contact(&self, a: &Vec3, b: &Vec3, p: &Vec3) -> Option<Vec3> {
        let ab = self.separation(b, a);
        let half = 0.5 * ab.norm();
        if half >= self.bond_m || half < 1e-6 * self.bond_m {
            return None;
        }
        let u = ab / (2.0 * half);
        let m = a + ab * 0.5;
        let rho = (self.bond_m * self.bond_m - half * half).sqrt();
        let mp = self.separation(p, &m);
        let inplane = mp - u * mp.dot(&u);
        if inplane.norm() < 1e-9 * self.bond_m {
            return None;
        }
        Some(m + inplane.normalize() * rho)
    }

    /// True when q overlaps no placed grain by more than δ_eq (centre distance ≥ bond).
    fn fits(&self, grid: &Grid, pos: &[Vec3], q: &Vec3) -> bool {
        let min_sq = (self.bond_m * (1.0 - 1e-9)).powi(2);
        let mut ok = true;
        for ring in 0..=1 {
            grid.ring(q, ring, |g| {
                if ok && self.separation(q, &pos[g as usize]).norm_squared() < min_sq {
                    ok = false;
                }
            });
        }
        ok
    }
}
