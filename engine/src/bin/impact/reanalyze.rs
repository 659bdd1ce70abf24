//! `impact reanalyze`: the analysis of a finished run directory again, with this engine's
//! analysis, its result.json rewritten in place (atomically).
//!
//! The analysis (physics.md §9) is a function of the run's initial.dump and final.dump, its
//! impact point (run.json) and impact energy alone, so a study can gain an observable the engine
//! learnt after its runs finished without running them again. Only `crater`, `ejecta` and
//! `analysis` are replaced; the trajectory's records (energy, run, target) stay as the run wrote
//! them, and `run.reanalysis` names the engine that wrote the analysis. With the engine that ran
//! it, a reanalysis reproduces the stored analysis exactly (tested).

use std::fs;
use std::path::PathBuf;

use anyhow::Context;
use engine::io::checkpoint::atomic_write;
use serde_json::{Value, json};

use crate::UsageError;

/// Options of `impact reanalyze`.
#[derive(clap::Args)]
pub struct ReanalyzeArgs {
    /// A finished run directory of `impact run` (result.json, run.json, initial.dump, final.dump).
    #[arg(long)]
    run: PathBuf,
}

/// Runs the subcommand: prints which of the three objects changed.
pub fn run(args: ReanalyzeArgs) -> anyhow::Result<()> {
    let dir = &args.run;
    let read_json = |name: &str| -> anyhow::Result<Value> {
        let path = dir.join(name);
        let text = fs::read_to_string(&path).map_err(|e| UsageError(format!("--run {}: cannot read {name} ({e}): not a finished run", dir.display())))?;
        let v: Value = serde_json::from_str(&text).map_err(|e| UsageError(format!("{}: not JSON ({e})", path.display())))?;
        if v.is_object() { Ok(v) } else { Err(UsageError(format!("{}: not a JSON object", path.display())).into()) }
    };
    let mut result = read_json("result.json")?;
    let meta = read_json("run.json")?;
    let xy = |k: usize| meta.pointer(&format!("/impact_xy_m/{k}")).and_then(Value::as_f64);
    let (Some(x), Some(y)) = (xy(0), xy(1)) else {
        return Err(UsageError(format!("{}: run.json has no impact_xy_m", dir.display())).into());
    };
    let Some(e_tot) = result.get("impact_energy_j").and_then(Value::as_f64).filter(|e| e.is_finite() && *e > 0.0) else {
        return Err(UsageError(format!("{}: result.json has no positive impact_energy_j", dir.display())).into());
    };
    let analysis = crate::run::analyze_run_dir(dir, [x, y], e_tot)?;
    let mut changed = Vec::new();
    for (key, value) in [("crater", analysis.get("crater").cloned()), ("ejecta", analysis.get("ejecta").cloned()), ("analysis", Some(analysis.clone()))] {
        let value = value.unwrap_or(Value::Null);
        if result.get(key) != Some(&value) {
            changed.push(key);
        }
        result[key] = value;
    }
    if let Some(run) = result.get_mut("run").and_then(Value::as_object_mut) {
        run.insert("reanalysis".into(), json!({"engine_version": engine::ENGINE_VERSION}));
    }
    let text = serde_json::to_string_pretty(&result).context("serialising result.json")?;
    atomic_write(&dir.join("result.json"), text.as_bytes())?;
    println!(
        "impact: reanalyzed {}: {}",
        dir.display(),
        if changed.is_empty() { "analysis unchanged".to_string() } else { format!("{} changed", changed.join(", ")) }
    );
    Ok(())
}
