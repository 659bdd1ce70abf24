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
