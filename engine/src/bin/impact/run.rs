//! `impact run`: one impact from a target file (interfaces.md).
//!
//! Files in `--out DIR`: `run.json` (the parameters, written at start), `initial.dump`,
//! `checkpoint-<step>.bin` (the newest two, while running), `frames/step-<n>.dump` (with
//! `--dump-every`), and at the end `final.dump` and `result.json` (written last, atomically:
//! its presence means the run is complete).

use anyhow::Context;
use serde_json::json;
use sha2::{Digest, Sha256};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

use engine::contact::{ContactOptions, Vec3};
use engine::error::{EngineError, ParamError};
use engine::io::checkpoint::{self, atomic_write, checkpoint_path, list_checkpoints};
use engine::io::dump::{read_dump, write_dump};
use engine::pipeline::{Simulation, StepSettings};
use engine::scenes::impact::{RunEnd, RunHooks, RunPlan, run_loop};
use engine::scenes::projectile::{MAX_PROJECTILE_GRAINS, ProjectileSpec, cut_projectile, impact_energy_j, launch, launch_grains_of_radius};
use engine::scenes::snapshot::{from_snapshot, sim_snapshot};
use engine::scenes::settle::{EarlyStopSettings, Settle, StopReport};
use engine::sleep::SleepSettings;
use engine::{AdhesionPreset, Material};

use crate::progress::Progress;

/// Options of `impact run`.
#[derive(clap::Args)]
pub struct RunArgs {
    /// Target dump (from `impact target`).
    #[arg(long)]
    target: PathBuf,
    /// Number of projectile grains N_p (1–5000; the paper: 1–500).
    #[arg(long, allow_hyphen_values = true)]
    np: usize,
    /// Impact speed (m/s).
    #[arg(long, allow_hyphen_values = true)]
    v: f64,
    /// Make the projectile one sphere of this many grain radii instead of an aggregate (with
    /// --np 1; the earlier study the paper compares with used 3: [P §3.3], physics.md §10 #40).
    /// Reference mode only (not with --fast, --early-stop or --sleep).
    #[arg(long, allow_hyphen_values = true)]
    monomer_radius: Option<f64>,
    /// Shift of the impact point from the box centre in x (m).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    shift_x: f64,
    /// Shift of the impact point from the box centre in y (m).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    shift_y: f64,
    /// Seed of the projectile's source realisation.
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    seed: u64,
    /// Simulated time from launch (s); default 20e-6 (the paper's 400,000 steps of 50 ps).
    #[arg(long, conflicts_with = "steps", allow_hyphen_values = true)]
    duration: Option<f64>,
    /// Number of steps from launch (instead of --duration).
    #[arg(long, allow_hyphen_values = true)]
    steps: Option<u64>,
    /// Time step (s).
    #[arg(long, default_value_t = 5e-11, allow_hyphen_values = true)]
    dt: f64,
    /// Verlet skin (m); default 0.1 R, at most 2 R.
    #[arg(long, allow_hyphen_values = true)]
    skin: Option<f64>,
    /// Candidate skin of the cell search (m), ≥ --skin; default max(0.5 R, skin).
    #[arg(long, allow_negative_numbers = true)]
    candidate_skin: Option<f64>,
    /// Keep the pair list with the classic uniform skin instead of the velocity-adaptive skins
    /// (engine::neighbor::skins). The results are the same bits (positions are wrapped on their
    /// own schedule, engine::neighbor::wrap); only the cost differs. For measurements.
    #[arg(long)]
    classic_skins: bool,
    /// The default since the adaptive skins no longer change results; accepted for old scripts.
    #[arg(long, hide = true, conflicts_with = "classic_skins")]
    adaptive_skins: bool,
    /// Adhesion preset (eq2 or dmt-reduced).
    #[arg(long, default_value = "eq2")]
    adhesion: String,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Write a trajectory frame every N steps (0: none).
    #[arg(long, default_value_t = 0)]
    dump_every: u64,
    /// Write a checkpoint every N steps (0: only when signalled).
    #[arg(long, default_value_t = 20_000)]
    checkpoint_every: u64,
    /// Continue from the newest valid checkpoint in --out.
    #[arg(long)]
    resume: bool,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Contact-model choices as JSON (fields of ContactOptions, e.g. '{"clamp_repulsion":true}'):
    /// damping_factor, clamp_repulsion, sliding_yield_factor, sliding_lever_arm
    /// ("half-distance" | "grain-radius"), normal_only, no_yielding, adhesion_crossing_correction.
    #[arg(long, default_value = "{}")]
    contact_options: String,
    /// Fast mode: --early-stop with its default criteria (what results/bench/ measured as
    /// safe; --sleep is separate because the ringing, drifting bed of an impact keeps most
    /// grains awake).
    #[arg(long)]
    fast: bool,
    /// Quiescent grains leave the force and integration loops and wake when pushed (issue 7;
    /// error against the reference mode in results/bench/).
    #[arg(long)]
    sleep: bool,
    /// Sleep thresholds as JSON (implies --sleep): speed_m_s, wake_force_fraction, check_every,
    /// quiet_checks.
    #[arg(long)]
    sleep_options: Option<String>,
    /// End the run once crater and ejecta have settled, carrying the free-flying ejecta
    /// ballistically to the end time (issue 7; the reason and every check go to result.json).
    #[arg(long)]
    early_stop: bool,
    /// Early-stop criteria as JSON (implies --early-stop): check_every_s, min_time_s,
    /// bed_kinetic_fraction, crater_tolerance, yield_tolerance, stable_checks (checks the crater and
    /// yield must agree with; default 1).
    #[arg(long)]
    early_stop_options: Option<String>,
}

