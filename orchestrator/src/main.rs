//! `sweep`: a whole study grid of impacts (interfaces.md).
//!
//! Exit status: 0 success; 2 bad input (one line on stderr naming the value, nothing written);
//! 1 jobs failed or a failure while running; 75 interrupted (SIGINT/SIGTERM), resumable by
//! running the same command again.

mod archive_command;
mod backend;
mod cli;
mod commands;
mod config;
mod engine;
mod progress;
mod reanalyze_command;
mod report_command;
mod runner;
mod worker;

use clap::Parser;
use cli::{Cli, Command};
use orchestrator::InputError;
use orchestrator::store::StoreError;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => {
            // --help, --version
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) if e.kind() == clap::error::ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            eprintln!("sweep: a subcommand is required (run, status, fit, results, plot, report, reanalyze, export, import, plan); see `sweep --help`");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("sweep: {}", clap_one_line(&e));
            return ExitCode::from(2);
        }
    };
    if let Command::Worker(args) = cli.command {
        return ExitCode::from(u8::try_from(worker::main(args)).unwrap_or(1));
    }
    let rt = match tokio::runtime::Builder::new_multi_thread().worker_threads(2).enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("sweep: cannot start the async runtime: {e}");
            return ExitCode::from(1);
        }
    };
    let result = rt.block_on(async {
        match cli.command {
            Command::Run(args) => {
                let cfg = config::RunConfig::resolve(args)?;
                runner::run(cfg).await
            }
            Command::Status(a) => commands::status(a).await,
            Command::Fit(a) => commands::fit(a).await,
            Command::Results(a) => commands::results(a).await,
            Command::Plot(a) => commands::plot(a).await,
            Command::Report(a) => report_command::run(a).await,
            Command::Reanalyze(a) => reanalyze_command::run(a).await,
            Command::Export(a) => archive_command::export(a).await,
            Command::Import(a) => archive_command::import(a).await,
            Command::Plan(a) => commands::plan(a).await,
            Command::Worker(_) => unreachable!("handled above"),
        }
    });
    match result {
        Ok(code) => ExitCode::from(code),
        Err(err) => {
            eprintln!("sweep: {}", format!("{err:#}").replace('\n', " "));
            ExitCode::from(exit_code(&err))
        }
    }
}

/// 2 for bad input anywhere in the cause chain, 1 otherwise.
fn exit_code(err: &anyhow::Error) -> u8 {
    let input = err.chain().any(|c| {
        c.downcast_ref::<InputError>().is_some() || matches!(c.downcast_ref::<StoreError>(), Some(StoreError::Input(_)))
    });
    if input { 2 } else { 1 }
}

/// A clap usage error on one line ([`::engine::error::one_line_usage`]).
fn clap_one_line(e: &clap::Error) -> String {
    ::engine::error::one_line_usage(&e.render().to_string())
}
