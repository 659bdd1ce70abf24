//! Study definitions: TOML files in `sweeps/` → a validated grid of impacts.
//!
//! A study is one target (built once and cached), a grid of projectile sizes N_p × speeds v, and a
//! number of impacts per cell, impact k hitting the surface at `grid.shifts_m[k]` from the centre
//! (the paper's shifted impact points, §2.2) with seed `run.seed + k`. `[[cells]]` tables raise the
//! number of impacts of sub-grids (error-estimate cells, the Fig. 10 energy-spectrum cells).
//!
//! Parsing is two-stage, as in ripgrep: `Raw*` structs mirror the file (serde,
//! `deny_unknown_fields`), then [`Spec::from_toml`] checks every value and builds [`Spec`] (both
//! in `spec/validate.rs`; the `[slurm]` table and its checks, which `sweep run`'s options share,
//! in `spec/slurm.rs`). Any problem is one [`InputError::Spec`] line naming the key and the
//! value. Everything the engine would refuse (speeds, time step, step count, projectile sizes,
//! target size and filling) is refused here with the engine's own limit functions, before
//! `sweep run` creates anything.
//!
//! ```toml
//! name = "demo"
//! [target]
//! side_m = 30e-6        # periodic box side (m); height_m defaults to it
//! filling = 0.36
//! seed = 1
//! [run]
//! dt_s = 5e-11
//! steps = 100000        # or duration_s = 5e-6 (exactly one of the two)
//! checkpoint_every = 10000
//! [grid]
//! v_m_s = [10, 25, 50, 100]
//! np = [5, 10, 20, 50]
//! order = "grid"        # or "coarse-first", "cells-first" ([`Order`])
//! [[cells]]
//! np = [20]
//! v_m_s = [50]
//! impacts = 3
//! spectrum = true
//! ```

use crate::error::InputError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

mod slurm;
mod validate;
pub use slurm::{
    DEFAULT_SIGNAL_BEFORE_S, MAX_SIGNAL_BEFORE_S, SlurmSpec, check_sbatch_args, check_slurm_account, check_slurm_max_running,
    check_slurm_partition, check_slurm_time_limit,
};

/// The validated study.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Study name: the default database is `results/<name>.sqlite`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The file it was read from.
    pub source_path: PathBuf,
    /// The file's text, stored in the database with the sweep.
    pub source_text: String,
    /// The target every impact hits.
    pub target: TargetSpec,
    /// Settings shared by every `impact run`.
    pub run: RunSpec,
    /// Fit settings.
    pub fit: FitSpec,
    /// Impact-point offsets (x, y) from the box centre (m); impact k of a cell uses entry k.
    pub shifts_m: Vec<[f64; 2]>,
    /// The grid, in file order: for each v (outer), each N_p (inner).
    pub cells: Vec<Cell>,
    /// The order in which the impacts are queued (`grid.order`).
    pub order: Order,
    /// Snapshot runs (`[[snapshots]]`), queued right after the impact they replay.
    pub snapshots: Vec<Snapshots>,
    /// Monomer-projectile runs (`[[monomers]]`), queued before the grid.
    pub monomers: Vec<Monomers>,
    /// How `sweep run --backend slurm` submits the jobs (`[slurm]`; unused by the local backend).
    pub slurm: SlurmSpec,
}

/// The target: `impact target --side --height --filling --seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetSpec {
    /// Box side (m), periodic in x and y.
    pub side_m: f64,
    /// Box height (m).
    pub height_m: f64,
    /// Filling factor (volume fraction of grains).
    pub filling: f64,
    /// Seed of the target construction.
    pub seed: u64,
    /// Extra arguments for `impact target`, verbatim (part of the target identity).
    pub extra_args: Vec<String>,
}

