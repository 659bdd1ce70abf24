//! Targets, projectiles and impact runs (issue 3): the target's structure against the paper's
//! numbers, a small impact's invariants, and the run CLI's checkpoint/resume contract.

use engine::contact::{ContactOptions, Vec3};
use engine::material::Material;
use engine::pipeline::{Simulation, StepSettings};
use engine::scenes::projectile::{ProjectileSpec, cut_projectile, launch, projectile_radius_m};
use engine::scenes::target::{Target, TargetSpec, build_target, coordination_numbers};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The 25 µm test target, built once per test binary.
pub(crate) fn target25() -> &'static Target {
    static T: OnceLock<Target> = OnceLock::new();
    T.get_or_init(|| build_target(&Material::silica(), &TargetSpec::cube(25e-6, 1), &mut |_, _| {}).unwrap())
}

/// physics.md §8 / [P §2.1, §3.1]: interior filling factor 0.36 ± 0.01, mean coordination
/// 2.75 ± 0.1, isolated grains under 1 %, quiescent (no grain faster than 0.01 m/s), and a flat
/// density profile: every 5 µm slab away from the faces at 0.36 ± 0.03 (≈ 600 grains a slab).
#[test]
fn target_matches_the_papers_structure() {
    let t = target25();
    let s = &t.stats;
    assert!((s.interior_filling_factor - 0.36).abs() <= 0.01, "interior φ {}", s.interior_filling_factor);
    assert!((s.mean_coordination - 2.75).abs() <= 0.1, "⟨C⟩ {}", s.mean_coordination);
    assert!(s.isolated_fraction < 0.01, "isolated {}", s.isolated_fraction);
    assert!(s.max_speed_m_s < 0.01, "max speed {}", s.max_speed_m_s);
    let m = Material::silica();
    let r = m.grain_radius_m;
    // 5 µm slabs over the interior [R + 2.5 µm, H + R − 2.5 µm].
    let (lo, hi) = (r + 2.5e-6, 25e-6 + r - 2.5e-6);
    let slab = 5e-6;
    let mut z = lo;
    while z + slab <= hi + 1e-12 {
        let count = t.grains.pos.iter().filter(|p| p.z >= z && p.z < z + slab).count();
        let phi = count as f64 * m.grain_volume_m3() / (25e-6 * 25e-6 * slab);
        assert!((phi - 0.36).abs() <= 0.03, "slab at {z:.2e} m: φ = {phi}");
        z += slab;
    }
    // Every grain is connected: no isolated grain is left after construction.
    assert!(coordination_numbers(&t.grains.pos, &t.domain, r).iter().all(|&c| c > 0));
}

/// Same seed, same target bit for bit; another seed, another target.
#[test]
fn target_is_reproducible_from_its_seed() {
    let m = Material::silica();
    let mut spec = TargetSpec::cube(12e-6, 7);
    spec.relax_steps = 500;
    spec.settle_steps = 100;
    let a = build_target(&m, &spec, &mut |_, _| {}).unwrap();
    let b = build_target(&m, &spec, &mut |_, _| {}).unwrap();
    assert!(a.grains == b.grains);
    spec.seed = 8;
    let c = build_target(&m, &spec, &mut |_, _| {}).unwrap();
    assert!(a.grains.pos != c.grains.pos);
}

