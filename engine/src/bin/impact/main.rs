//! `impact`: one simulation and the tools around it (interfaces.md).
//!
//! Exit status: 0 success, 2 bad input (one line on stderr naming the value), 1 failure while
//! running, 75 interrupted by a signal after writing a checkpoint.

mod analyze;
mod collide;
mod progress;
mod reanalyze;
mod run;
mod target;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "impact", version, about = "Granular-mechanics simulation of one dust-aggregate impact into a porous silica bed")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Head-on collision of two free grains: coefficient of restitution and sticking.
    Collide(collide::CollideArgs),
    /// Build and relax a target (periodic in x and y, free top and bottom).
    Target(target::TargetArgs),
    /// One impact from a target file.
    Run(run::RunArgs),
    /// Crater and ejecta observables from an initial and a final snapshot.
    Analyze(analyze::AnalyzeArgs),
    /// Analyse a finished run directory again with this engine (result.json rewritten in place;
    /// the trajectory is not run again).
    Reanalyze(reanalyze::ReanalyzeArgs),
    /// Engine and results-compatibility versions (used by the orchestrator's caches).
    Version {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs `f` on a thread pool of `threads` threads (default: RAYON_NUM_THREADS, else the cores),
/// the whole of it *inside* the pool. A simulation step has several parallel phases; started from
/// a pool thread, each runs at once (that thread takes its share), while started from the main
/// thread each is handed to the pool and the main thread sleeps until it is woken: two thread
/// wake-ups per phase, which cost a sixth of a 70 000-grain step on one thread
/// (`results/bench/impact_run_ab.sh`, results/bench/impact-in-pool-2026-12-15.log). The
/// results do not depend on it (the phases split work in fixed blocks: bit-identical).
pub(crate) fn in_pool<T: Send>(threads: Option<usize>, f: impl FnOnce() -> anyhow::Result<T> + Send) -> anyhow::Result<T> {
    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        pool = pool.num_threads(n);
    }
    let pool = pool.build().map_err(|e| anyhow::anyhow!("cannot start the thread pool: {e}"))?;
    pool.install(f)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help and --version.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            eprintln!("impact: {}", clap_one_line(&e));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Analyze(args) => in_pool(None, move || analyze::run(args)),
        Command::Reanalyze(args) => in_pool(None, move || reanalyze::run(args)),
        Command::Collide(args) => collide::run(args),
        Command::Target(args) => in_pool(None, move || target::run(args)),
        Command::Run(args) => {
            for signal in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGUSR1] {
                if let Err(e) = signal_hook::flag::register(signal, engine::scenes::impact::stop_flag().clone()) {
                    eprintln!("impact: cannot install signal handler: {e}");
                }
            }
            run::run(args)
        }
        Command::Version { json } => {
            if json {
                println!(
                    "{}",
                    serde_json::json!({"engine_version": engine::ENGINE_VERSION, "compat_version": engine::COMPAT_VERSION})
                );
            } else {
                println!("impact {} (compat {})", engine::ENGINE_VERSION, engine::COMPAT_VERSION);
            }
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            let code = exit_code(&err);
            eprintln!("impact: {}", one_line(&err));
            ExitCode::from(code)
        }
    }
}

/// A clap usage error on one line ([`engine::error::one_line_usage`]).
fn clap_one_line(e: &clap::Error) -> String {
    engine::error::one_line_usage(&e.render().to_string())
}

// The limits live in the library (`engine::limits`), where the orchestrator checks whole studies
// against the same functions; the subcommands use them through these names.
pub use engine::limits::{MAX_STEPS, check_speed, check_time_step};

/// A usage error found by the binary itself (not by the library): exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// A run stopped by SIGTERM/SIGUSR1 after writing a checkpoint at the given step: exit 75
/// (EX_TEMPFAIL: resumable with `--resume`).
#[derive(Debug, thiserror::Error)]
#[error("interrupted by a signal; checkpoint written at step {0}, continue with --resume")]
pub struct Interrupted(pub u64);

/// Exit status for an error: 2 for the user's input, 75 for an interrupted run, 1 otherwise.
fn exit_code(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
        if cause.downcast_ref::<Interrupted>().is_some() {
            return 75;
        }
        if cause.downcast_ref::<UsageError>().is_some() {
            return 2;
        }
        if let Some(e) = cause.downcast_ref::<engine::EngineError>() {
            return if e.is_user_error() { 2 } else { 1 };
        }
        if cause.downcast_ref::<engine::ParamError>().is_some() {
            return 2;
        }
    }
    1
}

/// The cause chain on one line.
fn one_line(err: &anyhow::Error) -> String {
    format!("{err:#}").replace('\n', " ")
}

/// Refuses an output file that cannot be written (before any work is done): no file name, an
/// existing directory in its place, or a directory that does not exist.
pub fn check_output_parent(path: &std::path::Path) -> Result<(), UsageError> {
    if path.file_name().is_none() {
        return Err(UsageError(format!("--out {}: not a file name", path.display())));
    }
    if path.is_dir() {
        return Err(UsageError(format!("--out {}: is a directory, expected a file name", path.display())));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(std::path::Path::new("."));
    if parent.is_dir() { Ok(()) } else { Err(UsageError(format!("--out {}: directory {} does not exist", path.display(), parent.display()))) }
}

/// The statistics file written next to a target dump: `<target>.json`.
pub fn sidecar(path: &std::path::Path) -> std::path::PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".json");
    s.into()
}
