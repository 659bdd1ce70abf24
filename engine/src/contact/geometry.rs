//! Shared kinematics of one grain pair, computed once per pair and step (physics.md §2–§3).

use super::{Vec3, faxpy, fcross, fdot};
use super::law::LeverArm;

/// Geometry and relative motion of a touching pair (i, j) of equal spheres.
///
/// Conventions (physics.md §2): `n` is the unit vector from j to i; overlap δ = 2R − d; the
/// approach rate δ̇ = −v_ij·n is positive while the grains approach.
#[derive(Clone, Copy, Debug)]
pub struct PairKinematics {
    /// Unit normal from j to i.
    pub n: Vec3,
    /// Overlap δ (m), positive in contact.
    pub overlap_m: f64,
    /// Normal approach rate δ̇ (m/s).
    pub approach_rate_m_s: f64,
    /// Tangential slip velocity of i's contact point relative to j's: u_t = u − (u·n)n with
    /// u = v_ij − ℓ(ω_i + ω_j) × n, ℓ the lever arm (m/s).
    pub slip_m_s: Vec3,
    /// Rolling velocity w = R_red (ω_i − ω_j) × n (m/s).
    pub rolling_m_s: Vec3,
    /// Twist rate Ω_t = (ω_i − ω_j)·n (rad/s).
    pub twist_rate_rad_s: f64,
    /// Distance ℓ_i from i's centre to the contact point (m): d/2 or R ([`LeverArm`]) for
    /// equal spheres, R_i − δ/2 or R_i for unequal ones ([`Self::of_radii`]).
    pub lever_m: f64,
    /// Distance ℓ_j from j's centre to the contact point (m): ℓ_i for equal spheres.
    pub lever_j_m: f64,
}

impl PairKinematics {
    /// Kinematics of a touching pair of equal spheres from the separation r_ij = x_i − x_j
    /// (minimum image), relative velocity v_ij = v_i − v_j and the spins; no contact test and no
    /// branch (the SIMD batch runs it; [`super::ContactLaw::kinematics`] tests for contact).
    ///
    /// The sliding and rolling definitions are objective: a rigidly co-rotating pair has w = 0,
    /// Ω_t = 0 and u_t = 0 exactly with ℓ = d/2 (u_t = −δ Ω × n with ℓ = R, physics.md §3); pure
    /// rolling of i on a fixed j has u_t = 0, w ≠ 0.
    #[inline(always)]
    pub fn of(r_ij: Vec3, v_ij: Vec3, omega_i: Vec3, omega_j: Vec3, grain_radius_m: f64, lever_arm: LeverArm) -> Self {
        let d = fdot(&r_ij, &r_ij).sqrt();
        // One division (1/d), not one per component.
        let n = r_ij * (1.0 / d);
        let overlap_m = 2.0 * grain_radius_m - d;
        let lever_m = if lever_arm == LeverArm::HalfDistance { 0.5 * d } else { grain_radius_m };
        let u = faxpy(&fcross(&(omega_i + omega_j), &n), -lever_m, &v_ij);
        let slip_m_s = faxpy(&n, -fdot(&u, &n), &u);
        let rel_spin = omega_i - omega_j;
        Self {
            n,
            overlap_m,
            approach_rate_m_s: -fdot(&v_ij, &n),
            slip_m_s,
            rolling_m_s: fcross(&rel_spin, &n) * (0.5 * grain_radius_m),
            twist_rate_rad_s: fdot(&rel_spin, &n),
            lever_m,
            lever_j_m: lever_m,
        }
    }

    /// As [`Self::of`] for spheres of radii R_i and R_j (a monomer projectile of a few grain
    /// radii: [P §3.3] on RBU12b): δ = R_i + R_j − d; the contact point sits ℓ_i = R_i − δ/2 from
    /// i and ℓ_j = R_j − δ/2 from j (ℓ_i + ℓ_j = d; the LAMMPS `granular` convention; R_i and R_j
    /// with [`LeverArm::GrainRadius`]), so u = v_ij − (ℓ_i ω_i + ℓ_j ω_j) × n; the rolling
    /// velocity uses R_red = R_i R_j/(R_i + R_j) (physics.md §3). For R_i = R_j these are the
    /// formulas of [`Self::of`] (its arithmetic is kept apart so the equal-sphere kernel keeps its
    /// bits). Call it only for touching pairs.
    #[inline]
    pub fn of_radii(r_ij: Vec3, v_ij: Vec3, omega_i: Vec3, omega_j: Vec3, radius_i_m: f64, radius_j_m: f64, lever_arm: LeverArm) -> Self {
        let d = fdot(&r_ij, &r_ij).sqrt();
        let n = r_ij * (1.0 / d);
        let overlap_m = radius_i_m + radius_j_m - d;
        let (lever_i, lever_j) = match lever_arm {
            LeverArm::HalfDistance => (radius_i_m - 0.5 * overlap_m, radius_j_m - 0.5 * overlap_m),
            LeverArm::GrainRadius => (radius_i_m, radius_j_m),
        };
        let u = v_ij - fcross(&(omega_i * lever_i + omega_j * lever_j), &n);
        let slip_m_s = faxpy(&n, -fdot(&u, &n), &u);
        let rel_spin = omega_i - omega_j;
        let reduced_radius_m = radius_i_m * radius_j_m / (radius_i_m + radius_j_m);
        Self {
            n,
            overlap_m,
            approach_rate_m_s: -fdot(&v_ij, &n),
            slip_m_s,
            rolling_m_s: fcross(&rel_spin, &n) * reduced_radius_m,
            twist_rate_rad_s: fdot(&rel_spin, &n),
            lever_m: lever_i,
            lever_j_m: lever_j,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const R: f64 = 0.76e-6;

    #[test]
    fn rigid_corotation_gives_no_relative_motion() {
        // A pair rotating rigidly at Ω about z: v_i − v_j = Ω × r_ij, ω_i = ω_j = Ω.
        let omega = Vec3::new(0.0, 0.0, 1e6);
        let r = Vec3::new(2.0 * R - 4e-10, 0.0, 0.0);
        let k = PairKinematics::of(r, omega.cross(&r), omega, omega, R, LeverArm::HalfDistance);
        assert!(k.slip_m_s.norm() <= 1e-15 * omega.norm() * R);
        // With ℓ = R: u_t = −δ Ω × n (physics.md §3).
        let k = PairKinematics::of(r, omega.cross(&r), omega, omega, R, LeverArm::GrainRadius);
        assert!((k.slip_m_s.norm() / (4e-10 * 1e6) - 1.0).abs() < 1e-6);
        assert_eq!(k.rolling_m_s, Vec3::zeros());
        assert_eq!(k.twist_rate_rad_s, 0.0);
        assert!(k.approach_rate_m_s.abs() < 1e-18);
    }

    #[test]
    fn pure_rolling_has_no_slip() {
        // i rolls on a fixed j: contact point of i at rest, v_i = ω_i × (R n).
        let n = Vec3::new(1.0, 0.0, 0.0);
        let omega_i = Vec3::new(0.0, 0.0, 1e5);
        let v_i = omega_i.cross(&(n * R));
        let k = PairKinematics::of(n * (2.0 * R - 1e-10), v_i, omega_i, Vec3::zeros(), R, LeverArm::GrainRadius);
        assert!(k.slip_m_s.norm() < 1e-12 * v_i.norm());
        assert!(k.rolling_m_s.norm() > 0.0);
    }
}
