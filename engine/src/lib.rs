//! # engine — one dust-aggregate impact into a porous silica bed
//!
//! A granular-mechanics (discrete element) engine that reimplements the model of Ringl & Urbassek
//! 2012 (CPC 183, 986) as used by Planes et al. 2017 (A&A), cited throughout as [P §x / Eq. n].
//! The physics and every observable are specified in `shared/spec/physics.md`.
//!
//! Architecture (one folder per concern):
//! - [`material`]: grain material (SI inputs) and derived constants (physics.md §1).
//! - [`contact`]: the contact law, split as the physics splits: normal elastic (Hertz), damping
//!   (viscoelastic), adhesion (constant force), sliding, rolling and twisting spring–sliders.
//!   Pure kernels over a shared contact geometry, with per-contact history.
//! - [`grains`], [`domain`]: struct-of-arrays particle store and the periodic-in-x,y box.
//! - [`neighbor`]: cell list + Verlet pair list with a skin; contact history survives rebuilds.
//! - [`integrate`]: velocity Verlet for translation and rotation (LAMMPS `nve/sphere`).
//! - [`pipeline`]: the step as explicit, timed phases; thread-count-independent results.
//! - [`sleep`]: quiescent grains leave the force and integration loops (fast mode).
//! - [`scenes`]: two-grain collisions, targets, projectiles, impact runs.
//! - [`io`]: LAMMPS text dumps and checkpoints.
//! - [`analysis`]: crater and ejecta observables (physics.md §9).
//! - [`limits`]: the parameter limits known before a run (speed, time step, steps, N_p), shared
//!   by `impact` and the orchestrator's study validation.
//!
//! Units: SI everywhere; names carry them (`dt_s`, `youngs_modulus_pa`).
#![warn(missing_docs)]

pub mod analysis;
pub mod contact;
pub mod domain;
pub mod error;
pub mod grains;
pub mod integrate;
pub mod io;
pub mod large_grain;
pub mod limits;
pub mod material;
pub mod neighbor;
pub mod pipeline;
pub mod scenes;
pub mod sleep;
pub mod union_find;

pub use error::{EngineError, ParamError};
pub use material::{AdhesionPreset, Material};

/// Version of the engine crate.
pub const ENGINE_VERSION: &str = env!("CARGO_PKG_VERSION");

/// Results compatibility version: bump whenever a change can alter simulated trajectories or
/// observables. Job and target caches are keyed by it, so old results are never reused wrongly.
/// 1: the engine of the paper grid's first runs (results/paper, 2026-12-13/14). 2 (2026-12-14):
/// the contact kernel with fused multiply-adds and one division per projection and cap (×1.1
/// per step; the same law to round-off: results/bench/kernel-diet-2026-12-14).
pub const COMPAT_VERSION: u32 = 2;