/// Algorithm T (physics.md §8: homogeneous fill, de-overlap, adhesive aggregation), at the knobs
/// tuned for the 30 µm stand-in (v₀ = 0.02 m/s, 6.5 % surplus; results/bench/target_construction.py)
/// on a 20 µm box: the paper's structure within the scatter of ~1,000 interior grains (φ = 0.36 ±
/// 0.02, ⟨C⟩ = 2.75 ± 0.12), quiescent (< 0.01 m/s), every grain left attached, reproducible bit for
/// bit; and the spec round-trips through its JSON, while an S target's JSON does not mention the
/// construction (so that the statistics of targets built before T read and hash as they did).
#[test]
fn aggregated_target_matches_the_papers_structure() {
    use engine::scenes::target::Construction;
    let m = Material::silica();
    let mut spec = TargetSpec::cube(20e-6, 5);
    spec.construction = Construction::Aggregation { speed_m_s: 0.02, steps: 40_000, surplus: 0.065 };
    let t = build_target(&m, &spec, &mut |_, _| {}).unwrap();
    let s = &t.stats;
    assert!((s.interior_filling_factor - 0.36).abs() <= 0.02, "interior φ {}", s.interior_filling_factor);
    assert!((s.mean_coordination - 2.75).abs() <= 0.12, "⟨C⟩ {}", s.mean_coordination);
    assert!(s.max_speed_m_s < 0.01, "max speed {}", s.max_speed_m_s);
    assert!(coordination_numbers(&t.grains.pos, &t.domain, m.grain_radius_m).iter().all(|&c| c > 0));
    // The surplus was placed: the grains kept and removed add up to N (1 + surplus).
    assert_eq!(s.grains + s.removed_grains, (spec.grain_count(&m) as f64 * 1.065).round() as usize);
    let again = build_target(&m, &spec, &mut |_, _| {}).unwrap();
    assert!(t.grains == again.grains);

    let json = serde_json::to_string(&spec).unwrap();
    assert_eq!(serde_json::from_str::<TargetSpec>(&json).unwrap(), spec);
    let plain = serde_json::to_value(TargetSpec::cube(20e-6, 5)).unwrap();
    assert!(plain.get("construction").is_none(), "{plain}");
    assert_eq!(serde_json::from_value::<TargetSpec>(plain).unwrap().construction, Construction::Insertion);
}

/// The projectile has N_p grains, the target's porosity (its radius of gyration matches a
/// sphere of radius r_p = R (N_p/φ)^{1/3} within 15 %), starts out of reach (no pair closer
/// than 2.1 R), and N_p that cannot be cut or does not fit the box is refused.
#[test]
fn projectile_is_cut_placed_and_refused_when_impossible() {
    let m = Material::silica();
    let shape = cut_projectile(&m, 50, 0.36, 3).unwrap();
    assert_eq!(shape.len(), 50);
    let rg = (shape.iter().map(|p| p.norm_squared()).sum::<f64>() / 50.0).sqrt();
    let sphere_rg = (0.6f64).sqrt() * projectile_radius_m(50, 0.36, m.grain_radius_m);
    assert!((rg / sphere_rg - 1.0).abs() < 0.15, "radius of gyration {rg} vs {sphere_rg}");

    let t = target25();
    let mut grains = t.grains.clone();
    let spec = ProjectileSpec { grains: 50, speed_m_s: 100.0, shift_m: [1e-6, -1e-6], seed: 3 };
    let impact = launch(&mut grains, &t.domain, &m, &shape, &spec).unwrap();
    assert!((impact[0] - 13.5e-6).abs() < 1e-18 && (impact[1] - 11.5e-6).abs() < 1e-18, "{impact:?}");
    let n_t = t.grains.len();
    let mut closest = f64::INFINITY;
    for p in &grains.pos[n_t..] {
        for q in &grains.pos[..n_t] {
            closest = closest.min(t.domain.separation(p, q).norm());
        }
    }
    assert!(closest >= 2.1 * m.grain_radius_m * (1.0 - 1e-12) && closest < 2.2 * m.grain_radius_m, "closest {closest}");
    assert!(grains.vel[n_t..].iter().all(|v| *v == Vec3::new(0.0, 0.0, -100.0)));

    assert!(cut_projectile(&m, 0, 0.36, 1).is_err());
    assert!(cut_projectile(&m, 100_000, 0.36, 1).is_err());
    // N_p = 1000 (r_p = 10.7 µm) cannot fit a 25 µm periodic box without touching its image.
    let big = cut_projectile(&m, 1000, 0.36, 1).unwrap();
    let err = launch(&mut t.grains.clone(), &t.domain, &m, &big, &ProjectileSpec { grains: 1000, ..spec }).unwrap_err();
    assert_eq!(err.field, "np");
}

