//! The contact law of Ringl & Urbassek 2012 as summarised in [P §2.2] (physics.md §2–§5).
//!
//! The law is split the way the physics splits, one small type per published equation:
//!
//! | family      | module        | equation                                   |
//! |-------------|---------------|--------------------------------------------|
//! | normal      | [`normal`]    | Hertz elasticity, [P Eq. 1] (δ^{3/2} part)  |
//! | damping     | [`damping`]   | viscoelastic, [P Eq. 1] (A δ̇ part)          |
//! | adhesion    | [`adhesion`]  | constant DMT-like force, [P Eq. 2]          |
//! | sliding     | [`sliding`]   | Mindlin spring capped at [P Eq. 3]          |
//! | rolling     | [`rolling`]   | spring capped at D_r, [P Eq. 4]             |
//! | twisting    | [`twisting`]  | spring capped at D_t, [P Eq. 5]             |
//!
//! [`geometry`] computes the shared kinematics of a pair once; [`law`] composes the families in
//! a fixed order (normal → damping → adhesion → sliding → rolling → twisting) into the loads on
//! both grains; [`history`] holds the per-contact spring state. A contact exists exactly while
//! the overlap δ > 0 ([P §2.2, §3.1]): there is no hysteresis, and its history is erased when
//! δ ≤ 0.

pub mod adhesion;
pub mod batch;
pub mod damping;
pub mod geometry;
pub mod history;
pub mod law;
pub mod normal;
pub mod rolling;
pub mod sliding;
pub mod twisting;

pub use batch::{ContactBatch, LANES};
pub use geometry::PairKinematics;
pub use history::ContactHistory;
pub use law::{ContactLaw, ContactOptions, LeverArm, PairEnergy, PairLoad};

/// 3-vector of f64 used throughout the contact kernels.
pub type Vec3 = nalgebra::Vector3<f64>;

// Fused multiply-adds: one rounding per a·b + c. The kernels use them for their dot and cross
// products and axpy updates, in one fixed form, so the scalar and the SIMD batch paths (the same
// source, [`law::ContactLaw::steady`]) give the same bits on every instruction set (an FMA is
// exactly rounded: hardware or libm, the same result).

/// a·b, fused.
#[inline(always)]
pub(crate) fn fdot(a: &Vec3, b: &Vec3) -> f64 {
    a.z.mul_add(b.z, a.y.mul_add(b.y, a.x * b.x))
}

/// a × b, fused.
#[inline(always)]
pub(crate) fn fcross(a: &Vec3, b: &Vec3) -> Vec3 {
    Vec3::new(a.y.mul_add(b.z, -(a.z * b.y)), a.z.mul_add(b.x, -(a.x * b.z)), a.x.mul_add(b.y, -(a.y * b.x)))
}

/// x s + y, fused.
#[inline(always)]
pub(crate) fn faxpy(x: &Vec3, s: f64, y: &Vec3) -> Vec3 {
    Vec3::new(x.x.mul_add(s, y.x), x.y.mul_add(s, y.y), x.z.mul_add(s, y.z))
}

/// `a` where `c`, else `b`, per component (a select, not a branch: the batch stays vectorised).
#[inline(always)]
pub(crate) fn select(c: bool, a: Vec3, b: Vec3) -> Vec3 {
    Vec3::new(if c { a.x } else { b.x }, if c { a.y } else { b.y }, if c { a.z } else { b.z })
}
