//! Raw command-line arguments, exactly as parsed (clap derive). They are checked and resolved
//! into a configuration in `config.rs`, after all parsing, as ripgrep does with its low/high args.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// `sweep`: a whole study grid of impacts.
#[derive(Debug, Parser)]
#[command(
    name = "sweep",
    version,
    about = "Runs a study grid of impacts with the `impact` engine, stores every observable in SQLite and fits the paper's power laws"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run a study, or resume it: finished jobs are not run again, interrupted ones continue from
    /// their checkpoints. Ends with the table of fitted exponents and the path of the plots.
    Run(RunArgs),
    /// Job counts (total, done, running, pending, failed) and attempts of a sweep.
    Status(StatusArgs),
    /// Fit the power laws (volume, depth, radius, aspect ratio, yield against E, v, N_p, and the
    /// joint forms) with 95 % intervals (cell bootstrap, at least the least-squares t interval),
    /// and store them in the database.
    Fit(FitArgs),
    /// One row per job with every observable.
    Results(ResultsArgs),
    /// Figures like the paper's Figs. 1, 3, 5, 6, 8, 9 and 10, as SVG and PNG.
    Plot(PlotArgs),
    /// Regenerate REPORT.md and CSV exports from the database alone: every quantitative result of
    /// the paper beside ours with a verdict, the fits, Table 1, U, the two-grain collisions
    /// (run with `impact collide` and stored when missing), the model choices, the figures.
    Report(ReportArgs),
    /// Analyse the finished runs of a sweep again with the given engine (`impact reanalyze` on
    /// each run directory, then the stored result replaced), without running any trajectory:
    /// for observables the engine learnt after the runs finished.
    Reanalyze(ReanalyzeArgs),
    /// Write a sweep's archive (JSON Lines, tens of kB per finished job): the study, its targets,
    /// every job of the grid and each finished job's whole result.json. Commit or copy it: the
    /// database and run directories live on one machine, the archive outlives it.
    Export(ExportArgs),
    /// Rebuild a sweep in a database from its archive (`sweep export`, or the archive/ folder of
    /// `sweep report`): finished jobs done with their stored results, the others pending. `sweep report`
    /// regenerates the same report from it; `sweep run` goes on with the jobs that are left.
    Import(ImportArgs),
    /// Validate a study file and list its jobs with their identities, without running anything.
    Plan(PlanArgs),
    /// Internal: run one task of a run directory (used by the backends; not for users).
    #[command(hide = true)]
    Worker(WorkerArgs),
}

/// Where jobs run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendKind {
    /// Worker processes on this machine.
    Local,
    /// SLURM job arrays (`sbatch --array`), one `sweep worker` per array task.
    Slurm,
}

/// `sweep run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The study file (TOML), e.g. sweeps/demo.toml.
    pub spec: PathBuf,
    /// Database file [default: results/<name>.sqlite]; run directories, the target cache and
    /// plots go next to it (runs/, cache/, plots/).
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Concurrent jobs [default: available cores / threads per job].
    #[arg(long, allow_negative_numbers = true)]
    pub workers: Option<usize>,
    /// Engine threads per job (RAYON_NUM_THREADS) [default: run.threads_per_job of the study].
    #[arg(long, allow_negative_numbers = true)]
    pub threads_per_job: Option<u32>,
    /// Where jobs run.
    #[arg(long, value_enum, default_value = "local")]
    pub backend: BackendKind,
    /// The engine binary [default: $SWEEP_IMPACT_BIN, else `impact` next to `sweep`].
    #[arg(long)]
    pub impact_bin: Option<PathBuf>,
    /// Give failed jobs a fresh retry budget.
    #[arg(long)]
    pub retry_failed: bool,
    /// Run a sweep that has finished jobs of another engine compat version with this engine: its
    /// jobs (new identities) start over; the finished ones stay in the database, unlinked.
    /// Without it such a run is refused.
    #[arg(long)]
    pub new_compat: bool,
    /// Directory for the figures [default: plots/<name>/ next to the database].
    #[arg(long)]
    pub plots: Option<PathBuf>,
    /// Do not fit or plot at the end.
    #[arg(long)]
    pub no_fit: bool,
    /// Fit but do not plot at the end.
    #[arg(long)]
    pub no_plot: bool,
    /// After each finished job (and at the end), write the sweep's archive into this folder, as `sweep report`
    /// writes DIR/archive/ (e.g. results/paper/archive): the finished work outlives the machine
    /// as soon as the folder is committed or copied. Refused if the folder holds finished jobs the
    /// database lacks (`sweep import` it first) or another sweep's archive.
    #[arg(long, value_name = "DIR")]
    pub archive: Option<PathBuf>,
    #[command(flatten)]
    #[allow(missing_docs)]
    pub slurm: SlurmArgs,
}

/// Options of the SLURM backend (only with `--backend slurm`); each overrides the same key of
/// the study's `[slurm]` table.
#[derive(Debug, Args, Default)]
#[command(next_help_heading = "SLURM (with --backend slurm)")]
pub struct SlurmArgs {
    /// Partition(s) to submit to (sbatch --partition) [default: slurm.partition, else the
    /// cluster's default].
    #[arg(long)]
    pub partition: Option<String>,
    /// Account to charge (sbatch --account) [default: slurm.account, else yours].
    #[arg(long)]
    pub account: Option<String>,
    /// Time limit of each array task in seconds, a multiple of 60 (sbatch --time); the worker
    /// checkpoints before it and the job continues in a new submission [default:
    /// slurm.time_limit_s, else the partition's].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub time_limit_s: Option<u64>,
    /// Array tasks running at once: the K of --array=0-(M-1)%K [default: slurm.max_running,
    /// else as many as the cluster allows].
    #[arg(long, value_name = "K", allow_negative_numbers = true)]
    pub max_running: Option<u32>,
    /// One more sbatch argument, verbatim; repeat for several (e.g. --sbatch-arg=--qos=debug)
    /// [default: slurm.sbatch_args].
    #[arg(long = "sbatch-arg", value_name = "ARG", allow_hyphen_values = true)]
    pub sbatch_args: Vec<String>,
}

