//! Throughput benchmark of the step pipeline (issue 2): a loose packing of ~69,000 grains at
//! φ = 0.36 in the paper's 70.7 µm periodic box (random sticky insertion, physics.md §8) hit by a
//! 50-grain projectile at 150 m/s, full contact model, 50 ps steps. Prints particle-steps per
//! second with the phase breakdown (neighbour / pair / gather / integrate) on 1 and 2 threads,
//! the median of `--repeat` runs each, and the 2-thread speed-up measured in the same run.
//!
//!     cargo run --release -p engine --bin bench-step -- [--side 70.7e-6] [--steps 1000] [--repeat 3]
//!         [--skin 7.6e-8] [--candidate-skin 3.8e-7] [--settings JSON] [--ledger] [--threads 1,2]
//!         [--write-dump PATH] [--read-dump PATH] [--read-checkpoint PATH]
//!
//! `--settings` overrides fields of the step settings (`engine::pipeline::StepSettings`), e.g.
//! `--settings '{"skin_reach_steps": 0, "candidate_reach_steps": 0}'` for the classic uniform skins.
//! `--threads` picks the pool sizes to measure (default 1 and 2). Every run also prints a
//! digest of its final state (positions, velocities, spins): equal digests mean bit-identical
//! trajectories, so a kernel change can be checked against the previous binary.
//! `--write-dump PATH` also writes the scene's initial state as a LAMMPS text dump, so that
//! `results/bench/lammps_side_by_side.py --bench-scene` can run LAMMPS on this very scene.
//! `--read-dump PATH` runs on the state of a dump instead (e.g. the `initial.dump` of an `impact
//! run`: the relaxed paper target with its projectile launched), so that the side by side can
//! compare the model alone on that target (`lammps_side_by_side.py --model-only`).
//! `--read-checkpoint PATH` runs on the state of an `impact run` checkpoint instead, contact
//! histories and list included (the run key is read from the run directory's run.json): the
//! late phase of an impact as it is, where a dump would restart every contact's springs. Its
//! settings are the checkpoint's, with `--settings` applied on top.

use std::time::Instant;

use engine::contact::{ContactOptions, Vec3};
use engine::grains::{Grains, kind};
use engine::material::Material;
use engine::pipeline::{PhaseTimes, Simulation, StepSettings};
use engine::scenes::placement::Placement;
use engine::scenes::projectile::{ProjectileSpec, cut_projectile, launch};
use engine::scenes::target::sort_by_cells;

/// The value after `name` on the command line, if given.
fn arg_text(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).cloned()
}

fn arg(name: &str, default: f64) -> f64 {
    arg_text(name).map(|v| v.parse().expect("number")).unwrap_or(default)
}

/// `base` with the fields of `--settings JSON` over it.
fn with_settings_arg(base: StepSettings) -> StepSettings {
    let mut json = serde_json::to_value(base).unwrap();
    if let Some(extra) = arg_text("--settings") {
        let extra: serde_json::Value = serde_json::from_str(&extra).expect("--settings: a JSON object");
        for (k, v) in extra.as_object().expect("--settings: a JSON object") {
            json[k] = v.clone();
        }
    }
    serde_json::from_value(json).expect("--settings: fields of StepSettings")
}

/// The step settings: the defaults with `--skin`, `--candidate-skin` and the fields of
/// `--settings JSON`.
fn settings(skin_m: f64, candidate_skin_m: f64) -> StepSettings {
    with_settings_arg(StepSettings { skin_m, candidate_skin_m, ..StepSettings::default() })
}