/// The parameters that define a run; their hash keys checkpoints to it.
#[derive(serde::Serialize)]
struct RunIdentity<'a> {
    target_sha256: &'a str,
    np: usize,
    v_m_s: f64,
    shift_m: [f64; 2],
    seed: u64,
    total_steps: u64,
    dt_s: f64,
    skin_m: f64,
    candidate_skin_m: f64,
    adhesion: AdhesionPreset,
    options: ContactOptions,
    compat_version: u32,
    /// Absent in the reference mode, so reference runs keep their keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    sleep: Option<SleepSettings>,
    #[serde(skip_serializing_if = "Option::is_none")]
    early_stop: Option<EarlyStopSettings>,
    /// Absent for aggregate projectiles, so their runs keep their keys.
    #[serde(skip_serializing_if = "Option::is_none")]
    monomer_radius_factor: Option<f64>,
}

/// Runs the subcommand on a pool of `--threads` threads ([`crate::in_pool`]).
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    if args.threads == Some(0) {
        return Err(ParamError::new("threads", "must be at least 1").into());
    }
    crate::in_pool(args.threads, move || run_in_pool(args))
}

fn run_in_pool(args: RunArgs) -> anyhow::Result<()> {
    let material = Material::silica().with_adhesion(AdhesionPreset::parse(&args.adhesion)?);
    let r = material.grain_radius_m;
    positive("v", args.v)?;
    positive("dt", args.dt)?;
    if args.np == 0 {
        return Err(ParamError::new("np", "must be at least 1").into());
    }
    if args.np > MAX_PROJECTILE_GRAINS {
        return Err(ParamError::new("np", format!("{} is outside 1..={MAX_PROJECTILE_GRAINS}", args.np)).into());
    }
    crate::check_speed(&material, args.v)?;
    if let Some(k) = args.monomer_radius {
        engine::limits::check_monomer_radius("monomer-radius", k)?;
        if args.np != 1 {
            return Err(ParamError::new("monomer-radius", format!("a monomer projectile is one grain: needs --np 1, got {}", args.np)).into());
        }
        if args.fast || args.early_stop || args.early_stop_options.is_some() || args.sleep || args.sleep_options.is_some() {
            // Both read the contact graph of the equal-sphere list, which never holds the large
            // grain's contacts (engine::large_grain).
            return Err(ParamError::new("monomer-radius", "runs in reference mode only: drop --fast, --early-stop and --sleep").into());
        }
    }
    let total_steps = match (args.steps, args.duration) {
        (Some(0), _) => return Err(ParamError::new("steps", "must be at least 1").into()),
        (Some(s), _) if s > crate::MAX_STEPS => {
            return Err(ParamError::new("steps", format!("{s} exceeds {} steps", crate::MAX_STEPS)).into());
        }
        (Some(s), _) => s,
        (None, d) => {
            let d = d.unwrap_or(20e-6);
            positive("duration", d)?;
            let steps = (d / args.dt).round().max(1.0);
            if steps > crate::MAX_STEPS as f64 {
                return Err(ParamError::new(
                    "duration",
                    format!("{d:e} s at dt = {:e} s is {steps:.2e} steps, more than {:e}", args.dt, crate::MAX_STEPS as f64),
                )
                .into());
            }
            steps as u64
        }
    };
    let skin_m = args.skin.unwrap_or(0.1 * r);
    positive("skin", skin_m)?;
    if skin_m > 2.0 * r {
        // A skin beyond a grain diameter only makes the pair list larger (physics.md §4: 0.1 R).
        return Err(ParamError::new("skin", format!("{skin_m:e} m exceeds 2 R = {:e} m", 2.0 * r)).into());
    }
    crate::check_time_step(&material, args.v, args.dt)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(crate::UsageError(format!("--out {}: exists and is not a directory", args.out.display())).into());
    }
    let candidate_skin_m = args.candidate_skin.unwrap_or((0.5 * r).max(skin_m));
    if !(candidate_skin_m.is_finite() && candidate_skin_m >= skin_m && candidate_skin_m <= 2.0 * r) {
        return Err(ParamError::new(
            "candidate-skin",
            format!("{candidate_skin_m:e} m must lie between the skin {skin_m:e} m and 2 R = {:e} m", 2.0 * r),
        )
        .into());
    }
    let settings = StepSettings { dt_s: args.dt, skin_m, candidate_skin_m, ..StepSettings::default() };
    let settings = if args.classic_skins { settings.with_classic_skins() } else { settings };
    settings.validate()?;
    let options: ContactOptions = serde_json::from_str(&args.contact_options)
        .map_err(|e| crate::UsageError(format!("--contact-options: {e}")))?;
    let sleep: Option<SleepSettings> = optional_settings("--sleep-options", args.sleep_options.as_deref(), args.sleep)?;
    if let Some(s) = &sleep {
        s.validate()?;
    }
    let early_stop: Option<EarlyStopSettings> = optional_settings("--early-stop-options", args.early_stop_options.as_deref(), args.early_stop || args.fast)?;
    if let Some(s) = &early_stop {
        s.validate()?;
    }

    let target_bytes = fs::read(&args.target).map_err(|e| EngineError::Input {
        path: args.target.display().to_string(),
        reason: format!("cannot read the target: {e}"),
    })?;
    let target_sha = format!("{:x}", Sha256::digest(&target_bytes));
    let identity = RunIdentity {
        target_sha256: &target_sha,
        np: args.np,
        v_m_s: args.v,
        shift_m: [args.shift_x, args.shift_y],
        seed: args.seed,
        total_steps,
        dt_s: args.dt,
        skin_m,
        candidate_skin_m,
        adhesion: material.adhesion,
        options,
        compat_version: engine::COMPAT_VERSION,
        sleep,
        early_stop,
        monomer_radius_factor: args.monomer_radius,
    };
    let run_key = format!("{:x}", Sha256::digest(serde_json::to_vec(&identity)?));
    let spec = ProjectileSpec { grains: args.np, speed_m_s: args.v, shift_m: [args.shift_x, args.shift_y], seed: args.seed };

    let resumable = args.resume && !list_checkpoints(&args.out).is_empty();
    let (mut sim, mut first_contact, impact_xy, target_summary, probes) = if resumable {
        resume(&args.out, &run_key)?
    } else {
        let snapshot = read_dump(&args.target)?;
        let (mut grains, domain) = from_snapshot(&snapshot, r, &args.target.display().to_string())?;
        engine::limits::check_projectile_fits(&material, args.np, domain.period_x_m.min(domain.period_y_m))?;
        let target_summary = summarize_target(&grains, &domain, &material, &args.target);
        let (impact_xy, mut sim) = match args.monomer_radius {
            None => {
                let shape = cut_projectile(&material, args.np, 0.36, args.seed)?;
                let impact_xy = launch(&mut grains, &domain, &material, &shape, &spec)?;
                (impact_xy, Simulation::new(material, options, domain, grains, settings)?)
            }
            Some(k) => {
                let impact_xy = launch_grains_of_radius(&mut grains, &domain, &material, &[Vec3::zeros()], &spec, k * r)?;
                let mut sim = Simulation::new(material, options, domain, grains, settings)?;
                sim.add_large_grain(sim.grains.len() - 1, k * r, &options)?;
                (impact_xy, sim)
            }
        };
        // A target with grains on top of each other (or any non-finite force) would only fail at
        // the first guard, after the output exists: it is bad input.
        engine::scenes::impact::guard(&sim, RunPlan::default().max_overlap_fraction).map_err(|e| match e {
            EngineError::Unstable { grain, cause, .. } => {
                EngineError::Input { path: args.target.display().to_string(), reason: format!("grain {grain} at launch: {cause}") }
            }
            other => other,
        })?;
        let initial_energy = sim.energy();
        // Everything is valid: only now touch the output directory.
        fs::create_dir_all(&args.out).with_context(|| format!("creating {}", args.out.display()))?;
        let run_json = json!({"identity": identity, "run_key": run_key, "impact_xy_m": impact_xy, "target": target_summary, "initial_energy": initial_energy});
        atomic_write(&args.out.join("run.json"), serde_json::to_string_pretty(&run_json)?.as_bytes())?;
        write_dump(&args.out.join("initial.dump"), &sim_snapshot(&sim, &sim.grains, 0))?;
        (sim, None, impact_xy, target_summary, Vec::new())
    };
    sim.track_energy();
    if let (Some(settings), None) = (sleep, &sim.sleep) {
        sim.enable_sleep(settings)?;
    }

    let plan = RunPlan { total_steps, dump_every: args.dump_every, checkpoint_every: args.checkpoint_every, ..RunPlan::default() };
    // A monomer of k grain radii weighs k³ grains.
    let e_tot = impact_energy_j(args.np, args.v, &material) * args.monomer_radius.map_or(1.0, |k| k * k * k);
    let settle = match early_stop {
        Some(settings) => Some(EarlyStop {
            monitor: Settle { probes, ..Settle::new(settings)? },
            initial: read_dump(&args.out.join("initial.dump"))?,
            options: analysis_options(impact_xy, e_tot),
            impact_energy_j: e_tot,
            total_steps,
            report: None,
        }),
        None => None,
    };
    let mut hooks = FileHooks { dir: args.out.clone(), options, run_key: run_key.clone(), progress: Progress::new("impact", total_steps, sim.step), settle };
    let wall = Instant::now();
    let start_step = sim.step;
    let end = run_loop(&mut sim, &plan, &mut first_contact, &mut hooks)?;
    hooks.progress.finish();
    if end == RunEnd::Interrupted {
        return Err(crate::Interrupted(sim.step).into());
    }
    let wall_s = wall.elapsed().as_secs_f64();

    let early: Option<StopReport> = hooks.settle.as_mut().and_then(|s| s.report.take());
    if let Some(report) = &early {
        // The free clusters fly on to the end time; the bed is left as it settled.
        let projected = engine::scenes::settle::project_free_clusters(&sim, report.projected_to_s).grains;
        write_dump(&args.out.join("final.dump"), &sim_snapshot(&sim, &projected, total_steps))?;
        eprintln!("impact: stopped early at step {} of {total_steps}: {}", sim.step, report.reason);
    } else {
        write_dump(&args.out.join("final.dump"), &sim_snapshot(&sim, &sim.grains, sim.step))?;
    }
    let energy = sim.energy();
    let ledger = sim.ledger.unwrap_or_default();
    let run_meta: serde_json::Value = serde_json::from_slice(&fs::read(args.out.join("run.json"))?)?;
    let initial_energy: engine::pipeline::EnergyParts = serde_json::from_value(run_meta["initial_energy"].clone())?;
    // Budget closure (issue 8): E_mech(end) + energy lost − E_mech(start), relative to E_tot.
    let closure = (energy.total_j() + ledger.lost_j() - initial_energy.total_j()) / e_tot;
    let analysis = analyze_run_dir(&args.out, impact_xy, e_tot)?;
    let result = json!({
        "np": args.np,
        "monomer_radius_factor": args.monomer_radius,
        "v_m_s": args.v,
        "shift_m": [args.shift_x, args.shift_y],
        "seed": args.seed,
        "impact_energy_j": e_tot,
        "target": target_summary,
        "crater": analysis.get("crater"),
        "ejecta": analysis.get("ejecta"),
        "analysis": analysis,
        "energy": {
            "kinetic_translational_j": energy.translational_j,
            "kinetic_rotational_j": energy.rotational_j,
            "normal_potential_j": energy.normal_potential_j,
            "spring_potential_j": energy.spring_potential_j,
            "ledger": ledger,
            "initial": initial_energy,
            "budget_closure_relative": closure,
        },
        "run": {
            "steps": sim.step,
            "dt_s": args.dt,
            "simulated_s": sim.time_s(),
            "first_contact_s": first_contact.map(|s| s as f64 * args.dt),
            "wall_s": wall_s,
            "particle_steps_per_s": sim.grains.len() as f64 * (sim.step - start_step) as f64 / wall_s.max(1e-9),
            "resumed_from_step": (start_step > 0).then_some(start_step),
            "phase_times_s": {
                "neighbor": sim.times.neighbor.as_secs_f64(),
                "pair": sim.times.pair.as_secs_f64(),
                "gather": sim.times.gather.as_secs_f64(),
                "integrate": sim.times.integrate.as_secs_f64(),
                "sleep": sim.times.sleep.as_secs_f64(),
            },
            "neighbor_builds": sim.pairs.builds,
            "cell_searches": sim.pairs.searches,
            "local_cell_searches": sim.pairs.local_searches,
            "box_wraps": sim.wrap.wraps,
            "planned_steps": total_steps,
            "work": sim.work,
            "state_heap_bytes": sim.heap_bytes(),
            "state_heap_bytes_per_grain": sim.heap_bytes() as f64 / sim.grains.len() as f64,
            "early_stop": early,
            "early_stop_probes": hooks.settle.as_ref().map(|s| &s.monitor.probes),
            "sleep": sim.sleep.as_ref().map(|sl| {
                let (awake, halo, asleep) = sl.counts();
                json!({"settings": sl.settings, "wakes": sl.wakes, "final_awake": awake, "final_halo": halo, "final_asleep": asleep})
            }),
            "engine_version": engine::ENGINE_VERSION,
            "compat_version": engine::COMPAT_VERSION,
            "run_key": run_key,
        },
    });
    atomic_write(&args.out.join("result.json"), serde_json::to_string_pretty(&result)?.as_bytes())?;
    // The run is complete: its checkpoints (and their first-contact side files) are no longer needed.
    for (step, path) in list_checkpoints(&args.out) {
        let _ = fs::remove_file(path);
        let _ = fs::remove_file(first_contact_file(&args.out, step));
    }
    eprintln!("impact: done, {} steps in {:.1} s → {}", sim.step - start_step, wall_s, args.out.join("result.json").display());
    Ok(())
}