impl SlurmArgs {
    /// The first SLURM option given, for the error when the backend is not SLURM.
    pub fn first_given(&self) -> Option<&'static str> {
        if self.partition.is_some() {
            Some("--partition")
        } else if self.account.is_some() {
            Some("--account")
        } else if self.time_limit_s.is_some() {
            Some("--time-limit-s")
        } else if self.max_running.is_some() {
            Some("--max-running")
        } else if !self.sbatch_args.is_empty() {
            Some("--sbatch-arg")
        } else {
            None
        }
    }
}

/// `sweep export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// The archive file to write (replaced atomically; gzipped if its name ends in `.gz`), or `-`
    /// for stdout.
    #[arg(long)]
    pub out: PathBuf,
}

/// `sweep import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// The archive: a file from `sweep export` (plain or gzipped), or the `archive/` folder of a
    /// report directory (or an `archive.jsonl` of an older report).
    pub archive: PathBuf,
    /// Database file, created if missing [default: results/<name>.sqlite, as `sweep run`].
    #[arg(long)]
    pub db: Option<PathBuf>,
}

/// Selects a database and a sweep in it.
#[derive(Debug, Args)]
pub struct DbArgs {
    /// Database file [default: the only results/*.sqlite].
    #[arg(long)]
    pub db: Option<PathBuf>,
    /// Sweep name in the database [default: the only or most recently run one].
    #[arg(long)]
    pub sweep: Option<String>,
}

/// `sweep status`.
#[derive(Debug, Args)]
pub struct StatusArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `sweep fit`.
#[derive(Debug, Args)]
pub struct FitArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// Print JSON (an array of fits).
    #[arg(long)]
    pub json: bool,
    /// Bootstrap replicates [default: fit.bootstrap of the study].
    #[arg(long, allow_negative_numbers = true)]
    pub bootstrap: Option<u32>,
    /// Bootstrap seed [default: fit.seed of the study].
    #[arg(long, allow_negative_numbers = true)]
    pub seed: Option<u64>,
}

/// Output formats of `sweep results`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// Comma-separated, one header line.
    Csv,
    /// A JSON array of objects.
    Json,
}

/// `sweep results`.
#[derive(Debug, Args)]
pub struct ResultsArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "csv")]
    pub format: Format,
}

/// `sweep plot`.
#[derive(Debug, Args)]
pub struct PlotArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// Output directory (created if missing).
    #[arg(long)]
    pub out: PathBuf,
}

/// Where `sweep report` takes the two-grain collisions from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TwoGrainArg {
    /// Stored ones for the study's engine, else run the engine (if found) and store them.
    Auto,
    /// Stored ones only; never run the engine.
    Stored,
    /// Run the engine again and replace the stored ones.
    Recompute,
}

/// `sweep report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// Output directory (created if missing): REPORT.md, results.csv, fits.csv,
    /// spectrum_fits.csv, comparison.csv, two_grain.csv and figures/.
    #[arg(long)]
    pub out: PathBuf,
    /// The engine binary for the two-grain collisions [default: $SWEEP_IMPACT_BIN, else `impact`
    /// next to `sweep`; without one, only stored collisions are used].
    #[arg(long)]
    pub impact_bin: Option<PathBuf>,
    /// Where the two-grain collisions come from.
    #[arg(long, value_enum, default_value = "auto")]
    pub two_grain: TwoGrainArg,
    /// Do not draw the figures into DIR/figures/.
    #[arg(long)]
    pub no_plot: bool,
}

/// `sweep reanalyze`.
#[derive(Debug, Args)]
pub struct ReanalyzeArgs {
    #[command(flatten)]
    #[allow(missing_docs)]
    pub db: DbArgs,
    /// The engine binary [default: $SWEEP_IMPACT_BIN, else `impact` next to `sweep`].
    #[arg(long)]
    pub impact_bin: Option<PathBuf>,
    /// Directory of the run directories [default: runs/ beside the database].
    #[arg(long)]
    pub runs: Option<PathBuf>,
    /// Only the jobs with this projectile size.
    #[arg(long)]
    pub np: Option<i64>,
    /// Only the jobs at this speed (m/s).
    #[arg(long)]
    pub v: Option<f64>,
    /// Only the snapshot runs.
    #[arg(long)]
    pub snapshots: bool,
}

/// `sweep plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The study file (TOML).
    pub spec: PathBuf,
    /// Engine compat version for the identities [default: asked from the engine].
    #[arg(long, allow_negative_numbers = true)]
    pub compat: Option<u32>,
    /// The engine binary (as for `sweep run`).
    #[arg(long)]
    pub impact_bin: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `sweep worker` (internal).
#[derive(Debug, Args)]
pub struct WorkerArgs {
    /// The run directory holding task.json.
    pub dir: PathBuf,
    /// Stop the engine (SIGTERM, so it checkpoints) when standard input closes, i.e. when the
    /// orchestrator that started this worker dies, even by SIGKILL.
    #[arg(long)]
    pub watch_stdin: bool,
    /// Run only if task.json is still this attempt and no other worker has started it (batch
    /// backends: a task that SLURM starts late, twice, or after a resubmission does nothing).
    #[arg(long, allow_negative_numbers = true)]
    pub attempt: Option<u32>,
}