/// The 25 µm target's grains with a projectile of `np` grains launched at `v_m_s` (cut and
/// placed with `seed`).
fn target25_hit(np: usize, v_m_s: f64, seed: u64) -> engine::grains::Grains {
    let m = Material::silica();
    let t = target25();
    let mut grains = t.grains.clone();
    let shape = cut_projectile(&m, np, 0.36, seed).unwrap();
    launch(&mut grains, &t.domain, &m, &shape, &ProjectileSpec { grains: np, speed_m_s: v_m_s, shift_m: [0.0, 0.0], seed }).unwrap();
    grains
}

/// A small impact (N_p = 10 at 50 m/s into the 25 µm target, 1 µs = 20,000 steps) stays finite
/// and conserves the total momentum to 1e-6 of the projectile's (no external force).
#[test]
fn small_impact_is_finite_and_conserves_momentum() {
    let (m, t) = (Material::silica(), target25());
    let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, target25_hit(10, 50.0, 5), StepSettings::default()).unwrap();
    let p0 = sim.grains.velocity_sum();
    sim.run(20_000);
    engine::scenes::impact::guard(&sim, 0.3).unwrap();
    let dp = (sim.grains.velocity_sum() - p0).norm();
    assert!(dp <= 1e-6 * 10.0 * 50.0, "momentum change {dp} (per grain mass)");
    // The impact did something: the projectile was stopped or deflected.
    let n_t = t.grains.len();
    let v_proj = sim.grains.vel[n_t..].iter().fold(Vec3::zeros(), |a, v| a + v) / 10.0;
    assert!(v_proj.z > -25.0, "projectile still at {v_proj:?}");
}

