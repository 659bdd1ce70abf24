//! Alpha-shape solid volume: the route (a) of physics.md §9, "Crater volume V", done natively.
//!
//! OVITO's ConstructSurfaceMesh (alpha-shape method; Stukowski 2014, Edelsbrunner & Mücke 1994),
//! which Planes et al. used with a 3 µm probe [P §3.2], triangulates the grain centres (Delaunay)
//! and calls a tetrahedron solid when its circumsphere radius is below the probe radius; the
//! solid volume is the total volume of the solid tetrahedra. This module computes the same
//! volume, restricted to a horizontal slab, for a bed periodic in x and y:
//!
//! - centres and their periodic images are kept within a margin of 2α around the box (a solid tetrahedron has all its vertices within 2α of each other, and its empty
//!   circumsphere lies within that margin, so every solid tetrahedron near the box is exact);
//! - centres more than 2α below the slab cannot belong to a solid tetrahedron that reaches it
//!   and are left out;
//! - each solid tetrahedron is counted once over its periodic copies, clipped to the slab.
//!
//! Why this route and not only the voxel union of probe balls ([`super::exterior`]): the union
//! of probe balls also removes, from every surface tetrahedron, the spherical cap that the probe
//! ball cuts off below the facet. On a loose packing these caps average ≈ 0.4 µm in thickness, so
//! the voxel volume of a crater exceeds OVITO's by that thickness times the surface area the
//! crater adds: +5 to +11 % for 6–8 µm craters (results/analysis/ovito_crosscheck.txt).

use super::delaunay;
use super::geometry::Lateral;

/// Total volume (m³) of the alpha-solid tetrahedra of `centres` within z ∈ [z_lo, z_hi], over
/// the periodic cross-section `lat`.
pub fn solid_volume_in_slab(centres: &[[f64; 3]], lat: &Lateral, alpha_m: f64, z_lo: f64, z_hi: f64) -> f64 {
    let margin = 2.0 * alpha_m * (1.0 + 1e-9);
    let z_min = z_lo - margin;
    // Periodic images k = 0, ±1, … of the wrapped centre within the margin around the box
    // (several per axis in boxes narrower than two margins).
    let images = |w: f64, k: usize| -> Vec<(f64, i32)> {
        let (lo, len) = (lat.lo[k], lat.len[k]);
        let reach = (margin / len).ceil() as i32 + 1;
        (-reach..=reach).map(|m| (w + m as f64 * len, m)).filter(|&(v, _)| v >= lo - margin && v < lo + len + margin).collect()
    };
    let mut pts: Vec<[f64; 3]> = Vec::with_capacity(centres.len() * 5 / 4);
    // For each point: (original index, x image, y image).
    let mut tag: Vec<(u32, i32, i32)> = Vec::with_capacity(centres.len() * 5 / 4);
    for (i, &p) in centres.iter().enumerate() {
        if p[2] < z_min {
            continue;
        }
        let w = lat.wrap(p);
        for (x, sx) in images(w[0], 0) {
            for (y, sy) in images(w[1], 1) {
                pts.push([x, y, p[2]]);
                tag.push((i as u32, sx, sy));
            }
        }
    }
    let tri = delaunay::triangulate(&pts);
    let a2 = alpha_m * alpha_m;
    let mut vol = 0.0;
    for t in &tri.tets {
        // Count each periodic copy of a tetrahedron once: the copy whose canonical vertex (the
        // smallest tag) is the primary image. Translating a tetrahedron by a period shifts all its
        // tags alike, so exactly one copy qualifies (no ties on the box faces, unlike a centroid
        // test).
        let canonical = t.iter().map(|&i| tag[i as usize]).min().unwrap_or((0, 1, 1));
        if canonical.1 != 0 || canonical.2 != 0 {
            continue;
        }
        let v = t.map(|i| pts[i as usize]);
        let r2 = circumradius2(&v);
        if r2.is_nan() || r2 >= a2 {
            continue;
        }
        let zmax = v.iter().map(|p| p[2]).fold(f64::NEG_INFINITY, f64::max);
        let zmin = v.iter().map(|p| p[2]).fold(f64::INFINITY, f64::min);
        if zmax <= z_lo || zmin >= z_hi {
            continue;
        }
        vol += volume_below(&v, z_hi) - volume_below(&v, z_lo);
    }
    vol
}

/// Squared circumradius of a tetrahedron (∞ for a flat one).
fn circumradius2(v: &[[f64; 3]; 4]) -> f64 {
    // Relative to v0: solve 2 [a; b; c] x = [|a|²; |b|²; |c|²] by Cramer's rule.
    let d = |p: [f64; 3]| [p[0] - v[0][0], p[1] - v[0][1], p[2] - v[0][2]];
    let (a, b, c) = (d(v[1]), d(v[2]), d(v[3]));
    let n2 = |p: [f64; 3]| p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    let cross = |p: [f64; 3], q: [f64; 3]| [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]];
    let (bc, ca, ab) = (cross(b, c), cross(c, a), cross(a, b));
    let det = 2.0 * (a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2]);
    if det == 0.0 {
        return f64::INFINITY;
    }
    let (na, nb, nc) = (n2(a), n2(b), n2(c));
    let x = [0, 1, 2].map(|k| (na * bc[k] + nb * ca[k] + nc * ab[k]) / det);
    n2(x)
}