/// The analysis of physics.md §9 on the run's initial and final snapshots.
pub(crate) fn analyze_run_dir(dir: &Path, impact_xy: [f64; 2], impact_energy_j: f64) -> anyhow::Result<serde_json::Value> {
    let initial = read_dump(&dir.join("initial.dump"))?;
    let final_ = read_dump(&dir.join("final.dump"))?;
    let opts = analysis_options(impact_xy, impact_energy_j);
    let analysis = engine::analysis::analyze(&initial, &final_, &opts)?;
    Ok(serde_json::to_value(&analysis)?)
}

/// Settings of an optional mode: parsed from its JSON option when given (which turns the mode
/// on), the defaults when only its flag is set, none otherwise.
fn optional_settings<T: Default + serde::de::DeserializeOwned>(option: &str, json: Option<&str>, flag: bool) -> anyhow::Result<Option<T>> {
    match json {
        Some(json) => Ok(Some(serde_json::from_str(json).map_err(|e| crate::UsageError(format!("{option}: {e}")))?)),
        None => Ok(flag.then(T::default)),
    }
}

fn analysis_options(impact_xy: [f64; 2], impact_energy_j: f64) -> engine::analysis::AnalysisOptions {
    engine::analysis::AnalysisOptions {
        impact_xy_m: Some(impact_xy),
        impact_energy_j: Some(impact_energy_j),
        ..engine::analysis::AnalysisOptions::default()
    }
}

