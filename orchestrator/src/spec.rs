//! Study definitions: TOML files in `sweeps/` → a validated grid of impacts.
//!
//! A study is one target (built once and cached), a grid of projectile sizes N_p × speeds v, and a
//! number of impacts per cell, impact k hitting the surface at `grid.shifts_m[k]` from the centre
//! (the paper's shifted impact points, §2.2) with seed `run.seed + k`. `[[cells]]` tables raise the
//! number of impacts of sub-grids (error-estimate cells, the Fig. 10 energy-spectrum cells).
//!
//! Parsing is two-stage, as in ripgrep: `Raw*` structs mirror the file (serde,
//! `deny_unknown_fields`), then [`Spec::from_toml`] checks every value and builds [`Spec`]. Any
//! problem is one [`InputError::Spec`] line naming the key and the value. Everything the engine
//! would refuse (speeds, time step, step count, projectile sizes, target size and filling) is
//! refused here with the engine's own limit functions, before `sweep run` creates anything.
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
//! order = "grid"        # or "coarse-first" ([`Order`])
//! [[cells]]
//! np = [20]
//! v_m_s = [50]
//! impacts = 3
//! spectrum = true
//! ```

use crate::error::InputError;
use serde::Deserialize;
use std::path::{Path, PathBuf};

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

/// `[slurm]`: settings of the SLURM backend. Every key is optional; command-line options of
/// `sweep run` override the first five. None of them is part of a job's identity.
///
/// ```toml
/// [slurm]
/// partition = "compute"          # sbatch --partition
/// account = "proj42"             # sbatch --account
/// time_limit_s = 7200            # sbatch --time (whole minutes)
/// max_running = 16               # the %K of --array=0-(M-1)%K
/// sbatch_args = ["--qos=normal", "--mem-per-cpu=2G"]
/// signal_before_s = 300          # --signal=B:USR1@300: checkpoint 5 min before the limit
/// max_array_size = 1000          # tasks per array (≤ the cluster's MaxArraySize)
/// shared_dir = "/scratch/me/impact"   # runs/, cache/, slurm/ on the shared filesystem
/// poll_s = 10                    # how often the run directories are looked at
/// lost_after_s = 60              # a task gone from squeue without an exit record is lost after this
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmSpec {
    /// Partition (or comma-separated partitions); the cluster's default if unset.
    pub partition: Option<String>,
    /// Account to charge; the user's default if unset.
    pub account: Option<String>,
    /// Time limit of each array task (s), a whole number of minutes; the partition's if unset.
    pub time_limit_s: Option<u64>,
    /// Array tasks running at once (`%K`); unlimited (the cluster decides) if unset.
    pub max_running: Option<u32>,
    /// Further `sbatch` arguments, verbatim.
    pub sbatch_args: Vec<String>,
    /// Seconds before the time limit at which the worker gets SIGUSR1 (checkpoint, exit 75,
    /// resubmitted with `--resume`); 0 sends no signal. `None`: [`DEFAULT_SIGNAL_BEFORE_S`], or
    /// half the time limit if that is shorter.
    pub signal_before_s: Option<u64>,
    /// Largest array submitted at once, and the most tasks kept in the queue; `None`: 1000,
    /// or less if the cluster's `MaxArraySize` is smaller.
    pub max_array_size: Option<u32>,
    /// Absolute directory on the cluster's shared filesystem for `runs/`, `cache/` and `slurm/`;
    /// default: next to the database.
    pub shared_dir: Option<PathBuf>,
    /// Interval between looks at the run directories (s); `squeue` is asked at most twice per
    /// `lost_after_s`.
    pub poll_s: f64,
    /// How long a task may be missing from `squeue` without an exit record before it counts as
    /// lost (s); covers the attribute caching of network filesystems.
    pub lost_after_s: f64,
}

impl Default for SlurmSpec {
    fn default() -> Self {
        SlurmSpec {
            partition: None,
            account: None,
            time_limit_s: None,
            max_running: None,
            sbatch_args: Vec::new(),
            signal_before_s: None,
            max_array_size: None,
            shared_dir: None,
            poll_s: 10.0,
            lost_after_s: 60.0,
        }
    }
}

