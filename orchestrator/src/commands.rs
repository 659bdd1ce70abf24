//! `sweep status`, `fit`, `results`, `plot` and `plan`: the read side, plus fitting and plotting
//! (also used at the end of `sweep run`).

use crate::backend::slurm;
use crate::cli::{DbArgs, FitArgs, Format, PlanArgs, PlotArgs, ResultsArgs, StatusArgs};
use crate::config;
use crate::engine;
use orchestrator::InputError;
use orchestrator::fit::{compute_fits, paper_exponent, runs_from_rows};
use orchestrator::identity::{JobParams, TargetParams};
use orchestrator::procs;
use orchestrator::rundir::RunDir;
use orchestrator::spec::{FitSpec, Spec};
use orchestrator::store::no_sweep;
use orchestrator::store::{FitRow, JobRow, SpectrumFitRow, Store, SweepInfo};
use serde_json::{Value, json};
use std::collections::HashSet;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes to stdout; a closed pipe (`sweep results | head`) ends the program quietly, like
/// ripgrep does, instead of a panic.
pub fn emit(text: &str) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("sweep: stdout: {e}");
        std::process::exit(1);
    }
}

/// The database: `--db`, else the only `results/*.sqlite`.
pub fn resolve_db(arg: Option<&Path>) -> Result<PathBuf, InputError> {
    if let Some(p) = arg {
        return Ok(p.to_path_buf());
    }
    let dir = Path::new("results");
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| {
            rd.flatten()
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "sqlite") && p.is_file())
                .collect()
        })
        .unwrap_or_default();
    found.sort();
    match found.len() {
        1 => Ok(found.remove(0)),
        0 => Err(InputError::Database(
            "no database given and none in results/: use --db PATH (sweep run writes results/<name>.sqlite)".into(),
        )),
        _ => Err(InputError::Database(format!(
            "several databases in results/ ({}): choose one with --db",
            found.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// Opens the database and picks the sweep: `--sweep`, else the only or most recently run one.
/// The store is closed again if no sweep can be picked.
pub async fn open(args: &DbArgs) -> anyhow::Result<(Store, SweepInfo)> {
    let path = resolve_db(args.db.as_deref())?;
    // A sweep that is not there is refused before any connection writes side files.
    let store = Store::open_sweep(&path, args.sweep.as_deref()).await?;
    // (Checked again here only because another process may delete the sweep in between.)
    let sweep = closing_on_error(&store, async {
        let found = match &args.sweep {
            Some(name) => store.sweep_by_name(name).await?,
            None => store.sweeps().await?.into_iter().next(),
        };
        Ok(found.ok_or_else(|| no_sweep(&path, args.sweep.as_deref()))?)
    })
    .await?;
    Ok((store, sweep))
}

/// Awaits `body` and closes the store whatever it returns. Every command closes its store on
/// every path, errors included: a pool dropped unclosed at exit leaves SQLite's `-wal` and `-shm`
/// files next to the database. Output is printed after this, so that a closed pipe (which ends
/// the program in [`emit`]) cannot skip the close either.
async fn closing<T>(store: &Store, body: impl Future<Output = anyhow::Result<T>>) -> anyhow::Result<T> {
    let result = body.await;
    store.close().await;
    result
}

/// Awaits `body` and closes the store only if it fails (the caller goes on using it otherwise).
async fn closing_on_error<T>(store: &Store, body: impl Future<Output = anyhow::Result<T>>) -> anyhow::Result<T> {
    let result = body.await;
    if result.is_err() {
        store.close().await;
    }
    result
}

/// Refuses a `--bootstrap` below 100 replicates (too few for a 95 % interval).
fn check_bootstrap(bootstrap: u32) -> Result<(), InputError> {
    if bootstrap < 100 {
        return Err(InputError::Option(format!("--bootstrap {bootstrap}: use at least 100 replicates")));
    }
    Ok(())
}

/// The study a sweep was last run from, as stored (for its fit settings and target).
async fn stored_spec(store: &Store, sweep_id: i64) -> anyhow::Result<Option<Spec>> {
    let (path, text) = store.sweep_spec(sweep_id).await?;
    Ok(Spec::from_toml(Path::new(&path), &text).ok())
}

/// Running jobs of the sweep whose orchestrator is gone (to be recovered by `sweep run`).
async fn stale_count(store: &Store, rows: &[JobRow]) -> anyhow::Result<usize> {
    let mine: HashSet<&str> = rows.iter().map(|r| r.hash.as_str()).collect();
    let host = procs::hostname();
    let now = orchestrator::now_ms();
    Ok(store
        .running_jobs()
        .await?
        .iter()
        .filter(|j| mine.contains(j.hash.as_str()))
        .filter(|j| {
            if j.owner_host.as_deref() == Some(host.as_str()) {
                !j.owner_pid.and_then(|p| u32::try_from(p).ok()).is_some_and(|p| procs::alive(p, Some("sweep")))
            } else {
                j.heartbeat_ms.is_none_or(|t| now - t > 10 * 60 * 1000)
            }
        })
        .count())
}

/// The folder holding the sweep's `runs/`: next to the database, or the study's `slurm.shared_dir`.
async fn run_dirs_base(store: &Store, sweep_id: i64) -> anyhow::Result<PathBuf> {
    let shared = stored_spec(store, sweep_id).await?.and_then(|s| s.slurm.shared_dir);
    Ok(shared.unwrap_or_else(|| store.path().parent().map(Path::to_path_buf).unwrap_or_default()))
}

/// How far each running job has come, from its run directory's checkpoints
/// ([`RunDir::progress`]), as JSON: the job, its cell and impact point, the newest checkpoint's
/// step and age, the planned steps, this attempt's rate and the time to the planned end (fast
/// mode may stop it earlier).
fn running_progress(base: &Path, rows: &[JobRow]) -> Vec<Value> {
    let now = orchestrator::now_ms();
    rows
        .iter()
        .filter(|r| r.state == "running")
        .map(|r| {
            let p = RunDir::new(base.join("runs").join(&r.hash)).progress();
            let age_s = p.map(|p| (now - p.checkpoint_ms).max(0) as f64 / 1e3);
            let left_s = p.zip(age_s).and_then(|(p, age_s)| {
                Some(((r.steps as f64 - p.checkpoint_step as f64) / p.steps_per_s? - age_s).max(0.0))
            });
            json!({
                "job": r.hash, "np": r.np, "v_m_s": r.v_m_s, "shift_x_m": r.shift_x_m, "shift_y_m": r.shift_y_m,
                "steps": r.steps,
                "checkpoint_step": p.map(|p| p.checkpoint_step),
                "checkpoint_age_s": age_s,
                "steps_per_s": p.and_then(|p| p.steps_per_s),
                "planned_end_in_s": left_s,
            })
        })
        .collect()
}

/// One line of `sweep status` for a running job ([`running_progress`]).
fn running_line(j: &Value) -> String {
    let human = |s: f64| crate::progress::human(std::time::Duration::from_secs_f64(s));
    let cell = format!(
        "np={} v={} m/s at ({}, {}) µm",
        j["np"],
        j["v_m_s"].as_f64().unwrap_or(f64::NAN),
        j["shift_x_m"].as_f64().unwrap_or(0.0) * 1e6,
        j["shift_y_m"].as_f64().unwrap_or(0.0) * 1e6
    );
    let Some(step) = j["checkpoint_step"].as_u64() else { return format!("  running   {cell}: no checkpoint yet\n") };
    let steps = j["steps"].as_f64().unwrap_or(f64::NAN);
    let mut line = format!(
        "  running   {cell}: step {step} of {steps} ({:.0} %) at its newest checkpoint, {} ago",
        100.0 * step as f64 / steps,
        human(j["checkpoint_age_s"].as_f64().unwrap_or(0.0))
    );
    if let (Some(rate), Some(left)) = (j["steps_per_s"].as_f64(), j["planned_end_in_s"].as_f64()) {
        line.push_str(&format!("; {rate:.0} steps/s, the planned end in ≈ {} (fast mode may stop it sooner)", human(left)));
    }
    line + "\n"
}

/// Where the SLURM tasks of the sweep's running jobs are (`None` if none was submitted to
/// SLURM). The run directories are next to the database, or in the study's `slurm.shared_dir`.
async fn slurm_census(base: &Path, rows: &[JobRow]) -> Option<slurm::Census> {
    let jobs: Vec<(RunDir, u32)> = rows
        .iter()
        .filter(|r| r.state == "running")
        .map(|r| (RunDir::new(base.join("runs").join(&r.hash)), u32::try_from(r.attempt).unwrap_or(0)))
        .collect();
    slurm::census(&jobs).await
}

/// `sweep status`.
pub async fn status(args: StatusArgs) -> anyhow::Result<u8> {
    let (store, sweep) = open(&args.db).await?;
    let text = closing(&store, status_text(&store, &sweep, args.json)).await?;
    emit(&text);
    Ok(0)
}

/// What `sweep status` prints.
async fn status_text(store: &Store, sweep: &SweepInfo, json: bool) -> anyhow::Result<String> {
    let mut out = String::new();
    let s = store.status(sweep.id).await?;
    let rows = store.rows(sweep.id).await?;
    let stale = stale_count(store, &rows).await?;
    // One read of the stored study for both: where the run directories are.
    let base = run_dirs_base(store, sweep.id).await?;
    let census = slurm_census(&base, &rows).await;
    let running = running_progress(&base, &rows);
    let forecast = orchestrator::forecast::Forecast::of(&store.job_costs(sweep.id).await?).filter(|f| f.unfinished > 0);
    let failed: Vec<Value> = rows
        .iter()
        .filter(|r| r.state == "failed")
        .map(|r| json!({"job": r.hash, "np": r.np, "v_m_s": r.v_m_s, "error": r.last_error}))
        .collect();
    if json {
        let v = json!({
            "sweep": sweep.name,
            "db": store.path().display().to_string(),
            "total": s.total, "done": s.done, "running": s.running, "pending": s.pending, "failed": s.failed,
            "stale": stale,
            "attempts": s.attempts,
            "failures": s.failures,
            "attempts_by_outcome": s.attempts_by_outcome,
            "failed_jobs": failed,
            "running_jobs": running,
            "slurm": census,
            "forecast": forecast.as_ref().map(|f| json!({"worker_s_left": f.worker_s_left, "unfinished": f.unfinished, "basis": f.basis})),
        });
        out = format!("{}\n", serde_json::to_string_pretty(&v)?);
    } else {
        out.push_str(&format!("sweep {} ({})\n", sweep.name, store.path().display()));
        out.push_str(&format!(
            "  jobs      {} total · {} done · {} running · {} pending · {} failed\n",
            s.total, s.done, s.running, s.pending, s.failed
        ));
        let by: Vec<String> = s.attempts_by_outcome.iter().map(|(k, n)| format!("{k} {n}")).collect();
        out.push_str(&format!("  attempts  {} ({})\n", s.attempts, by.join(", ")));
        for j in &running {
            out.push_str(&running_line(j));
        }
        if let Some(f) = &forecast {
            out.push_str(&format!(
                "  left      ≈ {} of one worker's time for the {} unfinished jobs, to share among the workers (each job costed as the nearest of the {} finished ones; running jobs whole)\n",
                crate::progress::human(std::time::Duration::from_secs_f64(f.worker_s_left)),
                f.unfinished,
                f.basis
            ));
        }
        if let Some(c) = &census {
            let arrays: Vec<String> = c.arrays.iter().map(u64::to_string).collect();
            out.push_str(&format!(
                "  slurm     {} queued · {} running · {} ended (to ingest) · {} lost{} (arrays {})\n",
                c.queued,
                c.running,
                c.ended,
                c.lost,
                if c.unknown > 0 { format!(" · {} unknown (squeue does not answer)", c.unknown) } else { String::new() },
                arrays.join(", ")
            ));
        }
        if stale > 0 {
            out.push_str(&format!("  {stale} running jobs have no live orchestrator: `sweep run` resumes them\n"));
        }
        for f in &failed {
            out.push_str(&format!("  failed    np={} v={} m/s: {}\n", f["np"], f["v_m_s"], f["error"].as_str().unwrap_or("")));
        }
    }
    Ok(out)
}

/// Computes every fit of a sweep and stores it.
pub async fn fit_and_store(
    store: &Store,
    sweep_id: i64,
    bootstrap: Option<u32>,
    seed: Option<u64>,
) -> anyhow::Result<(Vec<FitRow>, Vec<SpectrumFitRow>)> {
    let settings = stored_spec(store, sweep_id).await?.map(|s| s.fit).unwrap_or_default();
    let fs = FitSpec { bootstrap: bootstrap.unwrap_or(settings.bootstrap), seed: seed.unwrap_or(settings.seed), ..settings };
    check_bootstrap(fs.bootstrap)?;
    let runs = runs_from_rows(&store.rows(sweep_id).await?);
    let (fits, spectra) = compute_fits(&runs, &fs);
    store.store_fits(sweep_id, &fits, &spectra, fs.bootstrap, fs.seed).await?;
    Ok((fits, spectra))
}

/// One fit as JSON (interfaces.md keys plus form, cells, excluded, r2, paper_exponent).
pub fn fit_json(f: &FitRow) -> Value {
    json!({
        "quantity": f.quantity,
        "against": f.against,
        "regime": f.regime,
        "form": f.form,
        "exponent": f.exponent,
        "exponent_ci95": [f.ci_lo, f.ci_hi],
        "prefactor": f.prefactor,
        "points": f.points,
        "cells": f.cells,
        "excluded": f.excluded,
        "r2": f.r2,
        "paper_exponent": paper_exponent(&f.quantity, &f.against, &f.regime),
    })
}

fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "-".into(), |v| format!("{v:.prec$}"))
}

/// The fits as a text table; `brief` leaves out the per-series rows (np=…, v=…).
pub fn fit_table(fits: &[FitRow], spectra: &[SpectrumFitRow], brief: bool) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:<13} {:<7} {:<20} {:>8}  {:<19} {:>10} {:>6}  {:>6}",
        "quantity", "against", "regime", "exponent", "95% CI", "prefactor", "points", "paper"
    );
    for f in fits.iter().filter(|f| !brief || !(f.regime.starts_with("np=") || f.regime.starts_with("v="))) {
        let ci = format!("[{}, {}]", opt(f.ci_lo, 3), opt(f.ci_hi, 3));
        let _ = writeln!(
            out,
            "{:<13} {:<7} {:<20} {:>8.3}  {:<19} {:>10.3e} {:>6}  {:>6}",
            f.quantity,
            f.against,
            f.regime,
            f.exponent,
            ci,
            f.prefactor,
            f.points,
            opt(paper_exponent(&f.quantity, &f.against, &f.regime), 3)
        );
    }
    if fits.is_empty() {
        let _ = writeln!(out, "(no fits: too few finished runs with positive values)");
    }
    if !spectra.is_empty() {
        let _ = writeln!(out, "\nejecta energy spectra f(E) ∝ E/(E+U)³, impacts pooled:");
        let _ = writeln!(out, "{:>6} {:>9} {:>11}  {:<25} {:>7} {:>7}", "np", "v (m/s)", "U (J)", "95% CI (J)", "ejecta", "impacts");
        for s in spectra {
            let ci = format!(
                "[{}, {}]",
                s.u_ci95_j[0].map_or("-".into(), |v| format!("{v:.2e}")),
                s.u_ci95_j[1].map_or("-".into(), |v| format!("{v:.2e}"))
            );
            let _ = writeln!(out, "{:>6} {:>9} {:>11.3e}  {:<25} {:>7} {:>7}", s.np, s.v_m_s, s.u_j, ci, s.ejecta, s.impacts);
        }
    }
    out
}