fn positive(name: &'static str, v: f64) -> Result<(), ParamError> {
    if v.is_finite() && v > 0.0 { Ok(()) } else { Err(ParamError::new(name, format!("must be a positive finite number, got {v}"))) }
}

/// What the result records about the target.
fn summarize_target(grains: &engine::grains::Grains, domain: &engine::domain::Domain, material: &Material, path: &Path) -> serde_json::Value {
    let stats: Option<serde_json::Value> = fs::read(crate::sidecar(path)).ok().and_then(|b| serde_json::from_slice(&b).ok());
    let c = engine::scenes::target::coordination_numbers(&grains.pos, domain, material.grain_radius_m);
    let mean_c = c.iter().sum::<usize>() as f64 / c.len().max(1) as f64;
    json!({
        "path": path.display().to_string(),
        "grains": grains.len(),
        "filling_factor": stats.as_ref().and_then(|s| s.get("filling_factor")).cloned(),
        "mean_coordination": stats.as_ref().and_then(|s| s.get("mean_coordination")).cloned().unwrap_or(json!(mean_c)),
        "mean_coordination_all_grains": mean_c,
        "surface_z_m": stats.as_ref().and_then(|s| s.get("surface_z_m")).cloned(),
        "side_m": domain.period_x_m,
    })
}

