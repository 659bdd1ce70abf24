//! 3D Delaunay triangulation by incremental insertion (Bowyer–Watson), with Shewchuk's exact
//! orientation and in-sphere predicates (`robust` crate), for the alpha-shape of [`super::alpha`].
//!
//! Points are inserted in Morton order inside a large enclosing tetrahedron; each insertion
//! walks to the containing tetrahedron, removes every tetrahedron whose circumsphere strictly
//! contains the point (the cavity, star-shaped around it) and re-fills the cavity with
//! tetrahedra joining its boundary faces to the point. Tetrahedra touching the enclosing
//! vertices are dropped at the end. Exactly duplicated points are skipped.

use std::collections::HashMap;

use robust::{insphere, orient3d, Coord3D};

const NONE: u32 = u32::MAX;

#[derive(Clone, Copy)]
struct Tet {
    /// Vertices, positively oriented (orient3d(v0, v1, v2, v3) > 0).
    v: [u32; 4],
    /// Neighbour across the face opposite v[i]; NONE on the hull of the enclosing tetrahedron.
    n: [u32; 4],
}

/// A Delaunay tetrahedralisation: vertex indices into the input points.
pub struct Triangulation {
    /// Tetrahedra as four indices into the input points, with det(b − a, c − a, d − a) > 0.
    pub tets: Vec<[u32; 4]>,
    /// Number of input points skipped as exact duplicates.
    pub duplicates: usize,
}