fn scene(side_m: f64, settings: StepSettings) -> Simulation {
    let material = Material::silica();
    let domain = engine::domain::Domain::square(side_m).unwrap();
    let r = material.grain_radius_m;
    let n = (0.36 * side_m.powi(3) / material.grain_volume_m3()).round() as usize;
    let mut pos = Placement {
        grains: n,
        domain,
        height_m: side_m,
        grain_radius_m: r,
        bond_m: 2.0 * r - material.equilibrium_overlap_m(),
        p_double: 0.295,
        seed: 1,
    }
    .run()
    .unwrap();
    pos.iter_mut().for_each(|p| p.z += r);
    sort_by_cells(&mut pos, &domain, 2.0 * r);
    let mut grains = Grains::default();
    for (k, p) in pos.iter().enumerate() {
        grains.push(k as u64 + 1, kind::TARGET, *p, Vec3::zeros(), Vec3::zeros());
    }
    let shape = cut_projectile(&material, 50, 0.36, 2).unwrap();
    let spec = ProjectileSpec { grains: 50, speed_m_s: 150.0, shift_m: [0.0, 0.0], seed: 2 };
    launch(&mut grains, &domain, &material, &shape, &spec).unwrap();
    Simulation::new(material, ContactOptions::default(), domain, grains, settings).unwrap()
}

struct Sample {
    local: u64,
    rate: f64,
    builds: u64,
    searches: u64,
    times: PhaseTimes,
    wall_s: f64,
    digest: u64,
}