/// Velocity-adaptive skins (engine::neighbor::skins, the default) never miss a contact and
/// give the classic skin's trajectory bit for bit: N_p = 10 at 150 m/s into the 25 µm target for
/// 6000 steps, every touching pair (brute-force cell search at each of the first 2000 steps) is
/// listed, with fewer than half the list builds and two thirds of the cell searches (of all cells
/// or local) of the classic skin (141 against 341, and 38 + 9 against 31 + 55), and
/// positions, velocities, spins and the energy ledger end with the same bits. Positions are
/// wrapped on the classic list's schedule (engine::neighbor::wrap); the run must include wraps
/// that move a grain by a period between two cell searches of the adaptive list (the pair shifts
/// follow the wrap) and cell searches of grains outside the box.
#[test]
fn adaptive_and_classic_skins_give_the_same_bits() {
    use engine::neighbor::PairList;
    let (m, t) = (Material::silica(), target25());
    let grains = target25_hit(10, 150.0, 5);
    let new = |settings: StepSettings| {
        let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, grains.clone(), settings).unwrap();
        sim.track_energy();
        sim
    };
    let mut adaptive = new(StepSettings::default());
    let mut classic = new(StepSettings::default().with_classic_skins());
    assert!(adaptive.skin_policy().adaptive() && !classic.skin_policy().adaptive());
    let two_r = 2.0 * m.grain_radius_m;
    let outside = |s: &Simulation| s.grains.pos.iter().any(|p| p.x < 0.0 || p.y < 0.0 || p.x >= t.domain.period_x_m || p.y >= t.domain.period_y_m);
    let (mut wraps_between_searches, mut searches_outside) = (0, 0);
    for step in 0..6000 {
        let (wraps, searches) = (adaptive.wrap.wraps, adaptive.pairs.searches);
        let before = adaptive.grains.pos.clone();
        let was_outside = outside(&adaptive);
        adaptive.step();
        classic.step();
        let jumped = adaptive.grains.pos.iter().zip(&before).any(|(a, b)| (a.x - b.x).abs() > 0.5 * t.domain.period_x_m || (a.y - b.y).abs() > 0.5 * t.domain.period_y_m);
        if adaptive.wrap.wraps > wraps && jumped && adaptive.pairs.searches == searches {
            wraps_between_searches += 1;
        }
        if adaptive.pairs.searches > searches && adaptive.wrap.wraps == wraps && was_outside && outside(&adaptive) {
            searches_outside += 1;
        }
        if step < 2000 {
            let listed: std::collections::HashSet<(u32, u32)> = adaptive.pairs.pairs.iter().map(|p| (p.i, p.j)).collect();
            let touching = PairList::within(&adaptive.grains.pos, &t.domain, two_r);
            assert!(touching.pairs.iter().all(|p| listed.contains(&(p.i, p.j))), "a touching pair is not listed at step {}", adaptive.step);
        }
    }
    assert!(wraps_between_searches > 0 && searches_outside > 0, "wraps between searches {wraps_between_searches}, searches outside the box {searches_outside}");
    let bits = |s: &Simulation| -> Vec<u64> {
        let g = &s.grains;
        g.pos.iter().chain(&g.vel).chain(&g.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    assert!(bits(&adaptive) == bits(&classic), "the skins changed the trajectory");
    assert_eq!(adaptive.ledger.unwrap().lost_j().to_bits(), classic.ledger.unwrap().lost_j().to_bits());
    let (a, c) = (&adaptive.pairs, &classic.pairs);
    let (sa, sc) = (a.searches + a.local_searches, c.searches + c.local_searches);
    assert!(2 * a.builds < c.builds && 3 * sa < 2 * sc, "builds {} vs {}, searches (all cells or local) {sa} vs {sc}", a.builds, c.builds);
    assert_eq!(adaptive.wrap, classic.wrap, "one wrap schedule");
}

/// A run resumes bit for bit from a checkpoint of this format (7: the wrap schedule and the
/// per-grain skins of an adaptive-skin run, fast grains in the list, no large grain) and from ones
/// of the previous formats (6 without the large grain's flag; 5 without the schedule and 4 also
/// without the skins, as classic-skin engines wrote them), mid-impact; the skins round-trip
/// exactly, format 4 reads as uniform skins.
#[test]
fn checkpoints_of_format_7_6_5_and_4_resume_bit_for_bit() {
    use engine::io::checkpoint::{read_checkpoint, write_checkpoint};
    let (m, t) = (Material::silica(), target25());
    let grains = target25_hit(10, 150.0, 6);
    let dir = std::env::temp_dir().join(format!("impact-ckpt-formats-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bits = |s: &Simulation| -> Vec<u64> {
        let g = &s.grains;
        g.pos.iter().chain(&g.vel).chain(&g.omega).flat_map(|v| [v.x, v.y, v.z]).map(f64::to_bits).collect()
    };
    let classic = StepSettings::default().with_classic_skins();
    for (settings, format) in [(StepSettings::default(), 7u32), (StepSettings::default(), 6), (classic, 5), (classic, 4)] {
        let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, grains.clone(), settings).unwrap();
        sim.track_energy();
        // The engines that wrote formats 5 and 4 searched all cells at every search (their
        // schedule is read back from the list's references).
        sim.pairs.full_searches_only = format < 6;
        sim.run(300);
        let path = dir.join(format!("v{format}.ckpt"));
        write_checkpoint(&path, &sim, &ContactOptions::default(), "key").unwrap();
        let n = sim.grains.len();
        if format < 7 {
            // Drop the large grain's flag (one byte), for formats 5 and 4 the schedule (a count
            // and two positions per grain) and for format 4 the skins (two reach settings and two
            // f64 per grain), re-stamp, re-sum.
            let bytes = std::fs::read(&path).unwrap();
            let mut payload = bytes[24..].to_vec();
            let tail = 1 + if format < 6 { 8 + 48 * n } else { 0 } + if format == 4 { 16 + 16 * n } else { 0 };
            payload.truncate(payload.len() - tail);
            let mut old = b"IMPACTCK".to_vec();
            old.extend_from_slice(&format.to_le_bytes());
            old.extend_from_slice(&(payload.len() as u64).to_le_bytes());
            old.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
            old.extend_from_slice(&payload);
            std::fs::write(&path, &old).unwrap();
        }
        let skins = (sim.pairs.half_skin_m.clone(), sim.pairs.candidate_half_skin_m.clone());
        if format >= 6 {
            assert!(skins.0.iter().any(|&h| h > 0.5 * settings.skin_m), "fast grains carry larger skins");
        }
        let (mut resumed, _) = read_checkpoint(&path, "key").unwrap();
        resumed.pairs.full_searches_only = sim.pairs.full_searches_only;
        assert!((&resumed.pairs.half_skin_m, &resumed.pairs.candidate_half_skin_m) == (&skins.0, &skins.1), "format {format}: skins");
        assert_eq!(resumed.settings, settings);
        assert_eq!(resumed.wrap.build_pos, sim.wrap.build_pos, "format {format}: schedule");
        sim.run(2700);
        resumed.run(2700);
        assert!(bits(&resumed) == bits(&sim), "format {format} does not resume bit for bit");
        assert_eq!(resumed.ledger.unwrap().lost_j().to_bits(), sim.ledger.unwrap().lost_j().to_bits());
        assert_eq!(resumed.pairs.builds, sim.pairs.builds);
        if format >= 6 {
            // The restored list bins its own grid for its local searches: the same choices.
            assert!(resumed.pairs.local_searches > 0);
            assert_eq!((resumed.pairs.searches, &resumed.pairs.candidates), (sim.pairs.searches, &sim.pairs.candidates));
        }
        assert_eq!(resumed.wrap, sim.wrap);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn impact_bin() -> &'static str {
    env!("CARGO_BIN_EXE_impact")
}

/// A 20 µm target file, built once through the CLI.
fn target_file() -> &'static PathBuf {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("impact-scenes-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t20.dump");
        let out = Command::new(impact_bin())
            .args(["target", "--side", "20e-6", "--seed", "2", "--relax-steps", "1500", "--out"])
            .arg(&path)
            .output()
            .unwrap();
        assert!(out.status.success(), "target: {}", String::from_utf8_lossy(&out.stderr));
        path
    })
}

