//! Ejecta clusters: connected components of the contact graph, contact meaning centre distance
//! d ≤ r_i + r_j (= 2R for the monodisperse grains; physics.md §9 "Clusters", [P Table 1]).

use std::collections::BTreeMap;

use super::cells::CellList;
use super::geometry::Lateral;
use crate::union_find::UnionFind;

/// Component label (0-based, in order of first appearance) of every grain.
pub fn labels(lat: Lateral, pos: &[[f64; 3]], radius: &[f64]) -> Vec<usize> {
    let n = pos.len();
    if n == 0 {
        return Vec::new();
    }
    let r_max = radius.iter().copied().fold(0.0, f64::max);
    let cells = CellList::new(lat, pos, 2.0 * r_max);
    let mut sets = UnionFind::new(n);
    for i in 0..n {
        cells.for_each_near(pos[i], |j| {
            if j <= i {
                return;
            }
            let d = lat.separation(pos[i], pos[j]);
            let reach = radius[i] + radius[j];
            if d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= reach * reach {
                sets.join(i, j);
            }
        });
    }
    let mut label_of_root = vec![usize::MAX; n];
    let mut next = 0;
    sets.roots()
        .into_iter()
        .map(|r| {
            if label_of_root[r] == usize::MAX {
                label_of_root[r] = next;
                next += 1;
            }
            label_of_root[r]
        })
        .collect()
}

/// Histogram of component sizes: size → number of clusters of that size.
pub fn size_histogram(labels: &[usize]) -> BTreeMap<usize, usize> {
    let mut sizes: BTreeMap<usize, usize> = BTreeMap::new();
    for &l in labels {
        *sizes.entry(l).or_default() += 1;
    }
    let mut hist = BTreeMap::new();
    for (_, s) in sizes {
        *hist.entry(s).or_default() += 1;
    }
    hist
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chains_across_the_periodic_boundary_and_in_z() {
        let lat = Lateral { lo: [0.0, 0.0], len: [10e-6, 10e-6] };
        let r = 0.76e-6;
        let d = 2.0 * r - 1e-9; // in contact
        let far = 2.0 * r + 1e-9; // just apart
        let pos = vec![
            // A trimer straddling x = 0 ≡ 10 µm.
            [0.2e-6, 5e-6, 50e-6],
            [0.2e-6 - d + 10e-6, 5e-6, 50e-6],
            [0.2e-6 + d, 5e-6, 50e-6],
            // A dimer stacked in z, high above (hashed cells, not a dense grid).
            [3e-6, 3e-6, 2e-3],
            [3e-6, 3e-6, 2e-3 + d],
            // A monomer just out of reach of the dimer.
            [3e-6, 3e-6, 2e-3 + d + far],
        ];
        let lab = labels(lat, &pos, &vec![r; pos.len()]);
        assert_eq!(lab, vec![0, 0, 0, 1, 1, 2]);
        assert_eq!(size_histogram(&lab), BTreeMap::from([(1, 1), (2, 1), (3, 1)]));
    }
}