/// Loads the newest valid checkpoint (a corrupted one is reported and skipped).
#[allow(clippy::type_complexity)]
fn resume(dir: &Path, run_key: &str) -> anyhow::Result<(Simulation, Option<u64>, [f64; 2], serde_json::Value, Vec<engine::scenes::settle::SettleProbe>)> {
    let meta: serde_json::Value = serde_json::from_slice(&fs::read(dir.join("run.json")).context("reading run.json")?)?;
    if meta["run_key"].as_str() != Some(run_key) {
        return Err(EngineError::Input {
            path: dir.display().to_string(),
            reason: "holds a run with other parameters; choose another --out or drop --resume".into(),
        }
        .into());
    }
    let impact_xy = [meta["impact_xy_m"][0].as_f64().unwrap_or(0.0), meta["impact_xy_m"][1].as_f64().unwrap_or(0.0)];
    let mut last_error = None;
    for (_, path) in list_checkpoints(dir) {
        match checkpoint::read_checkpoint(&path, run_key) {
            Ok((sim, _options)) => {
                let side = read_side_file(dir, sim.step);
                let first_contact = side["first_contact_step"].as_u64();
                let probes = serde_json::from_value(side["settle_probes"].clone()).unwrap_or_default();
                eprintln!("impact: resuming from {} (step {})", path.display(), sim.step);
                return Ok((sim, first_contact, impact_xy, meta["target"].clone(), probes));
            }
            Err(e) => {
                eprintln!("impact: skipping checkpoint {}: {e}", path.display());
                last_error = Some(e);
            }
        }
    }
    Err(last_error.map(anyhow::Error::from).unwrap_or_else(|| anyhow::anyhow!("no checkpoint in {}", dir.display())))
}

