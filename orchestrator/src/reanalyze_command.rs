//! `sweep reanalyze [--db PATH] [--sweep NAME] [--impact-bin PATH] [--np N] [--v V] [--snapshots]`:
//! the finished runs of a sweep analysed again by the given engine, without running any
//! trajectory. Each run directory keeps the run's initial.dump and final.dump; `impact reanalyze`
//! rewrites its result.json (crater, ejecta, analysis; `run.reanalysis` names the engine), and
//! the stored result is replaced by it (ingestions counted). For observables the engine learnt
//! after a study's runs finished, e.g. shells past half the box side for the compaction wave.
//!
//! Bad input (no database, no such sweep, an unusable engine, no run directories) is refused
//! before anything is touched. A run that cannot be reanalysed is reported and the others go
//! on; the exit status is then 1.

use crate::cli::ReanalyzeArgs;
use crate::commands::{open, resolve_db};
use crate::{config, engine};
use orchestrator::InputError;
use orchestrator::identity::parse_job_json;
use orchestrator::ingest::parse_result;
use orchestrator::store::JobRow;

/// Runs the subcommand.
pub async fn run(args: ReanalyzeArgs) -> anyhow::Result<u8> {
    let bin = config::impact_bin(args.impact_bin.as_deref())?;
    let engine = engine::probe(&bin).await?;
    let db = resolve_db(args.db.db.as_deref())?;
    let runs = match &args.runs {
        Some(r) => r.clone(),
        None => db.parent().map(|p| p.join("runs")).unwrap_or_else(|| "runs".into()),
    };
    if !runs.is_dir() {
        return Err(InputError::Option(format!("--runs {}: no such directory of run directories", runs.display())).into());
    }
    let (store, sweep) = open(&args.db).await?;
    let result = async {
        let rows = store.rows(sweep.id).await?;
        let chosen: Vec<&JobRow> = rows
            .iter()
            .filter(|r| r.state == "done")
            .filter(|r| args.np.is_none_or(|n| r.np == n))
            .filter(|r| args.v.is_none_or(|v| (r.v_m_s - v).abs() <= 1e-9 * v.abs()))
            .filter(|r| !args.snapshots || r.snapshot)
            .collect();
        eprintln!(
            "sweep: reanalysing {} finished runs of {} with {} (engine {}, compat {})",
            chosen.len(),
            sweep.name,
            engine.bin.display(),
            engine.engine_version,
            engine.compat_version
        );
        let (mut changed, mut missing, mut failed) = (0usize, 0usize, 0usize);
        for (k, row) in chosen.iter().enumerate() {
            let params = parse_job_json(&row.params_json)?.1;
            let name = crate::runner::label(&params);
            let dir = runs.join(&row.hash);
            if !dir.join("result.json").is_file() {
                missing += 1;
                eprintln!("sweep: [{}/{}] {name}: no run directory with a result.json at {}; skipped", k + 1, chosen.len(), dir.display());
                continue;
            }
            let out = tokio::process::Command::new(&engine.bin).arg("reanalyze").arg("--run").arg(&dir).kill_on_drop(true).output().await?;
            let said = |b: &[u8]| String::from_utf8_lossy(b).trim().lines().last().unwrap_or("").to_string();
            if !out.status.success() {
                failed += 1;
                eprintln!("sweep: [{}/{}] {name}: impact reanalyze failed ({}): {}", k + 1, chosen.len(), out.status, said(&out.stderr));
                continue;
            }
            let text = std::fs::read_to_string(dir.join("result.json"))?;
            let (obs, _) = match parse_result(&text, &params) {
                Ok(p) => p,
                Err(e) => {
                    failed += 1;
                    eprintln!("sweep: [{}/{}] {name}: the reanalysed result.json cannot be ingested: {e}", k + 1, chosen.len());
                    continue;
                }
            };
            store.replace_result(&row.hash, &obs, &text).await?;
            let what = said(&out.stdout);
            if !what.ends_with("analysis unchanged") {
                changed += 1;
            }
            eprintln!("sweep: [{}/{}] {name}: {}", k + 1, chosen.len(), what.rsplit(": ").next().unwrap_or(&what));
        }
        eprintln!(
            "sweep: reanalysed {} of {} runs ({changed} changed, {missing} without a run directory, {failed} failed)",
            chosen.len() - missing - failed,
            chosen.len()
        );
        anyhow::Ok(if failed > 0 { 1 } else { 0 })
    }
    .await;
    store.close().await;
    result
}
