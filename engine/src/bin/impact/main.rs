//! `impact`: one simulation and the tools around it (interfaces.md).
//!
//! Exit status: 0 success, 2 bad input (one line on stderr naming the value), 1 failure while
//! running, 75 interrupted by a signal after writing a checkpoint.

mod analyze;
mod collide;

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
    /// Crater and ejecta observables from an initial and a final snapshot.
    Analyze(analyze::AnalyzeArgs),
    /// Engine and results-compatibility versions (used by the orchestrator's caches).
    Version {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    let result = match cli.command {
        Command::Analyze(args) => analyze::run(args),
        Command::Collide(args) => collide::run(args),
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

/// A usage error found by the binary itself (not by the library): exit status 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Exit status for an error: 2 for the user's input, 75 for an interrupted run, 1 otherwise.
fn exit_code(err: &anyhow::Error) -> u8 {
    for cause in err.chain() {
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