/// Starts `impact` with `args`, waits for its first checkpoint in `dir`, sends SIGTERM and checks
/// that it exits 75 (interrupted, resumable) without a result.
fn interrupt_after_first_checkpoint(args: &[String], dir: &Path) {
    let mut child = Command::new(impact_bin()).args(args).stderr(std::process::Stdio::null()).spawn().unwrap();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(120);
    while engine::io::checkpoint::list_checkpoints(dir).is_empty() {
        assert!(std::time::Instant::now() < deadline, "no checkpoint appeared");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap();
    assert_eq!(child.wait().unwrap().code(), Some(75), "an interrupted run must exit 75");
    assert!(!dir.join("result.json").exists());
}

fn run_args(out: &Path) -> Vec<String> {
    let t = target_file().display().to_string();
    ["run", "--target", &t, "--np", "5", "--v", "40", "--steps", "3000", "--checkpoint-every", "500", "--threads", "2", "--out"]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
}

/// SIGTERM part-way: exit 75 with a checkpoint; `--resume` ends with a final.dump identical to
/// an uninterrupted run's, byte for byte, and the same crater and ejecta.
#[test]
fn interrupted_run_resumes_bit_identically() {
    let base = target_file().parent().unwrap().to_path_buf();
    let (full, cut) = (base.join("full"), base.join("cut"));
    let out = Command::new(impact_bin()).args(run_args(&full)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));

    // Interrupt the second run once it has written its first checkpoint.
    interrupt_after_first_checkpoint(&run_args(&cut), &cut);

    let mut args = run_args(&cut);
    args.push("--resume".into());
    let out = Command::new(impact_bin()).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a = std::fs::read(full.join("final.dump")).unwrap();
    let b = std::fs::read(cut.join("final.dump")).unwrap();
    assert!(a == b, "final.dump differs after resume");
    let ra: serde_json::Value = serde_json::from_slice(&std::fs::read(full.join("result.json")).unwrap()).unwrap();
    let rb: serde_json::Value = serde_json::from_slice(&std::fs::read(cut.join("result.json")).unwrap()).unwrap();
    assert_eq!(ra["crater"], rb["crater"]);
    assert_eq!(ra["ejecta"], rb["ejecta"]);
    assert!(rb["run"]["resumed_from_step"].as_u64().unwrap() > 0);
}