/// Default warning time of `--signal=B:USR1@T` (s): the signal arrives only to within ±30 s,
/// and the engine needs a few seconds for its checkpoint.
pub const DEFAULT_SIGNAL_BEFORE_S: u64 = 300;

/// Largest `T` of `sbatch --signal=…@T` (a 16-bit field in SLURM).
pub const MAX_SIGNAL_BEFORE_S: u64 = 65_535;

/// sbatch options that sweep sets itself, with the key to use instead (refused in `sbatch_args`).
const SBATCH_OWN_OPTIONS: &[(&str, &str)] = &[
    ("--array", "each submission's array is sweep's"),
    ("-a", "each submission's array is sweep's"),
    ("--output", "sweep writes the task logs under slurm/"),
    ("-o", "sweep writes the task logs under slurm/"),
    ("--error", "sweep writes the task logs under slurm/"),
    ("-e", "sweep writes the task logs under slurm/"),
    ("--open-mode", "sweep appends to the task logs"),
    ("--chdir", "sweep runs each task in its submission directory"),
    ("-D", "sweep runs each task in its submission directory"),
    ("--parsable", "sweep reads the job id itself"),
    ("--quiet", "it hides the job id that sweep reads"),
    ("-Q", "it hides the job id that sweep reads"),
    ("--wait", "sweep follows the tasks itself"),
    ("-W", "sweep follows the tasks itself"),
    ("--test-only", "sweep submits for real"),
    ("--wrap", "sweep writes the batch script"),
    ("--partition", "use slurm.partition or --partition"),
    ("-p", "use slurm.partition or --partition"),
    ("--account", "use slurm.account or --account"),
    ("-A", "use slurm.account or --account"),
    ("--time", "use slurm.time_limit_s or --time-limit-s"),
    ("-t", "use slurm.time_limit_s or --time-limit-s"),
    ("--signal", "use slurm.signal_before_s"),
    ("--cpus-per-task", "it is run.threads_per_job"),
    ("-c", "it is run.threads_per_job"),
    ("--requeue", "sweep resubmits interrupted and lost tasks itself"),
    ("--no-requeue", "sweep resubmits interrupted and lost tasks itself"),
];

/// Checks a partition name (or a comma-separated list); `key` names the option in the message.
pub fn check_slurm_partition(key: &str, value: &str) -> Result<String, String> {
    let ok = !value.is_empty()
        && value.split(',').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)));
    if ok { Ok(value.to_string()) } else { Err(format!("{key} = {value:?}: must be a SLURM partition name (letters, digits, '_', '-', '.'; several separated by ',')")) }
}

/// Checks an account name.
pub fn check_slurm_account(key: &str, value: &str) -> Result<String, String> {
    let ok = !value.is_empty() && value.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if ok { Ok(value.to_string()) } else { Err(format!("{key} = {value:?}: must be a SLURM account name (letters, digits, '_', '-', '.')")) }
}

/// Checks a time limit in seconds: SLURM counts whole minutes.
pub fn check_slurm_time_limit(key: &str, value: u64) -> Result<u64, String> {
    if value == 0 {
        Err(format!("{key} = 0: must be ≥ 60 s (SLURM's 0 would mean no limit; leave it out instead)"))
    } else if value % 60 != 0 {
        Err(format!("{key} = {value}: SLURM time limits are whole minutes; give a multiple of 60 s"))
    } else {
        Ok(value)
    }
}

/// Checks the concurrency cap `%K`.
pub fn check_slurm_max_running(key: &str, value: u32) -> Result<u32, String> {
    if value == 0 { Err(format!("{key} = 0: must be ≥ 1 array task at a time")) } else { Ok(value) }
}

/// Checks extra sbatch arguments: non-empty, and none of the options sweep sets itself.
pub fn check_sbatch_args(key: &str, args: &[String]) -> Result<Vec<String>, String> {
    for (i, a) in args.iter().enumerate() {
        if a.trim().is_empty() {
            return Err(format!("{key}[{i}] = {a:?}: an empty argument"));
        }
        let name = a.split('=').next().unwrap_or(a);
        // Short options may carry their value glued on (-p debug, -pdebug).
        let own = SBATCH_OWN_OPTIONS.iter().find(|(o, _)| {
            name == *o || (o.len() == 2 && !a.starts_with("--") && a.starts_with(o) && a.len() > 2)
        });
        if let Some((o, why)) = own {
            return Err(format!("{key}[{i}] = {a:?}: sweep sets {o} itself ({why})"));
        }
    }
    Ok(args.to_vec())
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
}

