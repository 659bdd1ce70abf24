//! # orchestrator — study grids of impacts, a SQLite job store and the paper's power laws
//!
//! The library half of the `sweep` binary. It holds everything with a typed error and no process
//! control of its own, so the tests can drive it directly:
//!
//! - [`spec`]: study definitions (TOML) → a validated grid of impacts (`sweeps/*.toml`).
//! - [`identity`]: canonical job and target parameters and their SHA-256 identities.
//! - [`store`]: the SQLite job store (sqlx, WAL, migrations, atomic claims, idempotent ingestion).
//! - [`rundir`]: the files of one run directory — the contract between the orchestrator and a
//!   worker on any backend (task, heartbeat, exit record, checkpoints, `result.json`).
//! - [`ingest`]: `result.json` (interfaces.md) → the observables stored per job.
//! - [`fit`]: log-log least squares (single and joint power laws), bootstrap intervals over cells
//!   and impacts, and the maximum-likelihood fit of the ejecta energy spectrum (physics.md §9–§10).
//! - [`forecast`]: the cost of a sweep's unfinished jobs from its finished ones (status, ETA).
//! - [`plot`]: the paper's Figs. 1, 3, 5, 6, 8, 9 and 10 as SVG and PNG.
//! - [`procs`]: liveness checks and signals for worker processes (no `unsafe`).
//! - [`report`]: REPORT.md and CSV exports of a study regenerated from its database (`sweep report`),
//!   with the paper's results side by side and the two-grain collisions of the engine.
//!
//! The binary (`src/main.rs`) adds the CLI, the backends and the run loop, with `anyhow`.
//! Units are SI everywhere and carried in names (`v_m_s`, `dt_s`, `volume_m3`).
#![warn(missing_docs)]

pub mod archive;
pub mod error;
pub mod fit;
pub mod forecast;
pub mod frame;
pub mod identity;
pub mod ingest;
pub mod plot;
pub mod procs;
pub mod report;
pub mod rundir;
pub mod spec;
pub mod store;

pub use error::InputError;

/// Milliseconds since the Unix epoch: the time stamp stored in the database and run files.
pub fn now_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis() as i64)
        .unwrap_or(0)
}
