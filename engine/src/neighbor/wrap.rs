//! When positions are wrapped into the periodic box: on a schedule of their own, independent of
//! the skins of the pair list, so that the trajectory does not depend on how the list is kept.
//!
//! Why it matters: wrapping x into [0, L) is exact for a point inside the box but rounds a point
//! outside it (x + L has fewer low bits than x near 0), so the step at which a grain is wrapped
//! leaves its trace in the last bits of every later position. The engines up to the classic
//! two-level list wrapped at every cell search of that list. With the velocity-adaptive skins
//! ([`super::skins`]) the list searches at other steps; wrapping there moved the trajectory at
//! round-off (first seen after 2682 steps of the 30 µm bench scene). So positions are wrapped
//! exactly when the classic list would have searched its cells, whatever list is really kept:
//!
//! - a *build* of the classic list is due when some grain has moved s/2 since its last build
//!   (s: `StepSettings::skin_m`);
//! - at such a build the classic list re-filtered its candidates while every grain stayed within
//!   (S − s)/2 of its position at the last search (S: `StepSettings::candidate_skin_m`), and
//!   otherwise wrapped the positions and searched the cells.
//!
//! This schedule keeps those two reference positions per grain (48 bytes) and makes the same
//! decisions, with the same floating-point operations; a pair list kept with any skins then sees
//! the same positions at every step, and the results are the classic list's bit for bit (tested:
//! `scenes::adaptive_and_classic_skins_give_the_same_bits`). A wrap moves the grains that left
//! the box by whole periods; the pair list's shifts and reference positions follow
//! ([`super::PairList::shift_images`]), and the list's own cell searches bin wrapped copies of
//! positions that may lie outside the box.

use rayon::prelude::*;

use crate::contact::Vec3;
use crate::domain::Domain;

/// The classic list's rebuild schedule, kept only to decide when positions are wrapped.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct WrapSchedule {
    /// Positions at the classic list's last build (its rebuild criterion).
    pub build_pos: Vec<Vec3>,
    /// Positions at the classic list's last cell search, i.e. the last wrap.
    pub wrap_pos: Vec<Vec3>,
    /// Wraps so far (the classic list's cell searches).
    pub wraps: u64,
    /// The image of each grain at the last wrap (a reused buffer).
    images: Vec<[i8; 2]>,
}

impl WrapSchedule {
    /// A schedule restored from a checkpoint.
    pub fn restore(build_pos: Vec<Vec3>, wrap_pos: Vec<Vec3>, wraps: u64) -> Self {
        Self { build_pos, wrap_pos, wraps, images: Vec::new() }
    }

    /// At a build of the classic list (some grain moved s/2 from `build_pos`, as measured by
    /// [`crate::integrate::kick_drift`]): true when that list would now search its cells, so the
    /// positions are to be wrapped ([`Self::wrap`]); otherwise records the build. The test is the
    /// classic `PairList::candidates_hold` with its margin (S − s)/2, operation for operation.
    pub fn wrap_due(&mut self, pos: &[Vec3], half_skin_m: f64, candidate_half_skin_m: f64) -> bool {
        let margin = candidate_half_skin_m - half_skin_m;
        let hold = self.wraps > 0
            && self.wrap_pos.len() == pos.len()
            && margin > 0.0
            && pos.par_iter().zip(&self.wrap_pos).with_min_len(4096).all(|(x, x0)| (x - x0).norm_squared() < margin * margin);
        if hold {
            self.build_pos.clear();
            self.build_pos.extend_from_slice(pos);
        }
        !hold
    }

    /// Wraps `pos` into the box (as the classic list did before its cell searches) and starts
    /// the schedule's next period from there. Returns the image of each grain (all zero when no
    /// grain had left the box), for the pair list to follow.
    pub fn wrap(&mut self, pos: &mut [Vec3], domain: &Domain) -> &[[i8; 2]] {
        self.images.clear();
        self.images.par_extend(pos.par_iter_mut().with_min_len(4096).map(|p| domain.wrap_image(p)));
        self.build_pos.clear();
        self.build_pos.extend_from_slice(pos);
        self.wrap_pos.clear();
        self.wrap_pos.extend_from_slice(pos);
        self.wraps += 1;
        &self.images
    }

    /// Heap memory held (bytes).
    pub fn heap_bytes(&self) -> usize {
        (self.build_pos.capacity() + self.wrap_pos.capacity()) * std::mem::size_of::<Vec3>() + self.images.capacity() * 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schedule wraps at its first call and whenever a grain has left (S − s)/2 of its last
    /// wrap; in between it only records builds. Images come back for the grains that left.
    #[test]
    fn wraps_when_the_classic_list_would_search() {
        let d = Domain::square(10.0).unwrap();
        let mut pos = vec![Vec3::new(1.0, 1.0, 0.0), Vec3::new(9.9, 5.0, 0.0)];
        let mut w = WrapSchedule::default();
        assert!(w.wrap_due(&pos, 0.1, 0.5), "nothing to hold before the first wrap");
        assert_eq!(w.wrap(&mut pos, &d), &[[0, 0], [0, 0]]);
        pos[1].x += 0.3; // 10.2: outside the box, but within the margin 0.4 of its wrap
        assert!(!w.wrap_due(&pos, 0.1, 0.5));
        assert_eq!(w.build_pos[1].x, pos[1].x);
        assert_eq!(w.wraps, 1);
        pos[1].x += 0.15; // 10.35 − 9.9 = 0.45 ≥ 0.4
        assert!(w.wrap_due(&pos, 0.1, 0.5));
        assert_eq!(w.wrap(&mut pos, &d), &[[0, 0], [1, 0]]);
        assert!((pos[1].x - 0.35).abs() < 1e-12 && w.wrap_pos[1] == pos[1] && w.wraps == 2);
        // No margin (S = s): every build of the classic list was a cell search.
        assert!(w.wrap_due(&pos, 0.2, 0.2));
    }
}