/// FNV-1a over the bits of every position, velocity and spin component, and of the energy
/// ledger's dissipated total when it is kept.
fn digest(sim: &Simulation) -> u64 {
    let g = &sim.grains;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let ledger = sim.ledger.as_ref().map(|l| Vec3::new(l.lost_j(), l.damping_j, l.stiffness_work_j));
    for v in g.pos.iter().chain(&g.vel).chain(&g.omega).chain(ledger.as_ref()) {
        for c in [v.x, v.y, v.z] {
            h = (h ^ c.to_bits()).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

/// The state of `--read-checkpoint PATH`, with `--settings` applied, if given.
fn from_checkpoint() -> Option<Simulation> {
    let path = std::path::PathBuf::from(arg_text("--read-checkpoint")?);
    let run_json = path.parent().expect("--read-checkpoint: a file in a run directory").join("run.json");
    let run: serde_json::Value = serde_json::from_slice(&std::fs::read(&run_json).expect("--read-checkpoint: the run directory's run.json")).expect("run.json");
    let key = run["run_key"].as_str().expect("run.json: run_key");
    let (mut sim, _) = engine::io::checkpoint::read_checkpoint(&path, key).expect("--read-checkpoint: reading the checkpoint");
    sim.settings = with_settings_arg(sim.settings);
    Some(sim)
}

fn run(template: &Simulation, threads: usize, steps: u64) -> Sample {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
    pool.install(|| {
        let mut sim = from_checkpoint().unwrap_or_else(|| {
            Simulation::new(template.material, ContactOptions::default(), template.domain, template.grains.clone(), template.settings).unwrap()
        });
        if std::env::args().any(|a| a == "--ledger") {
            sim.track_energy();
        }
        // Counted from here: a checkpoint's list carries the counts of the run that wrote it.
        let (builds0, searches0) = (sim.pairs.builds, sim.pairs.searches);
        let t0 = Instant::now();
        sim.run(steps);
        let wall_s = t0.elapsed().as_secs_f64();
        Sample { local: sim.pairs.local_searches, rate: sim.grains.len() as f64 * steps as f64 / wall_s, times: sim.times, wall_s, builds: sim.pairs.builds - builds0, searches: sim.pairs.searches - searches0, digest: digest(&sim) }
    })
}

fn main() {
    let side = arg("--side", 70.7e-6);
    let steps = arg("--steps", 1000.0) as u64;
    let repeat = arg("--repeat", 3.0) as usize;
    let t0 = Instant::now();
    let skin = arg("--skin", StepSettings::default().skin_m);
    let candidate = arg("--candidate-skin", StepSettings::default().candidate_skin_m.max(skin));
    let settings = settings(skin, candidate);
    // (A checkpoint is read again for each run: its state cannot be cloned, and the read is not timed.)
    let template = match (from_checkpoint(), arg_text("--read-dump")) {
        (Some(sim), _) => sim,
        (None, Some(path)) => {
            let snapshot = engine::io::dump::read_dump(std::path::Path::new(&path)).expect("--read-dump: reading the dump");
            let material = Material::silica();
            let (grains, domain) = engine::scenes::snapshot::from_snapshot(&snapshot, material.grain_radius_m, &path).expect("--read-dump: a dump of grains");
            Simulation::new(material, ContactOptions::default(), domain, grains, settings).unwrap()
        }
        (None, None) => scene(side, settings),
    };
    if let Some(path) = arg_text("--write-dump") {
        let snapshot = engine::scenes::snapshot::to_snapshot(&template.grains, &template.domain, template.material.grain_radius_m, 0);
        engine::io::dump::write_dump(std::path::Path::new(&path), &snapshot).expect("--write-dump: writing the dump");
    }
    let per_grain = template.heap_bytes() as f64 / template.grains.len() as f64;
    let what = arg_text("--read-dump").or(arg_text("--read-checkpoint")).map_or(format!("side {:.1} µm, φ 0.36, N_p 50 at 150 m/s", side * 1e6), |p| format!("the state of {p}"));
    println!("# bench-step: {} grains ({what}), {steps} steps of 50 ps, full model, settings {}", template.grains.len(), serde_json::to_string(&template.settings).unwrap());
    println!("# simulation state: {:.1} MB on the heap, {per_grain:.0} bytes per grain ({} listed pairs, {} candidates)", template.heap_bytes() as f64 / 1e6, template.pairs.len(), template.pairs.candidates.len());
    println!("# scene built in {:.1} s; {} threads available", t0.elapsed().as_secs_f64(), std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    println!("threads  median_particle_steps_per_s  wall_s  builds  neighbor%  pair%  gather%  integrate%  (all runs)");
    let thread_counts: Vec<usize> = arg_text("--threads")
        .map(|list| list.split(',').map(|t| t.parse().expect("--threads: a list like 1,2")).collect())
        .unwrap_or(vec![1, 2]);
    let mut medians = Vec::new();
    for &threads in &thread_counts {
        let mut samples: Vec<Sample> = (0..repeat).map(|_| run(&template, threads, steps)).collect();
        samples.sort_by(|a, b| a.rate.total_cmp(&b.rate));
        let all: Vec<String> = samples.iter().map(|s| format!("{:.3e}", s.rate)).collect();
        let m = &samples[samples.len() / 2];
        let total = m.times.total().as_secs_f64();
        let pct = |d: std::time::Duration| 100.0 * d.as_secs_f64() / total;
        let digests: Vec<String> = samples.iter().map(|s| format!("{:016x}", s.digest)).collect();
        println!(
            "{threads:7}  {:27.4e}  {:6.2}  {:6}  {:9.1}  {:5.1}  {:7.1}  {:10.1}  [{}]",
            m.rate,
            m.wall_s,
            m.builds,
            pct(m.times.neighbor),
            pct(m.times.pair),
            pct(m.times.gather),
            pct(m.times.integrate),
            all.join(", ")
        );
        println!("#   digest of each run's final state: {}; of the median's {} list builds, {} were cell searches and {} local searches", digests.join(" "), m.builds, m.searches, m.local);
        medians.push(m.rate);
    }
    if let [one, two, ..] = medians[..] {
        println!("# speed-up {} threads / {} thread: {:.2}", thread_counts[1], thread_counts[0], two / one);
    }
    println!(
        "# LAMMPS pair_style granular reference (issue 2's nominal figure): 4.6e6 particle-steps/s on one core; ratio 1-thread / 4.6e6: {:.2} \
         (measured side by side on this scene: results/bench/lammps_side_by_side.py --bench-scene)",
        medians[0] / 4.6e6
    );
}