/// `impact run --np 1 --monomer-radius 3` (RBU12b's projectile, physics.md §10 #40): the dumps
/// give the monomer its radius 3R, the impact energy is that of 27 grains, the run key differs
/// from the one-grain run's, the energy budget closes to 2e-3 of E_tot, and a run interrupted
/// and resumed ends with the same final.dump byte for byte.
#[test]
fn a_monomer_projectile_runs_resumes_and_dumps_its_radius() {
    let base = target_file().parent().unwrap().to_path_buf();
    let t = target_file().display().to_string();
    let args = |out: &Path, extra: &[&str]| -> Vec<String> {
        ["run", "--target", &t, "--np", "1", "--v", "25", "--steps", "3000", "--checkpoint-every", "500", "--threads", "2"]
            .iter()
            .chain(extra)
            .map(|s| s.to_string())
            .chain(["--out".to_string(), out.display().to_string()])
            .collect()
    };
    let read = |d: &Path, f: &str| -> serde_json::Value { serde_json::from_slice(&std::fs::read(d.join(f)).unwrap()).unwrap() };
    let (mono, resumed, single) = (base.join("monomer"), base.join("monomer-resumed"), base.join("monomer-single"));
    for (dir, extra) in [(&mono, &["--monomer-radius", "3"][..]), (&single, &[][..])] {
        let out = Command::new(impact_bin()).args(args(dir, extra)).output().unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    assert_ne!(read(&mono, "run.json")["run_key"], read(&single, "run.json")["run_key"]);
    let r = Material::silica().grain_radius_m;
    for dump in ["initial.dump", "final.dump"] {
        let s = engine::io::dump::read_dump(&mono.join(dump)).unwrap();
        let big: Vec<f64> = s.radius.iter().copied().filter(|&x| x != r).collect();
        assert_eq!(big.len(), 1, "{dump}: one large grain");
        assert!((big[0] / (3.0 * r) - 1.0).abs() < 1e-12, "{dump}: radius {}", big[0]);
    }
    let result = read(&mono, "result.json");
    let e_single = read(&single, "result.json")["impact_energy_j"].as_f64().unwrap();
    assert!((result["impact_energy_j"].as_f64().unwrap() / (27.0 * e_single) - 1.0).abs() < 1e-12);
    assert!(result["run"]["first_contact_s"].as_f64().is_some(), "the monomer touched the target");
    let closure = result["energy"]["budget_closure_relative"].as_f64().unwrap();
    assert!(closure.abs() < 2e-3, "budget closure {closure}");
    // Interrupted once its first checkpoint is there, then resumed.
    interrupt_after_first_checkpoint(&args(&resumed, &["--monomer-radius", "3"]), &resumed);
    let out = Command::new(impact_bin()).args(args(&resumed, &["--monomer-radius", "3", "--resume"])).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::read(mono.join("final.dump")).unwrap() == std::fs::read(resumed.join("final.dump")).unwrap(), "final.dump differs after resume");
    assert!(read(&resumed, "result.json")["run"]["resumed_from_step"].as_u64().unwrap() > 0);
}