fn first_contact_file(dir: &Path, step: u64) -> PathBuf {
    dir.join(format!("checkpoint-{step:012}.json"))
}

/// The checkpoint's side file: the step of first contact and the early-stop checks so far.
fn read_side_file(dir: &Path, step: u64) -> serde_json::Value {
    fs::read(first_contact_file(dir, step)).ok().and_then(|b| serde_json::from_slice(&b).ok()).unwrap_or_default()
}

/// The early-stop monitor with what its checks need.
struct EarlyStop {
    monitor: Settle,
    initial: engine::io::dump::Snapshot,
    options: engine::analysis::AnalysisOptions,
    impact_energy_j: f64,
    total_steps: u64,
    report: Option<StopReport>,
}

struct FileHooks {
    dir: PathBuf,
    options: ContactOptions,
    run_key: String,
    progress: Progress,
    settle: Option<EarlyStop>,
}

impl RunHooks for FileHooks {
    fn frame(&mut self, sim: &Simulation) -> Result<(), EngineError> {
        let frames = self.dir.join("frames");
        fs::create_dir_all(&frames).map_err(|e| EngineError::io("creating frames/", e))?;
        write_dump(&frames.join(format!("step-{:09}.dump", sim.step)), &sim_snapshot(sim, &sim.grains, sim.step))
    }