/// Settings of `impact run` shared by the whole grid.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Time step (s).
    pub dt_s: f64,
    /// Number of steps (from `steps`, or `duration_s / dt_s` rounded).
    pub steps: u64,
    /// Checkpoint interval (steps); not part of the job identity.
    pub checkpoint_every: u64,
    /// Base seed: impact k of a cell runs with `seed + k`.
    pub seed: u64,
    /// Extra arguments for `impact run`, verbatim (part of the job identity).
    pub extra_args: Vec<String>,
    /// Engine threads per job (`RAYON_NUM_THREADS`); the default worker count is cores / this.
    pub threads_per_job: u32,
    /// If set, also pass the thread count to the engine with this flag (e.g. `--threads`).
    pub threads_flag: Option<String>,
    /// Attempts per job before it is marked failed (exit status 1 of the engine is retried).
    pub max_attempts: u32,
}

/// Settings of `sweep fit`.
#[derive(Debug, Clone, PartialEq)]
pub struct FitSpec {
    /// Regime boundary: "np<split" and "np>=split" (the paper's 100).
    pub np_split: u32,
    /// Bootstrap replicates for the 95 % intervals.
    pub bootstrap: u32,
    /// Seed of the bootstrap.
    pub seed: u64,
    /// Lower speed of the second set of fits, "v>=floor" (m/s): the same laws over the faster
    /// impacts only. The paper draws its exponents as lines "to guide the eye" [P Figs. 5, 6]
    /// and does not say over which speeds; our laws bend at low v (the local exponents of
    /// REPORT.md), so a fit's exponent depends on its range. The default, 25 m/s, is the paper's
    /// own boundary between growth and erosion [P §4.1, Fig. 9b, §5].
    pub speed_floor_m_s: f64,
}

impl Default for FitSpec {
    fn default() -> Self {
        FitSpec { np_split: 100, bootstrap: 1000, seed: 2017, speed_floor_m_s: 25.0 }
    }
}

/// The order in which `sweep run` claims the impacts (`grid.order`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Order {
    /// Cells in file order (v outer, N_p inner), each cell's impacts together (the default).
    Grid,
    /// For a study that takes several sessions: every cell's first impact before any second one;
    /// within a pass, the cells named by `[[cells]]` tables first (in table order), then the rest
    /// of the grid from coarse to fine (the cells on every 4th, then every 2nd index of both axes,
    /// then all), so that a study stopped early has results spread over the whole grid.
    CoarseFirst,
    /// Every impact of the cells named by `[[cells]]` tables first, pass by pass (each table
    /// cell's first impact in table order, then each one's second, …), then the rest of the grid
    /// as in `CoarseFirst`. For a study whose error estimate (the scatter over shifted impact
    /// points [P §2.2]) and pooled spectra [P §4.2] matter more, stopped early, than the grid's
    /// finest cells.
    CellsFirst,
}

/// One (N_p, v) cell of the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// Projectile size (grains).
    pub np: u32,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Number of impacts (shifted impact points).
    pub impacts: u32,
    /// Whether the cell's ejecta energies are pooled into an energy spectrum (Fig. 10).
    pub spectrum: bool,
    /// Index of the first `[[cells]]` table that names the cell (queue priority in `coarse-first`).
    pub table: Option<usize>,
    /// Indices of the cell's v and N_p in `grid.v_m_s` and `grid.np`.
    pub grid_index: [usize; 2],
}

/// One impact of the grid, before it gets its identity.
#[derive(Debug, Clone, PartialEq)]
pub struct Impact {
    /// Index into [`Spec::cells`] (0 for a monomer run, which is no cell of the grid).
    pub cell: usize,
    /// Index of the impact within its cell (0 = centre).
    pub index: u32,
    /// Projectile size (grains).
    pub np: u32,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Impact-point offset from the box centre (m).
    pub shift_m: [f64; 2],
    /// Seed of this impact.
    pub seed: u64,
    /// Whether the cell is an energy-spectrum cell.
    pub spectrum: bool,
    /// Number of steps: `run.steps`, or a snapshot's time over `run.dt_s`.
    pub steps: u64,
    /// Extra `impact run` arguments: `run.extra_args`, or a snapshot table's own.
    pub extra_args: Vec<String>,
    /// Snapshot of a grid impact ([`Snapshots`]): its state at an earlier time, not an impact of
    /// the grid (fits, plots and per-cell statistics leave it out).
    pub snapshot: bool,
}

