//! Scenes: the set-ups of the paper's simulations.
//!
//! - [`collide`]: head-on collision of two free grains (the two-grain validation, physics.md §7).

pub mod collide;