    fn checkpoint(&mut self, sim: &Simulation, first_contact_step: Option<u64>) -> Result<(), EngineError> {
        // The side file first: a checkpoint without it would lose t₀ on resume.
        let probes = self.settle.as_ref().map(|s| &s.monitor.probes);
        atomic_write(&first_contact_file(&self.dir, sim.step), json!({"first_contact_step": first_contact_step, "settle_probes": probes}).to_string().as_bytes())?;
        checkpoint::write_checkpoint(&checkpoint_path(&self.dir, sim.step), sim, &self.options, &self.run_key)?;
        // Keep the newest two: if the newest is damaged, the one before still resumes the run.
        for (step, path) in list_checkpoints(&self.dir).into_iter().skip(2) {
            let _ = fs::remove_file(path);
            let _ = fs::remove_file(first_contact_file(&self.dir, step));
        }
        Ok(())
    }

    fn progress(&mut self, sim: &Simulation, total_steps: u64) {
        self.progress.update(sim.step, total_steps, sim.time_s());
    }

    fn settled(&mut self, sim: &Simulation) -> Result<bool, EngineError> {
        let Some(s) = self.settle.as_mut() else { return Ok(false) };
        if !s.monitor.due(sim.step, sim.settings.dt_s) || sim.step >= s.total_steps {
            return Ok(false);
        }
        s.report = s.monitor.check(sim, &s.initial, &s.options, s.impact_energy_j, s.total_steps)?;
        if let Some(p) = s.monitor.probes.last() {
            let sleeping = sim.sleep.as_ref().map_or(String::new(), |sl| {
                let (awake, halo, asleep) = sl.counts();
                format!("; grains awake {awake}, halo {halo}, asleep {asleep}")
            });
            eprintln!(
                "impact: step {}: unsettled kinetic energy {:.2e} E_tot, bed drift {:.3} m/s, {} free grains ({} returning), crater {:?}, yield {:?}{sleeping}",
                p.step, p.bed_kinetic_fraction, p.bed_drift_z_m_s, p.free_grains, p.returning_grains, p.crater, p.yield_grains
            );
        }
        Ok(s.report.is_some())
    }
}