impl Impact {
    /// Radius of a monomer projectile in grain radii ([`Monomers`]; from its `--monomer-radius`):
    /// not an impact of the grid either.
    pub fn monomer_radius(&self) -> Option<f64> {
        monomer_radius_of(&self.extra_args)
    }
}

/// `[[monomers]]`: impacts of one sphere of `radius_factor` grain radii instead of an aggregate,
/// at each of `v_m_s` (the earlier study the paper compares its craters and spectra with,
/// RBU12b: radius 3R, 10–30 m/s [P §3.3, §4.2]; physics.md §10 #40). Impact k uses the seed and
/// impact point of the grid's impact k. They run in reference mode (`impact run` refuses the
/// early stop and the sleeping grains for them): `extra_args` replaces `run.extra_args` and may
/// not name `--fast`, `--early-stop*` or `--sleep*`. Queued before the grid: a handful of runs
/// one report row waits for.
///
/// ```toml
/// [[monomers]]
/// radius_factor = 3
/// v_m_s = [10, 20, 30]
/// impacts = 1
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Monomers {
    /// Monomer radius in grain radii.
    pub radius_factor: f64,
    /// Speeds (m/s).
    pub v_m_s: Vec<f64>,
    /// Impacts per speed.
    pub impacts: u32,
    /// Extra `impact run` arguments (without `--monomer-radius`, which is added).
    pub extra_args: Vec<String>,
}

/// The `impact run` flag that makes the projectile one sphere.
pub const MONOMER_FLAG: &str = "--monomer-radius";

/// The monomer radius (in grain radii) that `impact run` arguments ask for, if any.
pub fn monomer_radius_of(extra_args: &[String]) -> Option<f64> {
    let at = extra_args.iter().position(|a| a == MONOMER_FLAG)?;
    extra_args.get(at + 1)?.parse().ok()
}

/// `[[snapshots]]`: one impact of a grid cell run again to each of `times_s`, so that its state at
/// those times is in the database (the paper's timeline, the compaction at 2 µs and the
/// compaction wave of the exemplary impact, [P §3.1, Figs. 1 and 3]; times beyond the run's end
/// give the same impact run longer, the paper's check of its run length [P §2.2]). The engine is deterministic,
/// so a run of t/Δt steps is exactly the first t of the grid impact with the same seed and impact
/// point; `extra_args` replaces `run.extra_args` (give `[]` to leave out `--fast`, whose early
/// stop would project the state instead of reaching it).
///
/// ```toml
/// [[snapshots]]
/// np = 50
/// v_m_s = 150
/// impact = 0                       # which impact of the cell (its seed and impact point)
/// times_s = [0.5e-6, 2e-6, 5e-6]
/// extra_args = []
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshots {
    /// Projectile size of the cell (grains).
    pub np: u32,
    /// Speed of the cell (m/s).
    pub v_m_s: f64,
    /// Index of the replayed impact within its cell.
    pub impact: u32,
    /// The times (s), each a whole number of steps.
    pub steps: Vec<u64>,
    /// Extra `impact run` arguments of these runs.
    pub extra_args: Vec<String>,
}

impl Spec {
    /// Reads and validates a study file.
    pub fn load(path: &Path) -> Result<Spec, InputError> {
        let text = std::fs::read_to_string(path).map_err(|e| InputError::Spec {
            path: path.display().to_string(),
            message: format!("cannot read the study file: {e}"),
        })?;
        Spec::from_toml(path, &text)
    }

    /// Parses and validates a study from its text; `path` is used in messages only.
    pub fn from_toml(path: &Path, text: &str) -> Result<Spec, InputError> {
        let err = |message: String| InputError::Spec { path: path.display().to_string(), message };
        let raw: validate::RawSpec = toml::from_str(text).map_err(|e| err(toml_error_line(text, &e)))?;
        validate::validate(raw, path, text).map_err(err)
    }