/// `sweep fit`.
pub async fn fit(args: FitArgs) -> anyhow::Result<u8> {
    // Bad options before the database is opened (the study's own fit.bootstrap is checked when
    // the study is loaded).
    if let Some(b) = args.bootstrap {
        check_bootstrap(b)?;
    }
    let (store, sweep) = open(&args.db).await?;
    let (fits, spectra) = closing(&store, fit_and_store(&store, sweep.id, args.bootstrap, args.seed)).await?;
    if args.json {
        let v: Vec<Value> = fits.iter().map(fit_json).collect();
        emit(&format!("{}\n", serde_json::to_string_pretty(&v)?));
    } else {
        emit(&fit_table(&fits, &spectra, false));
    }
    Ok(0)
}

/// The result columns of `sweep results` (after the job columns), with their accessors.
type Column = (&'static str, fn(&JobRow) -> Option<f64>);
const OBSERVABLES: [Column; 19] = [
    ("impact_energy_j", |r| r.impact_energy_j),
    ("volume_m3", |r| r.volume_m3),
    ("depth_m", |r| r.depth_m),
    ("radius_m", |r| r.radius_m),
    ("aspect_ratio", |r| r.aspect_ratio),
    ("ellipsoid_volume_m3", |r| r.ellipsoid_volume_m3),
    ("yield", |r| r.ejecta_yield),
    ("from_projectile", |r| r.from_projectile),
    ("from_target", |r| r.from_target),
    ("spectrum_u_j", |r| r.spectrum_u_j),
    ("mean_origin_depth_m", |r| r.mean_origin_depth_m),
    ("energy_fraction", |r| r.energy_fraction),
    ("target_grains", |r| r.target_grains),
    ("target_filling_factor", |r| r.target_filling_factor),
    ("target_mean_coordination", |r| r.target_mean_coordination),
    ("surface_z_m", |r| r.surface_z_m),
    ("wall_s", |r| r.wall_s),
    ("particle_steps_per_s", |r| r.particle_steps_per_s),
    ("ingestions", |r| r.ingestions.map(|n| n as f64)),
];

/// A number for CSV: the shortest text that parses back to the same f64, in exponent form for
/// SI-small and large magnitudes (1e-13 J, 3e-16 m³) so columns stay readable.
fn csv_num(x: f64) -> String {
    crate::engine::num(x)
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

fn clusters(result: &Value) -> String {
    orchestrator::frame::ejecta_list(result, "cluster_sizes")
        .and_then(Value::as_object)
        .map(|m| m.iter().map(|(k, v)| format!("{k}:{v}")).collect::<Vec<_>>().join(";"))
        .unwrap_or_default()
}

/// The CSV of `sweep results` (one header line, then one row per job of `rows`; also
/// `results.csv` of `sweep report`).
pub fn results_csv(sweep_name: &str, rows: &[JobRow]) -> String {
    let mut head = vec![
        "job", "sweep", "np", "v_m_s", "shift_x_m", "shift_y_m", "seed", "impact_index", "spectrum", "steps",
        "dt_s", "state", "attempts", "failures",
    ];
    head.extend(OBSERVABLES.iter().map(|c| c.0));
    // `snapshot` and `monomer_radius_factor` last, so that the columns of earlier versions keep
    // their positions (empty for an aggregate projectile).
    // Then the frames of the row's values (orchestrator::frame).
    head.extend(["cluster_sizes", "ejecta_energies", "engine_version", "last_error", "snapshot", "monomer_radius_factor", "box_limited", "ejecta_frame"]);
    let mut out = head.join(",") + "\n";
    for r in rows {
        let result: Value =
            r.result_json.as_deref().and_then(|t| serde_json::from_str(t).ok()).unwrap_or(Value::Null);
        let mut f: Vec<String> = vec![
            r.hash.clone(),
            csv_field(sweep_name),
            r.np.to_string(),
            csv_num(r.v_m_s),
            csv_num(r.shift_x_m),
            csv_num(r.shift_y_m),
            r.seed.to_string(),
            r.impact_index.to_string(),
            r.spectrum.to_string(),
            r.steps.to_string(),
            csv_num(r.dt_s),
            r.state.clone(),
            r.attempt.to_string(),
            r.failures.to_string(),
        ];
        f.extend(OBSERVABLES.iter().map(|c| c.1(r).map(csv_num).unwrap_or_default()));
        f.push(csv_field(&clusters(&result)));
        f.push(orchestrator::frame::ejecta_energies(&result).len().to_string());
        f.push(csv_field(r.engine_version.as_deref().unwrap_or("")));
        f.push(csv_field(r.last_error.as_deref().unwrap_or("")));
        f.push(r.snapshot.to_string());
        f.push(r.monomer_radius_factor().map(csv_num).unwrap_or_default());
        f.push(if r.result_json.is_some() { r.box_limited.to_string() } else { String::new() });
        f.push(if r.result_json.is_some() { orchestrator::frame::ejecta_frame(&result).to_string() } else { String::new() });
        out += &(f.join(",") + "\n");
    }
    out
}

/// `sweep results`.
pub async fn results(args: ResultsArgs) -> anyhow::Result<u8> {
    let (store, sweep) = open(&args.db).await?;
    let rows = closing(&store, async { Ok(store.rows(sweep.id).await?) }).await?;
    match args.format {
        Format::Csv => emit(&results_csv(&sweep.name, &rows)),
        Format::Json => {
            let v: Vec<Value> = rows
                .iter()
                .map(|r| {
                    let result = r.result_json.as_deref().and_then(|t| serde_json::from_str::<Value>(t).ok());
                    let mut obs = serde_json::Map::new();
                    for (name, get) in OBSERVABLES {
                        obs.insert(name.into(), get(r).map_or(Value::Null, Value::from));
                    }
                    json!({
                        "job": r.hash, "sweep": sweep.name, "np": r.np, "v_m_s": r.v_m_s,
                        "shift_m": [r.shift_x_m, r.shift_y_m], "seed": r.seed, "impact_index": r.impact_index,
                        "spectrum": r.spectrum, "snapshot": r.snapshot, "monomer_radius_factor": r.monomer_radius_factor(), "steps": r.steps, "dt_s": r.dt_s, "state": r.state,
                        "attempts": r.attempt, "failures": r.failures, "last_error": r.last_error,
                        "observables": obs,
                        "box_limited": r.result_json.is_some().then_some(r.box_limited),
                        "ejecta_frame": result.as_ref().map(orchestrator::frame::ejecta_frame),
                        "result": result,
                    })
                })
                .collect();
            emit(&format!("{}\n", serde_json::to_string_pretty(&v)?));
        }
    }
    Ok(0)
}

/// Fits (not stored) and figures of a sweep into `dir`.
pub async fn plot_into(store: &Store, sweep_id: i64, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let spec = stored_spec(store, sweep_id).await?;
    let fs = spec.as_ref().map(|s| s.fit.clone()).unwrap_or_default();
    let rows = store.rows(sweep_id).await?;
    let runs = runs_from_rows(&rows);
    let (fits, spectra) = compute_fits(&runs, &fs);
    // Ω from the targets' measured filling factor, else the study's.
    let mut fills: Vec<f64> = rows.iter().filter_map(|r| r.target_filling_factor).filter(|f| *f > 0.0).collect();
    fills.sort_by(|a, b| a.total_cmp(b));
    let filling = fills.get(fills.len() / 2).copied().or(spec.map(|s| s.target.filling)).unwrap_or(0.36);
    let mut files = orchestrator::plot::plot_all(dir, &runs, &fits, &spectra, &fs, filling)?;
    files.extend(orchestrator::plot::plot_timeline(dir, &orchestrator::report::paper::exemplary_timeline(&rows))?);
    files.extend(orchestrator::plot::plot_compaction(dir, &orchestrator::report::paper::exemplary_profiles(&rows))?);
    Ok(files)
}

/// `sweep plot`.
pub async fn plot(args: PlotArgs) -> anyhow::Result<u8> {
    // Bad input before anything is opened: --out must be a directory or not exist yet.
    if args.out.exists() && !args.out.is_dir() {
        return Err(InputError::Option(format!("--out {}: exists and is not a directory", args.out.display())).into());
    }
    let (store, sweep) = open(&args.db).await?;
    let files = closing(&store, plot_into(&store, sweep.id, &args.out)).await?;
    for f in &files {
        emit(&format!("{}\n", f.display()));
    }
    Ok(0)
}

/// `sweep plan`.
pub async fn plan(args: PlanArgs) -> anyhow::Result<u8> {
    let spec = Spec::load(&args.spec)?;
    let compat = match args.compat {
        Some(c) => c,
        None => engine::probe(&config::impact_bin(args.impact_bin.as_deref())?).await?.compat_version,
    };
    let target = TargetParams::from_spec(&spec.target);
    let jobs: Vec<Value> = spec
        .impacts()
        .iter()
        .map(|imp| {
            let p = JobParams::from_impact(&spec, imp);
            json!({
                "job": p.hash(compat), "np": p.np, "v_m_s": p.v_m_s, "shift_m": [p.shift_x_m, p.shift_y_m],
                "seed": p.seed, "impact_index": imp.index, "spectrum": imp.spectrum, "snapshot": imp.snapshot, "steps": p.steps, "dt_s": p.dt_s,
                "monomer_radius_factor": imp.monomer_radius(),
            })
        })
        .collect();
    if args.json {
        let v = json!({
            "name": spec.name, "compat_version": compat, "cells": spec.cells.len(),
            "target": {"hash": target.hash(compat), "side_m": target.side_m, "height_m": target.height_m,
                       "filling": target.filling, "seed": target.seed},
            "jobs": jobs,
        });
        emit(&format!("{}\n", serde_json::to_string_pretty(&v)?));
    } else {
        let mut out = format!(
            "{}: {} cells, {} jobs, {} steps of {:e} s, target {} (compat {compat})\n",
            spec.name,
            spec.cells.len(),
            jobs.len(),
            spec.run.steps,
            spec.run.dt_s,
            &target.hash(compat)[..16]
        );
        for (imp, j) in spec.impacts().iter().zip(&jobs) {
            let _ = writeln!(
                out,
                "  {}  np={:<4} v={:<6} impact {}{}{}{}",
                &j["job"].as_str().unwrap_or("")[..16],
                imp.np,
                imp.v_m_s,
                imp.index,
                if imp.spectrum { "  (spectrum)" } else { "" },
                if imp.snapshot { format!("  (snapshot at {} steps)", imp.steps) } else { String::new() },
                imp.monomer_radius().map(|k| format!("  (monomer of {k} R)")).unwrap_or_default()
            );
        }
        emit(&out);
    }
    Ok(0)
}