/// Volume of the part of the tetrahedron `v` below the plane z = t, by the divergence theorem
/// with the field (0, 0, z − t): V = Σ over the faces clipped to z ≤ t of ∫ (z − t) n_z dA (the
/// cut face at z = t contributes nothing).
fn volume_below(v: &[[f64; 3]; 4], t: f64) -> f64 {
    // Faces opposite each vertex, oriented outward for either orientation of the tetrahedron.
    let sign = {
        let u = [0, 1, 2].map(|k| v[1][k] - v[0][k]);
        let w = [0, 1, 2].map(|k| v[2][k] - v[0][k]);
        let x = [0, 1, 2].map(|k| v[3][k] - v[0][k]);
        let det = u[0] * (w[1] * x[2] - w[2] * x[1]) - u[1] * (w[0] * x[2] - w[2] * x[0]) + u[2] * (w[0] * x[1] - w[1] * x[0]);
        if det >= 0.0 { 1.0 } else { -1.0 }
    };
    // For det(b − a, c − a, d − a) > 0 the outward faces are (b, c, d), (a, d, c), (a, b, d), (a, c, b).
    let faces = [[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
    let mut total = 0.0;
    let mut poly: Vec<[f64; 3]> = Vec::with_capacity(4);
    for f in faces {
        poly.clear();
        for e in 0..3 {
            let (p, q) = (v[f[e]], v[f[(e + 1) % 3]]);
            let (pin, qin) = (p[2] <= t, q[2] <= t);
            if pin {
                poly.push(p);
            }
            if pin != qin {
                let s = (t - p[2]) / (q[2] - p[2]);
                poly.push([p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1]), t]);
            }
        }
        for k in 1..poly.len().saturating_sub(1) {
            let (a, b, c) = (poly[0], poly[k], poly[k + 1]);
            // Signed projected area (n_z dA) of the triangle and its mean height above t.
            let area_z = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]));
            total += area_z * ((a[2] + b[2] + c[2]) / 3.0 - t);
        }
    }
    sign * total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipped_volume_of_a_tetrahedron() {
        // Corner tetrahedron of the unit cube, volume 1/6; below z = t the part is
        // 1/6 − (1 − t)³/6.
        let v = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for t in [-0.5f64, 0.0, 0.25, 0.5, 0.9, 1.0, 2.0] {
            let want = if t <= 0.0 { 0.0 } else if t >= 1.0 { 1.0 / 6.0 } else { (1.0 - (1.0 - t).powi(3)) / 6.0 };
            let mut w = v;
            w.swap(1, 2); // the other orientation gives the same
            assert!((volume_below(&v, t) - want).abs() < 1e-15 && (volume_below(&w, t) - want).abs() < 1e-15, "t {t}");
        }
        assert!((circumradius2(&v) - 0.75).abs() < 1e-15, "circumcentre (½, ½, ½)");
    }

    #[test]
    fn dense_lattice_is_solid_and_periodic() {
        // A simple cubic lattice of spacing 1 µm fills the box with tetrahedra of circumradius
        // √3/2 µm < α = 3 µm: the slab volume is exact, and the ghost copies make x, y seamless.
        let (n, h) = (20usize, 1e-6);
        let mut pts = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..12 {
                    // A tiny deterministic jitter breaks the lattice's cospherical degeneracy.
                    let e = 1e-9 * (((i * 7 + j * 13 + k * 29) % 17) as f64 - 8.0);
                    pts.push([i as f64 * h + e, j as f64 * h - e, k as f64 * h + 0.5 * e]);
                }
            }
        }
        let lat = Lateral { lo: [0.0, 0.0], len: [n as f64 * h, n as f64 * h] };
        let v = solid_volume_in_slab(&pts, &lat, 3e-6, 3e-6, 8e-6);
        let want = 20e-6 * 20e-6 * 5e-6;
        assert!((v / want - 1.0).abs() < 1e-3, "slab volume {v:e} vs {want:e}");
        // A box narrower than the 2α margin (several images per axis) gives the same per area.
        let small: Vec<[f64; 3]> = pts.iter().copied().filter(|p| p[0] < 4.5e-6 && p[1] < 3.5e-6).collect();
        let lat5 = Lateral { lo: [-0.5e-6, -0.5e-6], len: [5e-6, 4e-6] };
        let v5 = solid_volume_in_slab(&small, &lat5, 3e-6, 3e-6, 8e-6);
        assert!((v5 / (5e-6 * 4e-6 * 5e-6) - 1.0).abs() < 1e-3, "small periodic box: {v5:e}");
    }
}
