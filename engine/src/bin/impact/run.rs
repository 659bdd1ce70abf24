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

use engine::contact::ContactOptions;
use engine::error::{EngineError, ParamError};
use engine::io::checkpoint::{self, atomic_write, checkpoint_path, list_checkpoints};
use engine::io::dump::{read_dump, write_dump};
use engine::pipeline::{Simulation, StepSettings};
use engine::scenes::impact::{RunEnd, RunHooks, RunPlan, run_loop};
use engine::scenes::projectile::{MAX_PROJECTILE_GRAINS, ProjectileSpec, cut_projectile, impact_energy_j, launch};
use engine::scenes::snapshot::{from_snapshot, to_snapshot};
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
}

/// Runs the subcommand.
pub fn run(args: RunArgs) -> anyhow::Result<()> {
    if let Some(n) = args.threads {
        if n == 0 {
            return Err(ParamError::new("threads", "must be at least 1").into());
        }
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().ok();
    }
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
    let settings = StepSettings { dt_s: args.dt, skin_m, candidate_skin_m };
    settings.validate()?;
    let options: ContactOptions = serde_json::from_str(&args.contact_options)
        .map_err(|e| crate::UsageError(format!("--contact-options: {e}")))?;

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
    };
    let run_key = format!("{:x}", Sha256::digest(serde_json::to_vec(&identity)?));
    let spec = ProjectileSpec { grains: args.np, speed_m_s: args.v, shift_m: [args.shift_x, args.shift_y], seed: args.seed };

    let resumable = args.resume && !list_checkpoints(&args.out).is_empty();
    let (mut sim, mut first_contact, impact_xy, target_summary) = if resumable {
        resume(&args.out, &run_key)?
    } else {
        let snapshot = read_dump(&args.target)?;
        let (mut grains, domain) = from_snapshot(&snapshot, r, &args.target.display().to_string())?;
        check_projectile_fits(&material, args.np, &domain)?;
        let target_summary = summarize_target(&grains, &domain, &material, &args.target);
        let shape = cut_projectile(&material, args.np, 0.36, args.seed)?;
        let impact_xy = launch(&mut grains, &domain, &material, &shape, &spec)?;
        let mut sim = Simulation::new(material, options, domain, grains, settings)?;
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
        write_dump(&args.out.join("initial.dump"), &to_snapshot(&sim.grains, &sim.domain, r, 0))?;
        (sim, None, impact_xy, target_summary)
    };
    sim.track_energy();

    let plan = RunPlan { total_steps, dump_every: args.dump_every, checkpoint_every: args.checkpoint_every, ..RunPlan::default() };
    let mut hooks = FileHooks { dir: args.out.clone(), options, run_key: run_key.clone(), progress: Progress::new("impact", total_steps, sim.step) };
    let wall = Instant::now();
    let start_step = sim.step;
    let end = run_loop(&mut sim, &plan, &mut first_contact, &mut hooks)?;
    hooks.progress.finish();
    if end == RunEnd::Interrupted {
        return Err(crate::Interrupted(sim.step).into());
    }
    let wall_s = wall.elapsed().as_secs_f64();

    write_dump(&args.out.join("final.dump"), &to_snapshot(&sim.grains, &sim.domain, r, sim.step))?;
    let energy = sim.energy();
    let ledger = sim.ledger.unwrap_or_default();
    let e_tot = impact_energy_j(args.np, args.v, &material);
    let run_meta: serde_json::Value = serde_json::from_slice(&fs::read(args.out.join("run.json"))?)?;
    let initial_energy: engine::pipeline::EnergyParts = serde_json::from_value(run_meta["initial_energy"].clone())?;
    // Budget closure (issue 8): E_mech(end) + energy lost − E_mech(start), relative to E_tot.
    let closure = (energy.total_j() + ledger.lost_j() - initial_energy.total_j()) / e_tot;
    let analysis = analyze_run_dir(&args.out, impact_xy, e_tot)?;
    let result = json!({
        "np": args.np,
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
            },
            "neighbor_builds": sim.pairs.builds,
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

/// Refuses, before the projectile is cut (which builds a source block of the projectile's size),
/// an N_p whose aggregate clearly cannot fit the target's periodic box: the same test as
/// `launch` (2 × extent + 4 R ≤ side), with the extent estimated from the aggregate's nominal
/// radius r_p = R (N_p/φ)^{1/3}, 10 % smaller so that only hopeless sizes are refused here.
fn check_projectile_fits(material: &Material, np: usize, domain: &engine::domain::Domain) -> Result<(), ParamError> {
    let r = material.grain_radius_m;
    let r_p = engine::scenes::projectile::projectile_radius_m(np, 0.36, r);
    let side = domain.period_x_m.min(domain.period_y_m);
    if np > 1 && 2.0 * (0.9 * r_p + r) + 4.0 * r > side {
        return Err(ParamError::new(
            "np",
            format!("a projectile of {np} grains (≈ {:.2e} m across) does not fit the {side:.2e} m target: it would touch its own periodic image", 2.0 * (r_p + r)),
        ));
    }
    Ok(())
}

/// The analysis of physics.md §9 on the run's initial and final snapshots.
fn analyze_run_dir(dir: &Path, impact_xy: [f64; 2], impact_energy_j: f64) -> anyhow::Result<serde_json::Value> {
    let initial = read_dump(&dir.join("initial.dump"))?;
    let final_ = read_dump(&dir.join("final.dump"))?;
    let opts = engine::analysis::AnalysisOptions {
        impact_xy_m: Some(impact_xy),
        impact_energy_j: Some(impact_energy_j),
        ..engine::analysis::AnalysisOptions::default()
    };
    let analysis = engine::analysis::analyze(&initial, &final_, &opts)?;
    Ok(serde_json::to_value(&analysis)?)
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
fn resume(dir: &Path, run_key: &str) -> anyhow::Result<(Simulation, Option<u64>, [f64; 2], serde_json::Value)> {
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
                let first_contact = read_first_contact(dir, sim.step);
                eprintln!("impact: resuming from {} (step {})", path.display(), sim.step);
                return Ok((sim, first_contact, impact_xy, meta["target"].clone()));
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

fn read_first_contact(dir: &Path, step: u64) -> Option<u64> {
    let v: serde_json::Value = serde_json::from_slice(&fs::read(first_contact_file(dir, step)).ok()?).ok()?;
    v["first_contact_step"].as_u64()
}

struct FileHooks {
    dir: PathBuf,
    options: ContactOptions,
    run_key: String,
    progress: Progress,
}

impl RunHooks for FileHooks {
    fn frame(&mut self, sim: &Simulation) -> Result<(), EngineError> {
        let frames = self.dir.join("frames");
        fs::create_dir_all(&frames).map_err(|e| EngineError::io("creating frames/", e))?;
        write_dump(&frames.join(format!("step-{:09}.dump", sim.step)), &to_snapshot(&sim.grains, &sim.domain, sim.material.grain_radius_m, sim.step))
    }

    fn checkpoint(&mut self, sim: &Simulation, first_contact_step: Option<u64>) -> Result<(), EngineError> {
        // The side file first: a checkpoint without it would lose t₀ on resume.
        atomic_write(&first_contact_file(&self.dir, sim.step), json!({"first_contact_step": first_contact_step}).to_string().as_bytes())?;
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
}
