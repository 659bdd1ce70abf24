//! Validated configuration of `sweep run` (and the engine path for `sweep plan`), built from the
//! raw arguments only after everything has parsed. Nothing is created on disk here: bad input is
//! found before any file or directory exists.

use crate::cli::{BackendKind, RunArgs};
use orchestrator::InputError;
use orchestrator::spec::Spec;
use std::path::{Path, PathBuf};

/// Everything `sweep run` needs, resolved.
#[derive(Debug, Clone)]
pub struct RunConfig {
    /// The study.
    pub spec: Spec,
    /// Database file (absolute).
    pub db_path: PathBuf,
    /// Directory of the database: runs/, cache/ and plots/ live here (absolute).
    pub results_dir: PathBuf,
    /// Concurrent jobs.
    pub workers: usize,
    /// Engine threads per job.
    pub threads_per_job: u32,
    /// The engine binary (absolute).
    pub impact_bin: PathBuf,
    /// Reset failed jobs first.
    pub retry_failed: bool,
    /// Fit at the end.
    pub fit: bool,
    /// Plot at the end, into this directory.
    pub plots_dir: Option<PathBuf>,
}

impl RunConfig {
    /// Directory of the run directories.
    pub fn runs_dir(&self) -> PathBuf {
        self.results_dir.join("runs")
    }
    /// Directory of the target cache.
    pub fn targets_dir(&self) -> PathBuf {
        self.results_dir.join("cache").join("targets")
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
        if args.backend == BackendKind::Slurm {
            return Err(InputError::Option(
                "--backend slurm: not available yet (the SLURM backend is issue 6); use --backend local".into(),
            ));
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
            workers,
            threads_per_job,
            impact_bin,
            retry_failed: args.retry_failed,
            fit: !args.no_fit,
            plots_dir,
        })
    }
}
