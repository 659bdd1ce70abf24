//! `impact analyze`: the analysis of `impact run` on any pair of snapshots.

/// Options of `impact analyze` (interfaces.md).
#[derive(clap::Args)]
pub struct AnalyzeArgs {}

/// Runs the subcommand.
pub fn run(_args: AnalyzeArgs) -> anyhow::Result<()> {
    Err(crate::UsageError("impact analyze: not built yet".into()).into())
}