/// `impact run --classic-skins` (and the old `--adaptive-skins`, now the default) is the same run:
/// the same run key and a byte-identical final.dump and result (5 grains at 40 m/s, 3000 steps),
/// the default with under 60 % of the classic list builds.
#[test]
fn the_skins_change_the_cost_not_the_run() {
    let base = target_file().parent().unwrap().to_path_buf();
    let read = |d: &Path, f: &str| -> serde_json::Value { serde_json::from_slice(&std::fs::read(d.join(f)).unwrap()).unwrap() };
    let runs: Vec<PathBuf> = ["skins-default", "skins-classic", "skins-adaptive"].iter().map(|d| base.join(d)).collect();
    for (dir, flag) in runs.iter().zip([None, Some("--classic-skins"), Some("--adaptive-skins")]) {
        let out = Command::new(impact_bin()).args(run_args(dir)).args(flag).output().unwrap();
        assert!(out.status.success(), "{flag:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let (d, c) = (&runs[0], &runs[1]);
    for other in &runs[1..] {
        assert_eq!(read(d, "run.json")["run_key"], read(other, "run.json")["run_key"]);
        assert!(std::fs::read(d.join("final.dump")).unwrap() == std::fs::read(other.join("final.dump")).unwrap(), "{}: final.dump", other.display());
        let (a, b) = (read(d, "result.json"), read(other, "result.json"));
        for key in ["crater", "ejecta", "energy"] {
            assert_eq!(a[key], b[key], "{key}");
        }
    }
    let builds = |dir: &Path| read(dir, "result.json")["run"]["neighbor_builds"].as_u64().unwrap();
    assert!(10 * builds(d) < 6 * builds(c), "builds: adaptive {}, classic {}", builds(d), builds(c));
}

/// `impact reanalyze` on a finished run: with this engine it reproduces the stored crater,
/// ejecta and analysis exactly (only `run.reanalysis` is added), it restores an analysis that
/// was altered, and a directory without a result is refused with exit 2, nothing written.
#[test]
fn reanalysis_reproduces_the_runs_analysis() {
    let dir = target_file().parent().unwrap().join("reanalyze");
    let out = Command::new(impact_bin()).args(run_args(&dir)).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let read = || -> serde_json::Value { serde_json::from_slice(&std::fs::read(dir.join("result.json")).unwrap()).unwrap() };
    let reanalyze = |d: &Path| Command::new(impact_bin()).arg("reanalyze").arg("--run").arg(d).output().unwrap();
    let original = read();
    let without_marker = |mut v: serde_json::Value| {
        v["run"].as_object_mut().unwrap().remove("reanalysis").expect("run.reanalysis");
        v
    };
    let out = reanalyze(&dir);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).contains("analysis unchanged"), "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(without_marker(read()), original);
    // An older analysis (a key missing, a number off) is replaced by this engine's.
    let mut altered = original.clone();
    altered["crater"]["volume_m3"] = serde_json::json!(0.0);
    altered["analysis"]["structure"].as_object_mut().unwrap().remove("shell_profile");
    std::fs::write(dir.join("result.json"), serde_json::to_vec(&altered).unwrap()).unwrap();
    let out = reanalyze(&dir);
    assert!(String::from_utf8_lossy(&out.stdout).contains("crater, analysis changed"), "{}", String::from_utf8_lossy(&out.stdout));
    assert_eq!(without_marker(read()), original);
    // Not a finished run.
    let empty = dir.parent().unwrap().join("reanalyze-empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = reanalyze(&empty);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("result.json") && err.trim().lines().count() == 1, "{err}");
    assert_eq!(std::fs::read_dir(&empty).unwrap().count(), 0);
}

/// A corrupted checkpoint is detected (CRC) and refused: with every checkpoint damaged, the
/// resume fails with exit 2 and a one-line message naming the problem.
#[test]
fn corrupted_checkpoint_is_refused() {
    let dir = target_file().parent().unwrap().join("corrupt");
    interrupt_after_first_checkpoint(&run_args(&dir), &dir);
    for (_, path) in engine::io::checkpoint::list_checkpoints(&dir) {
        let mut bytes = std::fs::read(&path).unwrap();
        let k = bytes.len() / 2;
        bytes[k] ^= 0x55;
        std::fs::write(&path, bytes).unwrap();
    }
    let mut args = run_args(&dir);
    args.push("--resume".into());
    let out = Command::new(impact_bin()).args(&args).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("checksum mismatch"), "{stderr}");
    assert!(!dir.join("result.json").exists());
}

/// Bad input: a missing target, a non-physical speed or time step, each a one-line error with
/// exit 2 and no output directory left behind.
#[test]
fn run_refuses_bad_input_without_leaving_files() {
    let base = target_file().parent().unwrap().join("bad");
    let t = target_file().display().to_string();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--target", "/nonexistent/target.dump", "--np", "5", "--v", "10"], "cannot read the target"),
        (vec!["--target", &t, "--np", "5", "--v", "-3"], "invalid v"),
        (vec!["--target", &t, "--np", "5", "--v", "nan"], "invalid v"),
        (vec!["--target", &t, "--np", "0", "--v", "10"], "invalid np"),
        (vec!["--target", &t, "--np", "5", "--v", "200", "--dt", "1e-9"], "stability limit"),
        (vec!["--target", &t, "--np", "400", "--v", "10"], "does not fit"),
    ];
    for (args, expected) in cases {
        let out = Command::new(impact_bin()).arg("run").args(&args).arg("--out").arg(&base).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{args:?}: not one line: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!base.exists(), "{args:?} left {}", base.display());
    }
}

