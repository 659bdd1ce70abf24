//! `sweep report [--db PATH] [--sweep NAME] --out DIR`: REPORT.md, the CSV exports, the
//! figures and the archive of a study (`sweep import` rebuilds the database from it), regenerated
//! from its database (the library's [`orchestrator::report`] makes the text). Bad input (a
//! missing database, `--out` that is a file, an engine given but unusable, an archive in `--out`
//! with finished jobs the database lacks) is refused before anything is written. Files are written under temporary names and
//! renamed, REPORT.md last. The archive is the folder `archive/` ([`files`]); an `archive.jsonl`
//! of an older report is checked like it and removed once the folder holds its work.

use crate::cli::{ReportArgs, TwoGrainArg};
use crate::commands::{emit, fit_and_store, open, plot_into, results_csv};
use crate::{config, engine};
use orchestrator::InputError;
use orchestrator::archive::{Archive, files};
use orchestrator::report::two_grain::Engine;
use orchestrator::report::{self, Input, TwoGrainMode};
use orchestrator::rundir::write_atomic;
use orchestrator::spec::Spec;
use orchestrator::store::{Store, SweepInfo};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

/// The engine for the two-grain collisions: `None` with the reason when none is configured and
/// the default one is missing; bad input when one is named (or `--two-grain recompute`) but
/// unusable.
async fn find_engine(args: &ReportArgs) -> Result<(Option<Engine>, String), InputError> {
    if args.two_grain == TwoGrainArg::Stored {
        return Ok((None, "`--two-grain stored` runs no engine".into()));
    }
    let named = args.impact_bin.is_some() || std::env::var_os("SWEEP_IMPACT_BIN").is_some_and(|v| !v.is_empty());
    let must = named || args.two_grain == TwoGrainArg::Recompute;
    let bin = match config::impact_bin(args.impact_bin.as_deref()) {
        Ok(b) => b,
        Err(e) if must => return Err(e),
        Err(e) => return Ok((None, format!("no engine to run them ({e})"))),
    };
    match engine::probe(&bin).await {
        Ok(e) => Ok((
            Some(Engine { bin: e.bin, engine_version: e.engine_version, compat_version: i64::from(e.compat_version) }),
            String::new(),
        )),
        Err(e) if must => Err(e),
        Err(e) => Ok((None, format!("no usable engine ({e})"))),
    }
}

/// `git rev-parse --short=12 HEAD` in `dir`, if it is in a work tree.
fn commit_of(dir: &Path) -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .output()
        .ok()?;
    let c = String::from_utf8_lossy(&out.stdout).trim().to_string();
    (out.status.success() && !c.is_empty()).then_some(c)
}

/// `sweep report`.
pub async fn run(args: ReportArgs) -> anyhow::Result<u8> {
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::Option(format!("--out {}: exists and is not a directory", args.out.display())).into());
    }
    let (engine, no_engine) = find_engine(&args).await?;
    let (store, sweep) = open(&args.db).await?;
    let result = async {
        let archive = store.export(sweep.id).await?;
        keeps_the_archive(&args.out, &store, &sweep, &archive).await?;
        generate(&args, &store, &sweep, &archive, engine.as_ref(), &no_engine).await
    }
    .await;
    store.close().await;
    let files = result?;
    let mut out = String::new();
    for f in files {
        out += &format!("{}\n", f.display());
    }
    emit(&out);
    Ok(0)
}

/// The archive of a report directory: the folder, and the single file of older reports.
fn archive_paths(out: &Path) -> [PathBuf; 2] {
    [out.join("archive"), out.join(LEGACY_ARCHIVE)]
}

/// The single-file archive that reports wrote before the folder.
const LEGACY_ARCHIVE: &str = "archive.jsonl";

/// Refuses (bad input) to replace an archive in `out` (the folder, or an older report's
/// `archive.jsonl`) that holds finished jobs of this
/// sweep which the database lacks: on a new machine, a report from a database started afresh
/// would otherwise overwrite the committed record of the work done elsewhere. Finished jobs that
/// the database holds but the sweep no longer lists — its study file changed their
/// arguments — are no loss: they stay in the database, and the new archive leaves them out,
/// which is said on stderr.
async fn keeps_the_archive(out: &Path, store: &Store, sweep: &SweepInfo, ours: &Archive) -> anyhow::Result<()> {
    // A folder without its index holds no archive yet (a first write that stopped before the
    // index): its parts are rewritten or removed by the next write.
    let written = |p: &Path| if p.is_dir() { p.join(files::INDEX).exists() } else { p.exists() };
    for path in archive_paths(out).iter().filter(|p| written(p)) {
        keeps(path, store, sweep, ours).await?;
    }
    Ok(())
}

/// [`keeps_the_archive`] for one archive `path`.
async fn keeps(path: &Path, store: &Store, sweep: &SweepInfo, ours: &Archive) -> anyhow::Result<()> {
    let old = files::read(path).map_err(|e| InputError::Option(format!("{}: {e}; move it away to write a new one", path.display())))?;
    keeps_read(path, &old, store, sweep, ours).await
}