    /// Every impact of the study in queue order: the monomer runs ([`Monomers`]), then the grid
    /// ([`Order`]), each snapshot run right after the impact it replays (they are short, and they
    /// are what the timeline rows wait for).
    pub fn impacts(&self) -> Vec<Impact> {
        let mut out = self.monomer_impacts();
        out.extend(self.grid_impacts());
        out
    }

    /// The runs of `[[monomers]]`, table by table, speed by speed, impact by impact.
    fn monomer_impacts(&self) -> Vec<Impact> {
        let mut out = Vec::new();
        for m in &self.monomers {
            for &v in &m.v_m_s {
                for k in 0..m.impacts {
                    let mut extra_args = vec![MONOMER_FLAG.to_string(), m.radius_factor.to_string()];
                    extra_args.extend(m.extra_args.iter().cloned());
                    out.push(Impact {
                        cell: 0,
                        index: k,
                        np: 1,
                        v_m_s: v,
                        shift_m: self.shifts_m[k as usize],
                        seed: self.run.seed + u64::from(k),
                        spectrum: false,
                        steps: self.run.steps,
                        extra_args,
                        snapshot: false,
                    });
                }
            }
        }
        out
    }

    /// The grid's impacts and their snapshot runs, in queue order.
    fn grid_impacts(&self) -> Vec<Impact> {
        let mut grid = self.impacts_in_grid_order();
        // Stable sorts: ties stay in grid order.
        let pass_key = |imp: &Impact| {
            let c = &self.cells[imp.cell];
            (imp.index, c.table.unwrap_or(usize::MAX), std::cmp::Reverse(coarseness(c.grid_index)))
        };
        match self.order {
            Order::Grid => {}
            Order::CoarseFirst => grid.sort_by_key(pass_key),
            Order::CellsFirst => grid.sort_by_key(|imp| (self.cells[imp.cell].table.is_none(), pass_key(imp))),
        }
        let mut out = Vec::with_capacity(grid.len());
        for imp in grid {
            let replays: Vec<Impact> = self
                .snapshots
                .iter()
                .filter(|s| s.np == imp.np && s.v_m_s == imp.v_m_s && s.impact == imp.index)
                .flat_map(|s| {
                    s.steps.iter().map(|&steps| Impact {
                        steps,
                        extra_args: s.extra_args.clone(),
                        snapshot: true,
                        spectrum: false,
                        ..imp.clone()
                    })
                })
                .collect();
            out.push(imp);
            out.extend(replays);
        }
        out
    }

    /// Every impact of the grid, in grid order (cells in file order, impacts by index).
    fn impacts_in_grid_order(&self) -> Vec<Impact> {
        let mut out = Vec::new();
        for (ci, c) in self.cells.iter().enumerate() {
            for k in 0..c.impacts {
                out.push(Impact {
                    cell: ci,
                    index: k,
                    np: c.np,
                    v_m_s: c.v_m_s,
                    shift_m: self.shifts_m[k as usize],
                    seed: self.run.seed + u64::from(k),
                    spectrum: c.spectrum,
                    steps: self.run.steps,
                    extra_args: self.run.extra_args.clone(),
                    snapshot: false,
                });
            }
        }
        out
    }
}

/// The coarsest lattice a grid index pair lies on: 2 for every 4th index of both axes, 1 for
/// every 2nd, 0 otherwise (index 0 lies on all).
fn coarseness([a, b]: [usize; 2]) -> u32 {
    let level = |i: usize| if i == 0 { 2 } else { i.trailing_zeros().min(2) };
    level(a).min(level(b))
}

/// One line from a TOML error: "line L, column C: message".
fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let msg = e.message().replace('\n', " ");
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let col = before.rfind('\n').map_or(before.len(), |i| before.len() - i - 1) + 1;
            format!("line {line}, column {col}: {}", msg.trim())
        }
        None => msg.trim().to_string(),
    }
}
