//! Validated configuration of `sweep run` (and the engine path for `sweep plan`), built from the
//! raw arguments only after everything has parsed. Nothing is created on disk here: bad input is
//! found before any file or directory exists.

use crate::backend::slurm::{self, SlurmSettings};
use crate::cli::{BackendKind, RunArgs, SlurmArgs};
use orchestrator::InputError;
use orchestrator::spec::{self as spec_mod, Spec};
use std::path::{Path, PathBuf};

/// Everything `sweep run` needs, resolved.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// The study.
    pub spec: Spec,
    /// Database file (absolute).
    pub db_path: PathBuf,
    /// Directory of the database: plots/ live here, and runs/ and cache/ unless `work_dir`
    /// says otherwise (absolute).
    pub results_dir: PathBuf,
    /// Directory of runs/, cache/ (and slurm/): the results directory, or with the SLURM
    /// backend `slurm.shared_dir` (absolute).
    pub work_dir: PathBuf,
    /// Settings of the SLURM backend (with `--backend slurm`; the local backend otherwise).
    pub slurm: Option<SlurmSettings>,
    /// Concurrent jobs (local backend).
    pub workers: usize,
    /// Engine threads per job.
    pub threads_per_job: u32,
    /// The engine binary (absolute).
    pub impact_bin: PathBuf,
    /// Reset failed jobs first.
    pub retry_failed: bool,
    /// Allow re-pointing a sweep with finished jobs of another compat version.
    pub new_compat: bool,
    /// Fit at the end.
    pub fit: bool,
    /// Plot at the end, into this directory.
    pub plots_dir: Option<PathBuf>,
    /// Write the sweep's archive into this folder after each finished job (absolute).
    pub archive_dir: Option<PathBuf>,
}

impl RunConfig {
    /// Directory of the run directories.
    pub fn runs_dir(&self) -> PathBuf {
        self.work_dir.join("runs")
    }
    /// Directory of the target cache.
    pub fn targets_dir(&self) -> PathBuf {
        self.work_dir.join("cache").join("targets")
    }
    /// Directory of the SLURM submissions (manifests, batch scripts, task logs).
    pub fn slurm_dir(&self) -> PathBuf {
        self.work_dir.join("slurm")
    }
}

/// An absolute form of `p` (relative to the current directory), without touching the disk.
pub fn absolute(p: &Path) -> Result<PathBuf, InputError> {
    std::path::absolute(p).map_err(|e| InputError::Option(format!("{}: {e}", p.display())))
}

/// The engine binary: `--impact-bin`, else `$SWEEP_IMPACT_BIN`, else `impact` next to this
/// executable (the same cargo target directory).
pub fn impact_bin(arg: Option<&Path>) -> Result<PathBuf, InputError> {
    let (path, source) = if let Some(p) = arg {
        (p.to_path_buf(), "--impact-bin")
    } else if let Some(p) = std::env::var_os("SWEEP_IMPACT_BIN").filter(|p| !p.is_empty()) {
        (PathBuf::from(p), "SWEEP_IMPACT_BIN")
    } else {
        let exe = std::env::current_exe().map_err(|e| InputError::Engine(format!("cannot locate sweep itself: {e}")))?;
        (exe.with_file_name("impact"), "default")
    };
    if !path.is_file() {
        return Err(InputError::Engine(format!(
            "impact binary not found at {} ({source}); build it with `cargo build --release -p engine` or give --impact-bin / SWEEP_IMPACT_BIN",
            path.display()
        )));
    }
    absolute(&path)
}

