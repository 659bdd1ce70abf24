//! Integration tests of the orchestrator: one binary (one link) including every topic module.
//!
//! - `archive`: `sweep export` / `sweep import` — a sweep rebuilt from its archive in a fresh
//!   directory gives the same report files and archive byte for byte and runs only its
//!   unfinished jobs; bad archives give exit 2 with one line and no database; a report does not
//!   overwrite an archive holding finished jobs its database lacks.
//! - `spec`: study files parse to the expected grids; each kind of bad file gives its one-line
//!   error.
//! - `bad_input`: bad study files, options and databases (the engine's limits, foreign and empty
//!   files as `--db`) give exit 2 with one line and leave every file as it was.
//! - `identity`: job identities are stable (golden value) and sensitive to every parameter.
//! - `limits`: studies are refused exactly where the engine's limits (`engine::limits`) are, and
//!   the real `impact` binary refuses at the same values.
//! - `store`: atomic claims under concurrent claimers, idempotent ingestion, jobs shared by
//!   sweeps, refusal of databases that are not ours.
//! - `fit`: known exponents recovered within 0.02 with covering 95 % intervals, the coverage
//!   rate, the spectrum's U.
//! - `cli`: the `sweep` binary with the fake engine — bad input leaves nothing behind, retries
//!   within the budget, SIGKILL part-way then resume gives every job exactly once, reuse of done
//!   jobs across sweeps and databases, the outputs of status/results/fit/plot.
//! - `report`: `sweep report` — CSV rows and REPORT.md values parse back to the database, cells
//!   not run say "not yet run", regenerating gives the same bytes, the two-grain collisions run
//!   once and are then read from the database, bad input writes nothing; one real-engine check.
//! - `slurm`: the SLURM backend on the real one-node cluster of `scripts/slurm/start.sh` (job
//!   arrays, failed/cancelled/lost tasks resubmitted, re-attaching after the orchestrator died,
//!   the time-limit signal), its `[slurm]` options and bad input, the worker's attempt guard.

mod util;

mod archive;
mod bad_input;
mod cli;
mod fit;
mod identity;
mod limits;
mod report;
mod slurm;
mod spec;
mod spec_props;
mod store;