/// [`keeps`] on the archive `old` already read from `path` (also `sweep run --archive`'s folder).
pub(crate) async fn keeps_read(path: &Path, old: &Archive, store: &Store, sweep: &SweepInfo, ours: &Archive) -> anyhow::Result<()> {
    if old.sweep.name != sweep.name {
        return Ok(());
    }
    let done: HashSet<&str> = ours.finished().map(|j| j.hash.as_str()).collect();
    let absent: Vec<_> = old.finished().filter(|j| !done.contains(j.hash.as_str())).collect();
    if absent.is_empty() {
        return Ok(());
    }
    // Only then look at the whole database: is each of them there, outside the sweep?
    let in_db: HashSet<String> = store.finished_job_hashes().await?.into_iter().collect();
    let (dropped, missing): (Vec<_>, Vec<_>) = absent.into_iter().partition(|j| in_db.contains(&j.hash));
    if !missing.is_empty() {
        return Err(lacks(path, missing.len(), &sweep.name, store));
    }
    if !dropped.is_empty() {
        eprintln!(
            "sweep: {} finished jobs of the old {} are no longer in sweep {} (its study file changed them); they stay in {}, the new archive leaves them out",
            dropped.len(),
            path.display(),
            sweep.name,
            store.path().display()
        );
    }
    Ok(())
}

/// The refusal to replace an archive holding `n` finished jobs that the database lacks.
pub(crate) fn lacks(path: &Path, n: usize, sweep: &str, store: &Store) -> anyhow::Error {
    InputError::Option(format!(
        "{} holds {n} finished jobs of sweep {sweep} that {} lacks: `sweep import {}` first (or move it away)",
        path.display(),
        store.path().display(),
        path.display()
    ))
    .into()
}

/// Everything after the database is open; returns the files written.
async fn generate(
    args: &ReportArgs,
    store: &Store,
    sweep: &SweepInfo,
    archive: &Archive,
    engine: Option<&Engine>,
    no_engine: &str,
) -> anyhow::Result<Vec<PathBuf>> {
    let (fits, spectra) = fit_and_store(store, sweep.id, None, None).await?;
    let rows = store.rows(sweep.id).await?;
    let (spec_path, spec_text) = store.sweep_spec(sweep.id).await?;
    let fit_spec = Spec::from_toml(Path::new(&spec_path), &spec_text).map(|s| s.fit).unwrap_or_default();
    let targets = store.sweep_targets(sweep.id).await?;
    let (last_ingested_ms, spec_sha256) = store.sweep_provenance(sweep.id).await?;
    // The study's time step: the most common one of its jobs.
    let mut dts: Vec<u64> = rows.iter().map(|r| r.dt_s.to_bits()).collect();
    dts.sort_unstable();
    let dt_s = dts.chunk_by(|a, b| a == b).max_by_key(|c| c.len()).map_or(5e-11, |c| f64::from_bits(c[0]));
    let mode = match args.two_grain {
        TwoGrainArg::Auto => TwoGrainMode::Auto,
        TwoGrainArg::Stored => TwoGrainMode::Stored,
        TwoGrainArg::Recompute => TwoGrainMode::Recompute,
    };
    let two_grain = report::two_grain_results(store, sweep, dt_s, mode, engine, no_engine).await?;

    std::fs::create_dir_all(&args.out).map_err(|e| anyhow::anyhow!("{}: {e}", args.out.display()))?;
    let mut written = Vec::new();
    let mut figures = Vec::new();
    if !args.no_plot {
        for f in plot_into(store, sweep.id, &args.out.join("figures")).await? {
            if let Ok(rel) = f.strip_prefix(&args.out) {
                figures.push(rel.display().to_string());
            }
            written.push(f);
        }
    }
    let db_dir = store
        .path()
        .parent()
        .map(Path::to_path_buf)
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| PathBuf::from("."));
    let input = Input {
        db_display: store.path().display().to_string(),
        out_display: args.out.display().to_string(),
        sweep: sweep.clone(),
        spec_sha256,
        last_ingested_ms,
        work_left: orchestrator::forecast::Forecast::of(&store.job_costs(sweep.id).await?),
        commit: commit_of(&db_dir),
        sweep_version: env!("CARGO_PKG_VERSION").into(),
        rows: &rows,
        targets,
        fits: &fits,
        spectra: &spectra,
        fit_spec,
        two_grain,
        figures,
    };
    let files = report::build(&input);
    let done: Vec<_> = rows.iter().filter(|r| r.state == "done").cloned().collect();
    let [folder, legacy] = archive_paths(&args.out);
    written.push(files::write_folder(&folder, archive).map_err(|e| anyhow::anyhow!("{}: {e}", folder.display()))?);
    if legacy.exists() {
        std::fs::remove_file(&legacy).map_err(|e| anyhow::anyhow!("{}: {e}", legacy.display()))?;
        eprintln!("sweep: {} is replaced by {}/ (the same records, a gzipped part per finished job)", legacy.display(), folder.display());
    }
    for (name, text) in [
        ("results.csv", results_csv(&sweep.name, &done)),
        ("fits.csv", files.fits_csv),
        ("spectrum_fits.csv", files.spectra_csv),
        ("comparison.csv", files.comparison_csv),
        ("two_grain.csv", files.two_grain_csv),
        ("REPORT.md", files.report_md),
    ] {
        let path = args.out.join(name);
        write_atomic(&path, text.as_bytes()).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        written.push(path);
    }
    Ok(written)
}