impl RunConfig {
    /// Checks the arguments and the study file.
    pub fn resolve(args: RunArgs) -> Result<RunConfig, InputError> {
        if args.backend == BackendKind::Local {
            if let Some(opt) = args.slurm.first_given() {
                return Err(InputError::Option(format!("{opt}: a SLURM option, only with --backend slurm")));
            }
        }
        if args.backend == BackendKind::Slurm && args.workers.is_some() {
            return Err(InputError::Option(format!(
                "--workers {}: the SLURM backend runs as many jobs as the cluster allows; cap them with --max-running",
                args.workers.unwrap_or(0)
            )));
        }
        let spec = Spec::load(&args.spec)?;
        let threads_per_job = args.threads_per_job.unwrap_or(spec.run.threads_per_job);
        if threads_per_job == 0 {
            return Err(InputError::Option("--threads-per-job 0: must be ≥ 1".into()));
        }
        let workers = match args.workers {
            Some(0) => return Err(InputError::Option("--workers 0: must be ≥ 1".into())),
            Some(n) => n,
            None => {
                let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
                (cores / threads_per_job as usize).max(1)
            }
        };
        let db = args.db.unwrap_or_else(|| PathBuf::from("results").join(format!("{}.sqlite", spec.name)));
        if db.is_dir() {
            return Err(InputError::Option(format!("--db {}: is a directory", db.display())));
        }
        let db_path = absolute(&db)?;
        let results_dir = db_path.parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("/"));
        let impact_bin = impact_bin(args.impact_bin.as_deref())?;
        let (slurm, work_dir) = match args.backend {
            BackendKind::Local => (None, results_dir.clone()),
            BackendKind::Slurm => {
                let settings = slurm_settings(&spec, &args.slurm, threads_per_job)?;
                let work = spec.slurm.shared_dir.clone().unwrap_or_else(|| results_dir.clone());
                (Some(settings), work)
            }
        };
        let plots_dir = if args.no_fit || args.no_plot {
            None
        } else {
            Some(match args.plots {
                Some(p) => absolute(&p)?,
                None => results_dir.join("plots").join(&spec.name),
            })
        };
        Ok(RunConfig {
            spec,
            db_path,
            results_dir,
            work_dir,
            slurm,
            workers,
            threads_per_job,
            impact_bin,
            retry_failed: args.retry_failed,
            new_compat: args.new_compat,
            fit: !args.no_fit,
            plots_dir,
            archive_dir: args.archive.as_deref().map(absolute).transpose()?,
        })
    }
}

/// The SLURM settings: the study's `[slurm]` table with the command-line options over it, checked
/// against the cluster (sbatch present and accepting the options, its MaxArraySize).
fn slurm_settings(spec: &Spec, cli: &SlurmArgs, cpus: u32) -> Result<SlurmSettings, InputError> {
    let opt = InputError::Option;
    let t = &spec.slurm;
    let partition = match &cli.partition {
        Some(p) => Some(spec_mod::check_slurm_partition("--partition", p).map_err(opt)?),
        None => t.partition.clone(),
    };
    let account = match &cli.account {
        Some(a) => Some(spec_mod::check_slurm_account("--account", a).map_err(opt)?),
        None => t.account.clone(),
    };
    let time_limit_s = match cli.time_limit_s {
        Some(s) => Some(spec_mod::check_slurm_time_limit("--time-limit-s", s).map_err(opt)?),
        None => t.time_limit_s,
    };
    let max_running = match cli.max_running {
        Some(k) => Some(spec_mod::check_slurm_max_running("--max-running", k).map_err(opt)?),
        None => t.max_running,
    };
    let sbatch_args = if cli.sbatch_args.is_empty() {
        t.sbatch_args.clone()
    } else {
        spec_mod::check_sbatch_args("--sbatch-arg", &cli.sbatch_args).map_err(opt)?
    };
    let signal_before_s = match (t.signal_before_s, time_limit_s) {
        (Some(s), Some(limit)) if s >= limit => {
            return Err(opt(format!(
                "--time-limit-s {limit}: must be longer than slurm.signal_before_s = {s} (the checkpoint signal)"
            )));
        }
        (Some(s), _) => s,
        (None, Some(limit)) => spec_mod::DEFAULT_SIGNAL_BEFORE_S.min(limit / 2),
        (None, None) => spec_mod::DEFAULT_SIGNAL_BEFORE_S,
    };
    let mut settings = SlurmSettings {
        partition,
        account,
        time_limit_s,
        max_running,
        sbatch_args,
        signal_before_s,
        max_array_size: t.max_array_size.unwrap_or(slurm::DEFAULT_MAX_ARRAY_SIZE),
        poll: std::time::Duration::from_secs_f64(t.poll_s),
        lost_after: std::time::Duration::from_secs_f64(t.lost_after_s),
        job_name: format!("sweep-{}", spec.name),
    };
    slurm::check_cluster(&mut settings, cpus, t.max_array_size.is_some())?;
    Ok(settings)
}