/// `initial.dump` and `final.dump` open in OVITO (the PyPI package) with the right particle
/// count, both grain types, and velocities, spins and radii recognised. Needs a Python with
/// `ovito` in `OVITO_PYTHON` (.ci/run installs one); without it the check is skipped locally
/// but fails under CI.
#[test]
fn dumps_open_in_ovito() {
    let Some(python) = std::env::var_os("OVITO_PYTHON") else {
        assert!(std::env::var_os("CI").is_none(), "CI must provide OVITO_PYTHON (see .ci/run)");
        eprintln!("dumps_open_in_ovito: OVITO_PYTHON not set; skipped (run .ci/run for the full check)");
        return;
    };
    let dir = target_file().parent().unwrap().join("ovito");
    let mut args = run_args(&dir);
    let steps = args.iter().position(|a| a == "--steps").unwrap();
    args[steps + 1] = "300".into();
    let out = Command::new(impact_bin()).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let script = format!("{}/../scripts/ovito/check_dump.py", env!("CARGO_MANIFEST_DIR"));
    let out = Command::new(python).arg(script).arg(dir.join("initial.dump")).arg(dir.join("final.dump")).output().unwrap();
    assert!(out.status.success(), "ovito: {}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    let target = engine::io::dump::read_dump(target_file()).unwrap();
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["count"].as_u64().unwrap() as usize, target.id.len() + 5, "{line}");
        assert_eq!(v["types"], serde_json::json!([1, 2]), "{line}");
        assert!(v["has_velocity"].as_bool().unwrap() && v["has_angular_velocity"].as_bool().unwrap() && v["has_radius"].as_bool().unwrap(), "{line}");
        assert_eq!(v["cell_periodic"], serde_json::json!([true, true, false]), "{line}");
    }
}

/// The energy budget of an impact closes: E_mech(end) + (damping + yield + break losses −
/// stiffness work) − E_mech(start), relative to the impact energy E_tot. Measured for N_p = 10 at
/// 50 m/s into the 25 µm target over 0.25 µs: −1.35e-3 at 50 ps, −4.3e-4 at 25 ps (this test's
/// projectile); −1.4e-3, −3.1e-4, −1.0e-4 at 50, 25, 12.5 ps through `impact run` (another
/// projectile seed): close to second order. Tested: below 3e-3 at 50 ps and at least 3×
/// smaller at 25 ps.
#[test]
fn impact_energy_budget_closes_at_second_order() {
    let m = Material::silica();
    let closure = |dt: f64| -> f64 {
        let t = target25();
        let mut grains = t.grains.clone();
        let shape = cut_projectile(&m, 10, 0.36, 5).unwrap();
        launch(&mut grains, &t.domain, &m, &shape, &ProjectileSpec { grains: 10, speed_m_s: 50.0, shift_m: [0.0, 0.0], seed: 5 }).unwrap();
        let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, grains, StepSettings { dt_s: dt, ..StepSettings::default() }).unwrap();
        let e0 = sim.energy().total_j();
        sim.track_energy();
        sim.run((0.25e-6 / dt).round() as u64);
        let ledger = sim.ledger.unwrap();
        assert!(ledger.damping_j > 0.0 && ledger.sliding_yield_j > 0.0 && ledger.rolling_yield_j > 0.0);
        (sim.energy().total_j() + ledger.lost_j() - e0) / engine::scenes::projectile::impact_energy_j(10, 50.0, &m)
    };
    let (c50, c25) = (closure(5e-11), closure(2.5e-11));
    eprintln!("budget closure: {c50:.3e} at 50 ps, {c25:.3e} at 25 ps");
    assert!(c50.abs() <= 3e-3, "closure {c50} at 50 ps");
    assert!(c25.abs() * 3.0 <= c50.abs(), "closure {c50} → {c25}: below second order");
}
