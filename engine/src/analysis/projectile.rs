//! The fate of the projectile aggregate: which of its original contacts still hold, and into how
//! many pieces it broke. The paper's timeline of the exemplary impact says the projectile "is
//! quickly destroyed" [P §3.1, Fig. 1b]; this block makes that a number.
//!
//! A *bond* is a contact of two projectile grains in the initial snapshot (centre distance
//! d ≤ r_i + r_j, the contact of physics.md §9 "Clusters"). A bond *holds* when the two grains are
//! still in contact in the final snapshot. *Fragments* are the connected components of the
//! projectile grains under the bonds that hold: contacts made later (grains pressed together in
//! the compacted crater floor) do not glue pieces back into the aggregate. The projectile is cut
//! from a porous packing (physics.md §8: the N_p grains nearest to a point), so it may start in
//! several pieces; the initial pieces are reported too. The report calls the projectile
//! destroyed when at most half of its bonds hold.

use serde::{Deserialize, Serialize};
use std::collections::HashMap;

use super::geometry::Lateral;
use crate::io::dump::Snapshot;
use crate::union_find::UnionFind;

/// See the module comment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectileFate {
    /// Projectile grains in the initial snapshot.
    pub grains: usize,
    /// Bonds (contacts between projectile grains) in the initial snapshot.
    pub bonds_initial: usize,
    /// Of these, the ones still in contact in the final snapshot.
    pub bonds_holding: usize,
    /// `bonds_holding / bonds_initial` (`None` without bonds: a single grain).
    pub holding_fraction: Option<f64>,
    /// Pieces of the initial projectile under all its bonds (single grains included).
    pub fragments_initial: usize,
    /// Grains in its largest initial piece.
    pub largest_initial: usize,
    /// Fragments under the bonds that hold (single grains included; a grain missing from the
    /// final snapshot is one).
    pub fragments: usize,
    /// Grains in the largest fragment.
    pub largest_fragment: usize,
}

fn touching(lat: &Lateral, a: [f64; 3], b: [f64; 3], reach: f64) -> bool {
    let d = lat.separation(a, b);
    d[0] * d[0] + d[1] * d[1] + d[2] * d[2] <= reach * reach
}

/// The fate of the grains of `projectile_type` between `initial` and `final_` (matched by id);
/// `None` without projectile grains. All pairs are tested: N_p ≤ 5000 (engine limit).
pub fn fate(initial: &Snapshot, final_: &Snapshot, lat: &Lateral, projectile_type: u8) -> Option<ProjectileFate> {
    let grains: Vec<usize> = (0..initial.len()).filter(|&i| initial.kind[i] == projectile_type).collect();
    if grains.is_empty() {
        return None;
    }
    let in_final: HashMap<u64, usize> = final_.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    let now: Vec<Option<usize>> = grains.iter().map(|&i| in_final.get(&initial.id[i]).copied()).collect();
    let n = grains.len();
    let (mut before, mut after) = (UnionFind::new(n), UnionFind::new(n));
    let (mut bonds_initial, mut bonds_holding) = (0, 0);
    for a in 0..n {
        for b in a + 1..n {
            let (i, j) = (grains[a], grains[b]);
            if !touching(lat, initial.pos[i], initial.pos[j], initial.radius[i] + initial.radius[j]) {
                continue;
            }
            bonds_initial += 1;
            before.join(a, b);
            let (Some(p), Some(q)) = (now[a], now[b]) else { continue };
            if touching(lat, final_.pos[p], final_.pos[q], final_.radius[p] + final_.radius[q]) {
                bonds_holding += 1;
                after.join(a, b);
            }
        }
    }
    let (fragments_initial, largest_initial) = before.count_and_largest();
    let (fragments, largest_fragment) = after.count_and_largest();
    Some(ProjectileFate {
        grains: n,
        bonds_initial,
        bonds_holding,
        holding_fraction: (bonds_initial > 0).then(|| bonds_holding as f64 / bonds_initial as f64),
        fragments_initial,
        largest_initial,
        fragments,
        largest_fragment,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(pos: &[[f64; 3]], kind: &[u8]) -> Snapshot {
        let n = pos.len();
        Snapshot {
            timestep: 0,
            box_lo: [0.0, 0.0, 0.0],
            box_hi: [10.0, 10.0, 10.0],
            boundary: ["pp".into(), "pp".into(), "ff".into()],
            id: (1..=n as u64).collect(),
            kind: kind.to_vec(),
            pos: pos.to_vec(),
            vel: vec![[0.0; 3]; n],
            omega: vec![[0.0; 3]; n],
            radius: vec![0.5; n],
        }
    }

    /// A chain of four projectile grains (three bonds) and a target grain: breaking the middle
    /// bond gives two fragments of two; a new contact between the pieces does not join them; the
    /// chain wraps the periodic boundary.
    #[test]
    fn fragments_follow_the_original_bonds() {
        let lat = Lateral { lo: [0.0, 0.0], len: [10.0, 10.0] };
        let kinds = [2, 2, 2, 2, 1];
        // x = 9.5, 0.4, 1.3, 2.2 (through the boundary), each 0.9 apart (< 2R = 1).
        let initial = snap(&[[9.5, 5.0, 5.0], [0.4, 5.0, 5.0], [1.3, 5.0, 5.0], [2.2, 5.0, 5.0], [0.4, 5.0, 5.9]], &kinds);
        let intact = fate(&initial, &initial, &lat, 2).unwrap();
        assert_eq!((intact.grains, intact.bonds_initial, intact.bonds_holding), (4, 3, 3));
        assert_eq!((intact.fragments, intact.largest_fragment, intact.holding_fraction), (1, 4, Some(1.0)));
        assert_eq!((intact.fragments_initial, intact.largest_initial), (1, 4));
        // The middle bond breaks (grains 1 and 2: 1.58 apart); grain 3 stays bonded to grain 2
        // and now touches grain 1 too (0.955: a new contact, not a bond).
        let broken = snap(&[[9.5, 5.0, 5.0], [0.4, 5.0, 5.0], [1.3, 5.0, 6.3], [0.5, 5.0, 5.95], [5.0, 5.0, 5.0]], &kinds);
        let f = fate(&initial, &broken, &lat, 2).unwrap();
        assert_eq!((f.bonds_initial, f.bonds_holding), (3, 2));
        assert_eq!((f.fragments, f.largest_fragment), (2, 2));
        assert_eq!((f.holding_fraction, f.fragments_initial, f.largest_initial), (Some(2.0 / 3.0), 1, 4));
        // A grain missing from the final snapshot is a fragment of its own.
        let mut lost = broken.clone();
        lost.id[0] = 99;
        let g = fate(&initial, &lost, &lat, 2).unwrap();
        assert_eq!((g.bonds_holding, g.fragments, g.largest_fragment), (1, 3, 2));
        assert!(fate(&initial, &broken, &lat, 3).is_none());
        // A projectile that starts in pieces (the target grain, moved away, as a fifth projectile
        // grain): two initial pieces; a lone grain has no bonds.
        let mut apart = initial.clone();
        apart.kind[4] = 2;
        apart.pos[4] = [5.0, 5.0, 9.0];
        let f = fate(&apart, &apart, &lat, 2).unwrap();
        assert_eq!((f.grains, f.fragments_initial, f.largest_initial, f.fragments), (5, 2, 4, 2));
        let lone = snap(&[[1.0, 1.0, 1.0]], &[2]);
        assert_eq!(fate(&lone, &lone, &lat, 2).unwrap().holding_fraction, None);
    }
}
