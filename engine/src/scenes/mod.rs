//! Scenes: the set-ups of the paper's simulations.
//!
//! - [`collide`]: head-on collision of two free grains (the two-grain validation, physics.md §7).
//! - [`placement`] (algorithm S), [`aggregation`] (algorithm T), [`target`]: the porous target bed
//!   (physics.md §8).
//! - [`projectile`]: the aggregate projectile, cut from an independent realisation.
//! - [`impact`]: the run loop of one impact (checkpoints, signals, guards).
//! - [`settle`]: early termination once crater and ejecta have settled.
//! - [`snapshot`]: conversions between the grain store and dump snapshots.

pub mod aggregation;
pub mod collide;
pub mod impact;
pub mod placement;
pub mod projectile;
pub mod settle;
pub mod snapshot;
pub mod target;