fn c(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// Morton key of a point quantised to 2¹⁰ cells per axis of the bounding box.
fn morton(p: &[f64; 3], lo: &[f64; 3], inv: &[f64; 3]) -> u64 {
    let mut key = 0u64;
    let q = [0, 1, 2].map(|k| (((p[k] - lo[k]) * inv[k]) as u64).min(1023));
    for bit in 0..10 {
        for (k, qk) in q.iter().enumerate() {
            key |= ((qk >> bit) & 1) << (3 * bit + k);
        }
    }
    key
}

/// Triangulates `points` (finite coordinates).
pub fn triangulate(points: &[[f64; 3]]) -> Triangulation {
    let n = points.len();
    if n < 4 {
        return Triangulation { tets: Vec::new(), duplicates: 0 };
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let span = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let inv = [0, 1, 2].map(|k| 1023.0 / (hi[k] - lo[k]).max(span * 1e-9));
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by_key(|&i| morton(&points[i as usize], &lo, &inv));

    // Vertex array: input points followed by the four enclosing vertices. The enclosing
    // tetrahedron is far (10⁴ spans) so that its tetrahedra have huge circumspheres.
    let mid = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let big = 1e4 * span;
    let mut verts: Vec<[f64; 3]> = points.to_vec();
    let s = n as u32;
    verts.push([mid[0] - big, mid[1] - big, mid[2] - big]);
    verts.push([mid[0] + big, mid[1] - big, mid[2] - big]);
    verts.push([mid[0], mid[1] + big, mid[2] - big]);
    verts.push([mid[0], mid[1], mid[2] + big]);
    let mut first = [s, s + 1, s + 2, s + 3];
    if orient3d(c(&verts[first[0] as usize]), c(&verts[first[1] as usize]), c(&verts[first[2] as usize]), c(&verts[first[3] as usize])) < 0.0 {
        first.swap(0, 1);
    }
    let mut tets: Vec<Tet> = vec![Tet { v: first, n: [NONE; 4] }];
    let mut alive: Vec<bool> = vec![true];
    let mut free: Vec<u32> = Vec::new();
    let mut last = 0u32;
    let mut duplicates = 0;

    // Scratch buffers reused by every insertion.
    let mut cavity: Vec<u32> = Vec::new();
    let mut in_cavity: Vec<u32> = vec![NONE; 1]; // stamp = insertion index
    let mut stack: Vec<u32> = Vec::new();
    let mut boundary: Vec<(u32, usize)> = Vec::new();
    let mut created: Vec<u32> = Vec::new();
    let mut edge_face: HashMap<(u32, u32), (u32, usize)> = HashMap::new();

    let face_orient = |verts: &Vec<[f64; 3]>, t: &Tet, i: usize, p: &[f64; 3]| {
        // Orientation of the tetrahedron with v[i] replaced by p: < 0 means p is beyond face i.
        let mut q = [c(&verts[t.v[0] as usize]), c(&verts[t.v[1] as usize]), c(&verts[t.v[2] as usize]), c(&verts[t.v[3] as usize])];
        q[i] = c(p);
        orient3d(q[0], q[1], q[2], q[3])
    };

    for (stamp, &pi) in order.iter().enumerate() {
        let p = verts[pi as usize];
        // 1. Walk to the tetrahedron containing p (rotating the starting face avoids cycles).
        let mut t = last;
        let mut steps = 0usize;
        'walk: loop {
            let tet = tets[t as usize];
            let start = steps % 4;
            for k in 0..4 {
                let i = (start + k) % 4;
                if face_orient(&verts, &tet, i, &p) < 0.0 && tet.n[i] != NONE {
                    t = tet.n[i];
                    steps += 1;
                    continue 'walk;
                }
            }
            break;
        }
        if tets[t as usize].v.iter().any(|&v| verts[v as usize] == p) {
            duplicates += 1;
            continue;
        }
        // 2. The cavity: tetrahedra whose circumsphere strictly contains p.
        let stamp = stamp as u32;
        if in_cavity.len() < tets.len() {
            in_cavity.resize(tets.len(), NONE);
        }
        cavity.clear();
        boundary.clear();
        stack.clear();
        stack.push(t);
        in_cavity[t as usize] = stamp;
        while let Some(u) = stack.pop() {
            cavity.push(u);
            let tu = tets[u as usize];
            for i in 0..4 {
                let nb = tu.n[i];
                if nb == NONE {
                    boundary.push((u, i));
                    continue;
                }
                if in_cavity[nb as usize] == stamp {
                    continue;
                }
                let tn = tets[nb as usize];
                let w = tn.v.map(|v| c(&verts[v as usize]));
                if insphere(w[0], w[1], w[2], w[3], c(&p)) > 0.0 {
                    in_cavity[nb as usize] = stamp;
                    stack.push(nb);
                } else {
                    boundary.push((u, i));
                }
            }
        }
        // 3. One new tetrahedron per boundary face: v[i] replaced by p keeps the orientation.
        created.clear();
        edge_face.clear();
        for &(u, i) in &boundary {
            let tu = tets[u as usize];
            let mut v = tu.v;
            v[i] = pi;
            let outer = tu.n[i];
            let new = Tet { v, n: [NONE, NONE, NONE, NONE] };
            let id = match free.pop() {
                Some(id) if in_cavity.get(id as usize) != Some(&stamp) => {
                    tets[id as usize] = new;
                    alive[id as usize] = true;
                    id
                }
                other => {
                    if let Some(id) = other {
                        free.push(id); // a slot of this cavity: still being read, reuse later
                    }
                    tets.push(new);
                    alive.push(true);
                    (tets.len() - 1) as u32
                }
            };
            tets[id as usize].n[i] = outer;
            if outer != NONE {
                let back = &mut tets[outer as usize];
                for k in 0..4 {
                    if back.n[k] == u && !back.v.contains(&tu.v[i]) {
                        back.n[k] = id;
                    }
                }
            }
            created.push(id);
            // Faces through p: opposite each of the three other vertices; keyed by the edge
            // they share with p (the two remaining vertices).
            for k in 0..4 {
                if k == i {
                    continue;
                }
                // The two vertices other than v[i] = p and v[k].
                let (m1, m2) = match (i.min(k), i.max(k)) {
                    (0, 1) => (2, 3),
                    (0, 2) => (1, 3),
                    (0, 3) => (1, 2),
                    (1, 2) => (0, 3),
                    (1, 3) => (0, 2),
                    _ => (0, 1),
                };
                let key = (v[m1].min(v[m2]), v[m1].max(v[m2]));
                if let Some((other, ok)) = edge_face.remove(&key) {
                    tets[id as usize].n[k] = other;
                    tets[other as usize].n[ok] = id;
                } else {
                    edge_face.insert(key, (id, k));
                }
            }
        }
        for &u in &cavity {
            if !created.contains(&u) {
                alive[u as usize] = false;
                free.push(u);
            }
        }
        last = *created.first().unwrap_or(&last);
    }
    // Shewchuk's positive orientation is the negative right-handed determinant: swap two vertices.
    let tets: Vec<[u32; 4]> = tets
        .iter()
        .zip(&alive)
        .filter(|(t, a)| **a && t.v.iter().all(|&v| v < s))
        .map(|(t, _)| [t.v[1], t.v[0], t.v[2], t.v[3]])
        .collect();
    Triangulation { tets, duplicates }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn tet_volume(p: &[[f64; 3]], t: &[u32; 4]) -> f64 {
        let [a, b, cc, d] = t.map(|i| p[i as usize]);
        let u = [0, 1, 2].map(|k| b[k] - a[k]);
        let v = [0, 1, 2].map(|k| cc[k] - a[k]);
        let w = [0, 1, 2].map(|k| d[k] - a[k]);
        (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0
    }

    #[test]
    fn random_points_fill_their_convex_hull_and_are_delaunay() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        // Points in the unit cube plus its 8 corners: the hull is the cube, volume 1.
        let mut p: Vec<[f64; 3]> = (0..600).map(|_| [rng.random(), rng.random(), rng.random()]).collect();
        for k in 0..8 {
            p.push([(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64]);
        }
        p.push(p[5]); // an exact duplicate is skipped
        let t = triangulate(&p);
        assert_eq!(t.duplicates, 1);
        let vol: f64 = t.tets.iter().map(|tt| tet_volume(&p, tt)).sum();
        assert!((vol - 1.0).abs() < 1e-12, "hull volume {vol}");
        assert!(t.tets.iter().all(|tt| tet_volume(&p, tt) > 0.0), "all positively oriented");
        // Empty circumspheres (brute force over every point).
        for tt in &t.tets {
            let w = [tt[1], tt[0], tt[2], tt[3]].map(|i| c(&p[i as usize]));
            for (j, q) in p.iter().enumerate() {
                if !tt.contains(&(j as u32)) && j != 608 {
                    assert!(insphere(w[0], w[1], w[2], w[3], c(q)) <= 0.0, "point {j} inside a circumsphere");
                }
            }
        }
    }
}
