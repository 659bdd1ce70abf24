//! Per-contact history: the three spring–slider displacements of physics.md §3 and §5.

use super::{Vec3, faxpy, fdot, select};
use serde::{Deserialize, Serialize};

/// Spring state of one contact (i, j). All zero when the contact forms (δ becomes > 0), erased
/// when it breaks (δ ≤ 0) (physics.md §5). It survives neighbour-list rebuilds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ContactHistory {
    /// Tangential (sliding) spring displacement s (m), in the tangent plane.
    pub slide_m: Vec3,
    /// Rolling displacement ρ (m), in the tangent plane.
    pub roll_m: Vec3,
    /// Twisting angle θ (rad) about the normal.
    pub twist_rad: f64,
    /// Contact radius a at the last evaluation (m); 0 for a fresh contact. The sliding and
    /// twisting stiffnesses follow a(δ) while the springs are held, so the energy budget needs
    /// the previous a to account for the work of that change.
    pub contact_radius_m: f64,
    /// Normal damping force at the last evaluation (N): the energy ledger integrates the damping
    /// work with the trapezoidal rule that velocity Verlet applies to the force.
    pub damping_force_n: f64,
}

impl ContactHistory {
    /// The state of a fresh contact.
    pub const ZERO: ContactHistory =
        ContactHistory { slide_m: Vec3::new(0.0, 0.0, 0.0), roll_m: Vec3::new(0.0, 0.0, 0.0), twist_rad: 0.0, contact_radius_m: 0.0, damping_force_n: 0.0 };

    /// True when all springs are relaxed.
    pub fn springs_relaxed(&self) -> bool {
        self.slide_m == Vec3::zeros() && self.roll_m == Vec3::zeros() && self.twist_rad == 0.0
    }
}

/// Frame correction of a tangential spring (Luding 2008, Granular Matter 10:235, eq. 17; as
/// LAMMPS `gran/hertz/history`): remove the component along the new normal and rescale to the old
/// length, so that a rotating contact carries its spring along without creating or losing energy
/// (physics.md §3, update step 1).
///
/// Without branches (the SIMD batch runs it), with one division and one square root: the rescale
/// 1/√(1 − c²), c² = (s·n)²/|s|², is written √(1 + t) with t = (s·n)²/(|s|² − (s·n)²) = c²/(1 −
/// c²). The normal turns by ~ΩΔt per step, so c² is tiny (≲ 1e-8) almost always: below 1e-6 (the
/// test made without dividing) the series 1 + t/2 − t²/8 replaces the root, exact to double
/// precision there.
#[inline(always)]
pub fn project_onto_tangent_plane(spring: Vec3, n: &Vec3) -> Vec3 {
    let along = fdot(&spring, n);
    let old_sq = fdot(&spring, &spring);
    let along_sq = along * along;
    let perp_sq = (-along).mul_add(along, old_sq);
    let t = along_sq / perp_sq;
    let taylor = t.mul_add((-0.125f64).mul_add(t, 0.5), 1.0);
    let exact = (1.0 + t).sqrt();
    let scale = if along_sq < 1e-6 * old_sq { taylor } else { exact };
    let projected = faxpy(n, -along, &spring) * scale;
    select(along == 0.0, spring, select(perp_sq <= 0.0, Vec3::zeros(), projected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_keeps_length_and_removes_normal_part() {
        let n = Vec3::new(0.0, 0.6, 0.8);
        let s = Vec3::new(1e-9, 2e-9, -0.5e-9);
        let p = project_onto_tangent_plane(s, &n);
        assert!(p.dot(&n).abs() < 1e-24);
        assert!((p.norm() - s.norm()).abs() < 1e-22);
        assert_eq!(project_onto_tangent_plane(Vec3::zeros(), &n), Vec3::zeros());
    }
}