impl Default for FitSpec {
    fn default() -> Self {
        FitSpec { np_split: 100, bootstrap: 1000, seed: 2017 }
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
        let raw: RawSpec = toml::from_str(text).map_err(|e| err(toml_error_line(text, &e)))?;
        validate(raw, path, text).map_err(err)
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
        if self.order == Order::CoarseFirst {
            // A stable sort: ties stay in grid order.
            grid.sort_by_key(|imp| {
                let c = &self.cells[imp.cell];
                (imp.index, c.table.unwrap_or(usize::MAX), std::cmp::Reverse(coarseness(c.grid_index)))
            });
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

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpec {
    name: String,
    #[serde(default)]
    description: String,
    target: RawTarget,
    run: RawRun,
    grid: RawGrid,
    #[serde(default)]
    cells: Vec<RawCells>,
    #[serde(default)]
    snapshots: Vec<RawSnapshots>,
    #[serde(default)]
    monomers: Vec<RawMonomers>,
    #[serde(default)]
    fit: RawFit,
    #[serde(default)]
    slurm: RawSlurm,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSlurm {
    partition: Option<String>,
    account: Option<String>,
    time_limit_s: Option<u64>,
    max_running: Option<u32>,
    #[serde(default)]
    sbatch_args: Vec<String>,
    signal_before_s: Option<u64>,
    max_array_size: Option<u32>,
    shared_dir: Option<PathBuf>,
    poll_s: Option<f64>,
    lost_after_s: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTarget {
    side_m: f64,
    height_m: Option<f64>,
    filling: f64,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default)]
    extra_args: Vec<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRun {
    dt_s: f64,
    steps: Option<u64>,
    duration_s: Option<f64>,
    checkpoint_every: Option<u64>,
    #[serde(default = "one")]
    seed: u64,
    #[serde(default)]
    extra_args: Vec<String>,
    #[serde(default = "one_u32")]
    threads_per_job: u32,
    threads_flag: Option<String>,
    #[serde(default = "three")]
    max_attempts: u32,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGrid {
    v_m_s: Vec<f64>,
    np: Vec<u32>,
    #[serde(default = "one_u32")]
    impacts: u32,
    shifts_m: Option<Vec<[f64; 2]>>,
    order: Option<Order>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCells {
    np: Option<Vec<u32>>,
    v_m_s: Option<Vec<f64>>,
    impacts: Option<u32>,
    #[serde(default)]
    spectrum: bool,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSnapshots {
    np: u32,
    v_m_s: f64,
    #[serde(default)]
    impact: u32,
    times_s: Vec<f64>,
    extra_args: Option<Vec<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMonomers {
    radius_factor: f64,
    v_m_s: Vec<f64>,
    impacts: Option<u32>,
    #[serde(default)]
    extra_args: Vec<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFit {
    np_split: Option<u32>,
    bootstrap: Option<u32>,
    seed: Option<u64>,
}

fn one() -> u64 {
    1
}
fn one_u32() -> u32 {
    1
}
fn three() -> u32 {
    3
}

/// `key = value: must be …` for a float that must be finite and > 0.
fn positive(key: &str, x: f64, unit: &str) -> Result<f64, String> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(format!("{key} = {x}: must be a finite number > 0 ({unit})"))
    }
}

fn validate(raw: RawSpec, path: &Path, text: &str) -> Result<Spec, String> {
    let name_ok = !raw.name.is_empty()
        && raw.name.len() <= 64
        && raw.name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.')
        && !raw.name.starts_with('.');
    if !name_ok {
        return Err(format!(
            "name = {:?}: must be 1–64 characters of letters, digits, '_', '-', '.' (it names the database file)",
            raw.name
        ));
    }

    // Target.
    let t = raw.target;
    let side_m = positive("target.side_m", t.side_m, "m")?;
    let height_m = positive("target.height_m", t.height_m.unwrap_or(side_m), "m")?;
    check_target_limits(side_m, height_m, t.filling)?;
    let target = TargetSpec { side_m, height_m, filling: t.filling, seed: t.seed, extra_args: t.extra_args };

    // Run.
    let r = raw.run;
    let dt_s = positive("run.dt_s", r.dt_s, "s")?;
    let steps = match (r.steps, r.duration_s) {
        (Some(_), Some(_)) => return Err("run: give either steps or duration_s, not both".into()),
        (None, None) => return Err("run: give the run length as steps or duration_s".into()),
        (Some(0), None) => return Err("run.steps = 0: must be ≥ 1".into()),
        (Some(n), None) => n,
        (None, Some(d)) => {
            let d = positive("run.duration_s", d, "s")?;
            let n = (d / dt_s).round();
            if n < 1.0 {
                return Err(format!("run.duration_s = {d}: shorter than one time step dt_s = {dt_s}"));
            }
            n as u64
        }
    };
    if let Err(e) = engine::limits::check_steps("steps", steps) {
        let key = r.duration_s.map_or(format!("run.steps = {steps}"), |d| format!("run.duration_s = {d} ({steps} steps of {dt_s} s)"));
        return Err(format!("{key}: {}", e.reason));
    }
    let checkpoint_every = r.checkpoint_every.unwrap_or((steps / 20).max(1));
    if checkpoint_every == 0 {
        return Err("run.checkpoint_every = 0: must be ≥ 1 step".into());
    }
    if r.threads_per_job == 0 {
        return Err("run.threads_per_job = 0: must be ≥ 1".into());
    }
    if r.max_attempts == 0 {
        return Err("run.max_attempts = 0: must be ≥ 1".into());
    }
    if let Some(f) = &r.threads_flag {
        if !f.starts_with('-') {
            return Err(format!("run.threads_flag = {f:?}: must be an option such as \"--threads\""));
        }
    }
    let run = RunSpec {
        dt_s,
        steps,
        checkpoint_every,
        seed: r.seed,
        extra_args: r.extra_args,
        threads_per_job: r.threads_per_job,
        threads_flag: r.threads_flag,
        max_attempts: r.max_attempts,
    };

    // Grid.
    let g = raw.grid;
    if g.v_m_s.is_empty() {
        return Err("grid.v_m_s = []: give at least one speed".into());
    }
    if g.np.is_empty() {
        return Err("grid.np = []: give at least one projectile size".into());
    }
    for (i, &v) in g.v_m_s.iter().enumerate() {
        positive(&format!("grid.v_m_s[{i}]"), v, "m/s")?;
        if g.v_m_s[..i].contains(&v) {
            return Err(format!("grid.v_m_s[{i}] = {v}: listed twice"));
        }
    }
    for (i, &np) in g.np.iter().enumerate() {
        if np < 1 {
            return Err(format!("grid.np[{i}] = {np}: a projectile has at least 1 grain"));
        }
        if g.np[..i].contains(&np) {
            return Err(format!("grid.np[{i}] = {np}: listed twice"));
        }
    }
    check_impact_limits(side_m, dt_s, &g.v_m_s, &g.np)?;
    let shifts_m = g.shifts_m.unwrap_or_else(|| vec![[0.0, 0.0]]);
    if shifts_m.is_empty() {
        return Err("grid.shifts_m = []: give at least one impact point, e.g. [[0.0, 0.0]]".into());
    }
    for (i, s) in shifts_m.iter().enumerate() {
        for (j, &x) in s.iter().enumerate() {
            if !x.is_finite() || x.abs() >= side_m / 2.0 {
                return Err(format!(
                    "grid.shifts_m[{i}][{j}] = {x}: must be finite and smaller in size than half the box side ({} m)",
                    side_m / 2.0
                ));
            }
        }
    }
    let check_impacts = |key: &str, n: u32| -> Result<u32, String> {
        if n == 0 {
            Err(format!("{key} = 0: a cell has at least 1 impact"))
        } else if n as usize > shifts_m.len() {
            Err(format!("{key} = {n}: more impacts than impact points in grid.shifts_m ({})", shifts_m.len()))
        } else {
            Ok(n)
        }
    };
    let base_impacts = check_impacts("grid.impacts", g.impacts)?;
    let mut cells = Vec::new();
    for (a, &v) in g.v_m_s.iter().enumerate() {
        for (b, &np) in g.np.iter().enumerate() {
            cells.push(Cell { np, v_m_s: v, impacts: base_impacts, spectrum: false, table: None, grid_index: [a, b] });
        }
    }
    for (k, c) in raw.cells.iter().enumerate() {
        if let Some(list) = &c.np {
            for (i, np) in list.iter().enumerate() {
                if !g.np.contains(np) {
                    return Err(format!("cells[{k}].np[{i}] = {np}: not in grid.np"));
                }
            }
        }
        if let Some(list) = &c.v_m_s {
            for (i, v) in list.iter().enumerate() {
                if !g.v_m_s.contains(v) {
                    return Err(format!("cells[{k}].v_m_s[{i}] = {v}: not in grid.v_m_s"));
                }
            }
        }
        let impacts = c.impacts.map(|n| check_impacts(&format!("cells[{k}].impacts"), n)).transpose()?;
        for cell in cells.iter_mut() {
            let np_hit = c.np.as_ref().is_none_or(|l| l.contains(&cell.np));
            let v_hit = c.v_m_s.as_ref().is_none_or(|l| l.contains(&cell.v_m_s));
            if np_hit && v_hit {
                // Overlapping tables: the larger number of impacts wins, spectrum flags add up.
                if let Some(n) = impacts {
                    cell.impacts = cell.impacts.max(n);
                }
                cell.spectrum |= c.spectrum;
                cell.table.get_or_insert(k);
            }
        }
    }

    let snapshots = raw
        .snapshots
        .into_iter()
        .enumerate()
        .map(|(k, t)| validate_snapshots(k, t, &cells, &run))
        .collect::<Result<Vec<_>, _>>()?;
    let monomers = raw
        .monomers
        .into_iter()
        .enumerate()
        .map(|(k, t)| validate_monomers(k, t, &run, shifts_m.len()))
        .collect::<Result<Vec<_>, _>>()?;

    // Fit.
    let d = FitSpec::default();
    let fit = FitSpec {
        np_split: raw.fit.np_split.unwrap_or(d.np_split),
        bootstrap: raw.fit.bootstrap.unwrap_or(d.bootstrap),
        seed: raw.fit.seed.unwrap_or(d.seed),
    };
    if fit.np_split < 2 {
        return Err(format!("fit.np_split = {}: must be ≥ 2", fit.np_split));
    }
    if fit.bootstrap < 100 {
        return Err(format!("fit.bootstrap = {}: use at least 100 replicates for a 95 % interval", fit.bootstrap));
    }

    let slurm = validate_slurm(raw.slurm)?;

    Ok(Spec {
        name: raw.name,
        description: raw.description,
        source_path: path.to_path_buf(),
        source_text: text.to_string(),
        target,
        run,
        fit,
        shifts_m,
        cells,
        order: g.order.unwrap_or(Order::Grid),
        snapshots,
        monomers,
        slurm,
    })
}

/// `[[monomers]]` table `k`: a radius in (1, 10] grain radii, speeds the engine accepts (and the
/// run's time step resolves), impacts that the impact points cover, reference mode.
fn validate_monomers(k: usize, t: RawMonomers, run: &RunSpec, shifts: usize) -> Result<Monomers, String> {
    let f = t.radius_factor;
    engine::limits::check_monomer_radius("radius_factor", f).map_err(|e| format!("monomers[{k}].radius_factor = {f}: {}", e.reason))?;
    if t.v_m_s.is_empty() {
        return Err(format!("monomers[{k}].v_m_s = []: give at least one speed (m/s)"));
    }
    let m = material();
    for (i, &v) in t.v_m_s.iter().enumerate() {
        engine::limits::check_speed(&m, v).map_err(|e| format!("monomers[{k}].v_m_s[{i}] = {v}: {}", e.reason))?;
        engine::limits::check_time_step(&m, v, run.dt_s).map_err(|e| format!("monomers[{k}].v_m_s[{i}] = {v}: {}", e.reason))?;
        if t.v_m_s[..i].contains(&v) {
            return Err(format!("monomers[{k}].v_m_s[{i}] = {v}: listed twice"));
        }
    }
    let impacts = t.impacts.unwrap_or(1);
    if impacts == 0 || impacts as usize > shifts {
        return Err(format!("monomers[{k}].impacts = {impacts}: must lie in 1..={shifts} (one impact point each in grid.shifts_m)"));
    }
    for (i, a) in t.extra_args.iter().enumerate() {
        let name = a.split('=').next().unwrap_or(a);
        if ["--fast", "--early-stop", "--early-stop-options", "--sleep", "--sleep-options"].contains(&name) {
            return Err(format!("monomers[{k}].extra_args[{i}] = {a:?}: monomer runs are reference mode only (the early stop and sleeping grains read the equal-sphere contact graph)"));
        }
        if [MONOMER_FLAG, "--np", "--v"].contains(&name) {
            return Err(format!("monomers[{k}].extra_args[{i}] = {a:?}: sweep sets {name} itself"));
        }
    }
    Ok(Monomers { radius_factor: f, v_m_s: t.v_m_s, impacts, extra_args: t.extra_args })
}

/// `[[snapshots]]` table `k`: a cell of the grid, one of its impacts, times that are distinct
/// whole numbers of steps that the engine accepts, none the grid impact itself.
fn validate_snapshots(k: usize, t: RawSnapshots, cells: &[Cell], run: &RunSpec) -> Result<Snapshots, String> {
    let cell = cells.iter().find(|c| c.np == t.np && c.v_m_s == t.v_m_s).ok_or_else(|| {
        format!("snapshots[{k}]: np = {}, v_m_s = {} is not a cell of the grid (grid.np × grid.v_m_s)", t.np, t.v_m_s)
    })?;
    if t.impact >= cell.impacts {
        return Err(format!(
            "snapshots[{k}].impact = {}: the cell np = {}, v_m_s = {} has impacts 0–{}",
            t.impact,
            t.np,
            t.v_m_s,
            cell.impacts - 1
        ));
    }
    if t.times_s.is_empty() {
        return Err(format!("snapshots[{k}].times_s = []: give at least one time (s)"));
    }
    let extra_args = t.extra_args.unwrap_or_else(|| run.extra_args.clone());
    let mut steps = Vec::with_capacity(t.times_s.len());
    for (i, &time) in t.times_s.iter().enumerate() {
        let key = format!("snapshots[{k}].times_s[{i}]");
        positive(&key, time, "s")?;
        let n = (time / run.dt_s).round();
        if (n * run.dt_s - time).abs() > 1e-6 * time || n < 1.0 {
            return Err(format!("{key} = {time}: not a whole number of time steps dt_s = {}", run.dt_s));
        }
        let n = n as u64;
        if n == run.steps && extra_args == run.extra_args {
            return Err(format!("{key} = {time}: the grid impact itself (the run's {} steps with its extra_args)", run.steps));
        }
        if let Err(e) = engine::limits::check_steps("steps", n) {
            return Err(format!("{key} = {time} ({n} steps): {}", e.reason));
        }
        if steps.contains(&n) {
            return Err(format!("{key} = {time}: listed twice"));
        }
        steps.push(n);
    }
    Ok(Snapshots { np: t.np, v_m_s: t.v_m_s, impact: t.impact, steps, extra_args })
}

/// The grains of every study: the paper's silica [P §2.2]. None of the limits below depends on
/// the adhesion preset (an `--adhesion` in `extra_args`), only on the grains' size, mass and
/// elasticity.
fn material() -> engine::Material {
    engine::Material::silica()
}

/// Refuses a target that `impact target` refuses (`TargetSpec::validate` of the engine: side
/// and height of at least 8 grain radii, filling factor in (0, 0.5] as random sticky insertion
/// cannot go denser, at most `MAX_TARGET_GRAINS` grains), so that `sweep run` fails before it
/// creates anything instead of at the target build.
fn check_target_limits(side_m: f64, height_m: f64, filling: f64) -> Result<(), String> {
    let mut t = engine::scenes::target::TargetSpec::cube(side_m, 1);
    t.height_m = height_m;
    t.filling = filling;
    t.validate(&material()).map_err(|e| match e.field {
        "side" => format!("target.side_m = {side_m}: {}", e.reason),
        "height" => format!("target.height_m = {height_m}: {}", e.reason),
        "filling" => format!("target.filling = {filling}: {}", e.reason),
        _ => format!("target: {e}"),
    })
}

/// Refuses speeds, a time step and projectile sizes that `impact run` refuses, with the engine's
/// own functions (`engine::limits`): v up to the model's validity limit (≈ 497 m/s, physics.md
/// §4), dt at most a tenth of the Hertz contact time at the study's fastest impact (physics.md
/// §4), N_p in 1..=5000 and small enough for the periodic box.
fn check_impact_limits(side_m: f64, dt_s: f64, v_m_s: &[f64], np: &[u32]) -> Result<(), String> {
    use engine::limits;
    let m = material();
    for (i, &v) in v_m_s.iter().enumerate() {
        limits::check_speed(&m, v).map_err(|e| format!("grid.v_m_s[{i}] = {v}: {}", e.reason))?;
    }
    let v_max = v_m_s.iter().copied().fold(0.0, f64::max);
    limits::check_time_step(&m, v_max, dt_s).map_err(|e| format!("run.dt_s = {dt_s}: {}", e.reason))?;
    for (i, &n) in np.iter().enumerate() {
        let n = n as usize;
        limits::check_projectile_grains(n)
            .and_then(|()| limits::check_projectile_fits(&m, n, side_m))
            .map_err(|e| format!("grid.np[{i}] = {n}: {}", e.reason))?;
    }
    Ok(())
}

fn validate_slurm(r: RawSlurm) -> Result<SlurmSpec, String> {
    let d = SlurmSpec::default();
    let partition = r.partition.map(|p| check_slurm_partition("slurm.partition", &p)).transpose()?;
    let account = r.account.map(|a| check_slurm_account("slurm.account", &a)).transpose()?;
    let time_limit_s = r.time_limit_s.map(|t| check_slurm_time_limit("slurm.time_limit_s", t)).transpose()?;
    let max_running = r.max_running.map(|k| check_slurm_max_running("slurm.max_running", k)).transpose()?;
    let sbatch_args = check_sbatch_args("slurm.sbatch_args", &r.sbatch_args)?;
    let signal_before_s = r.signal_before_s;
    if let Some(s) = signal_before_s {
        if s > MAX_SIGNAL_BEFORE_S {
            return Err(format!("slurm.signal_before_s = {s}: SLURM allows at most {MAX_SIGNAL_BEFORE_S} s"));
        }
        if let Some(t) = time_limit_s.filter(|t| s >= *t) {
            return Err(format!("slurm.signal_before_s = {s}: must be shorter than slurm.time_limit_s = {t}"));
        }
    }
    if r.max_array_size == Some(0) {
        return Err("slurm.max_array_size = 0: must be ≥ 1 task".into());
    }
    if let Some(dir) = &r.shared_dir {
        if !dir.is_absolute() {
            return Err(format!(
                "slurm.shared_dir = {:?}: must be an absolute path (every node of the cluster uses it)",
                dir.display().to_string()
            ));
        }
    }
    let poll_s = positive("slurm.poll_s", r.poll_s.unwrap_or(d.poll_s), "s")?;
    if poll_s > 3600.0 {
        return Err(format!("slurm.poll_s = {poll_s}: at most 3600 s (an hour between looks)"));
    }
    let lost_after_s = r.lost_after_s.unwrap_or(d.lost_after_s);
    if !(lost_after_s.is_finite() && (0.0..=86_400.0).contains(&lost_after_s)) {
        return Err(format!("slurm.lost_after_s = {lost_after_s}: must be a number of seconds in [0, 86400]"));
    }
    Ok(SlurmSpec {
        partition,
        account,
        time_limit_s,
        max_running,
        sbatch_args,
        signal_before_s,
        max_array_size: r.max_array_size,
        shared_dir: r.shared_dir,
        poll_s,
        lost_after_s,
    })
}
