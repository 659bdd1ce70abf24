//! `fake-impact`: a test double of the engine's `impact` binary, for the orchestrator's tests.
//!
//! It speaks the engine contract (interfaces.md) — `version --json`, `target … --out F --json`,
//! `run … --out DIR [--resume]`, `collide --v V [--adhesion eq2|dmt-reduced] [--dt DT] --json`,
//! `reanalyze --run DIR`
//! with exit statuses 0 / 1 / 2 / 75 — but simulates nothing: a run
//! sleeps through its steps, writes a checkpoint (`DIR/checkpoint.json`, the step reached, and
//! `DIR/checkpoint-<step>.bin` as the engine names them) every
//! `--checkpoint-every` steps and on SIGTERM/SIGUSR1/SIGINT (then exits 75), continues from it
//! with `--resume`, and finally writes `result.json` with synthetic, physically shaped
//! observables from a deterministic hash of the parameters (so a resumed run gives exactly the
//! result of an uninterrupted one):
//!
//! - V = 1e-17 m³ · v^α · N_p^(2/3), α = 1 for N_p < 100 and 4/3 for N_p ≥ 100 (paper Eq. 8);
//! - d = 1e-6 m · v^α′ · N_p^(1/3), α′ = 1/3 and 4/9 (Eq. 10); r from V = (2π/3)·r²·d, or
//!   r = 0 (no opening) where d < 2R, as for the engine's unresolved craters;
//! - Y = 0.527 · v · N_p^(1/3) (Eq. 11), ejecta energies drawn from p(E) = 2U·E/(E+U)³ with
//!   U = 1.4e-15 J · (v/25)^0.75 (Eq. 13);
//! - each multiplied by exp(σ·z), z standard normal from the hash, σ = `FAKE_IMPACT_NOISE`
//!   (default 0.05);
//! - with `--fast`, V × 1.03 and Y × 1.06 (a fast-mode error for the report to measure), and
//!   early-stop checks (`run.early_stop_probes`) at a quarter (nothing measured), half (0.9 V,
//!   0.95 Y) and the end of the run.
//!
//! A `collide` answers with a physically shaped head-on collision: stuck below the sticking
//! velocity of physics.md §7 at 50 ps (0.4167 m/s for `eq2`, 0.212 m/s for `dmt-reduced`), above it
//! COR = 0.6·(v/2 m/s)^(−0.1)·√(1 − (v_stick/v)²) and a Hertz-like contact time ∝ v^(−1/5).
//!
//! Behaviour is steered by environment variables:
//! `FAKE_IMPACT_LEDGER` (file: one line per start / interruption / completion / failure),
//! `FAKE_IMPACT_RUN_MS` (wall time of a whole run), `FAKE_IMPACT_TARGET_MS`,
//! `FAKE_IMPACT_COMPAT` (compat version, default 1), and failure injection by projectile size
//! (comma-separated lists): `FAKE_IMPACT_FAIL_ONCE_NP` (first attempt exits 1),
//! `FAKE_IMPACT_FAIL_ALWAYS_NP` (always exits 1), `FAKE_IMPACT_BAD_NP` (exits 2),
//! `FAKE_IMPACT_CRASH_ONCE_NP` (first attempt aborts half-way, after a checkpoint),
//! `FAKE_IMPACT_TARGET_FAIL=1` (target exits 2), `FAKE_IMPACT_TARGET_COORDINATION=x` (the target's
//! description reports mean coordination x instead of 2.75: a differently built bed).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

const GRAIN_RADIUS_M: f64 = 0.76e-6;
const GRAIN_MASS_KG: f64 = 3.68e-15;

struct Fail(u8, String);

fn env_list(name: &str) -> Vec<u32> {
    std::env::var(name).unwrap_or_default().split(',').filter_map(|s| s.trim().parse().ok()).collect()
}

fn ledger(line: &str) {
    if let Some(path) = std::env::var_os("FAKE_IMPACT_LEDGER") {
        if let Ok(mut f) = std::fs::OpenOptions::new().create(true).append(true).open(path) {
            // One write per line: appends of short lines do not interleave.
            let _ = f.write_all(format!("{line}\n").as_bytes());
        }
    }
}

/// `--key value` pairs and bare flags; unknown options are accepted (like extra engine options).
fn parse(args: &[String]) -> (HashMap<String, String>, Vec<String>) {
    let flags = ["--json", "--resume"];
    let mut kv = HashMap::new();
    let mut bare = Vec::new();
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        if flags.contains(&a.as_str()) || i + 1 >= args.len() || args[i + 1].starts_with("--") {
            bare.push(a.clone());
            i += 1;
        } else {
            kv.insert(a.clone(), args[i + 1].clone());
            i += 2;
        }
    }
    (kv, bare)
}

fn get<T: std::str::FromStr>(kv: &HashMap<String, String>, key: &str) -> Result<T, Fail> {
    let raw = kv.get(key).ok_or_else(|| Fail(2, format!("missing {key}")))?;
    raw.parse().map_err(|_| Fail(2, format!("{key} {raw}: not a valid value")))
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Fail> {
    let tmp = path.with_extension("tmp-fake");
    std::fs::write(&tmp, bytes).and_then(|()| std::fs::rename(&tmp, path)).map_err(|e| Fail(1, format!("{}: {e}", path.display())))
}

fn sleep_interruptible(ms: f64, stop: &AtomicBool) -> bool {
    let end = std::time::Instant::now() + Duration::from_secs_f64(ms.max(0.0) / 1000.0);
    loop {
        if stop.load(Ordering::SeqCst) {
            return false;
        }
        let now = std::time::Instant::now();
        if now >= end {
            return true;
        }
        std::thread::sleep((end - now).min(Duration::from_millis(5)));
    }
}

fn target(args: &[String]) -> Result<(), Fail> {
    let (kv, bare) = parse(args);
    let side: f64 = get(&kv, "--side")?;
    let height: f64 = kv.get("--height").map_or(Ok(side), |_| get(&kv, "--height"))?;
    let filling: f64 = kv.get("--filling").map_or(Ok(0.36), |_| get(&kv, "--filling"))?;
    let out: PathBuf = get(&kv, "--out")?;
    if !(side > 0.0 && height > 0.0 && filling > 0.0 && filling < 0.74) {
        return Err(Fail(2, format!("--side {side} --height {height} --filling {filling}: non-physical")));
    }
    if std::env::var("FAKE_IMPACT_TARGET_FAIL").is_ok_and(|v| v == "1") {
        return Err(Fail(2, "target construction refused (FAKE_IMPACT_TARGET_FAIL)".into()));
    }
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        let _ = signal_hook::flag::register(sig, stop.clone());
    }
    let ms: f64 = std::env::var("FAKE_IMPACT_TARGET_MS").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    if !sleep_interruptible(ms, &stop) {
        return Err(Fail(75, "interrupted while building the target".into()));
    }
    let grain_volume = 4.0 / 3.0 * std::f64::consts::PI * GRAIN_RADIUS_M.powi(3);
    let grains = (side * side * height * filling / grain_volume).round() as u64;
    let dump = format!(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n{grains}\nITEM: BOX BOUNDS pp pp ff\n0 {side:e}\n0 {side:e}\n0 {height:e}\nITEM: ATOMS id type x y z vx vy vz omegax omegay omegaz radius\n"
    );
    write_atomic(&out, dump.as_bytes())?;
    ledger(&format!("target {}", out.display()));
    // Another engine build's bed: the same parameters, another structure.
    let coordination: f64 = std::env::var("FAKE_IMPACT_TARGET_COORDINATION").ok().and_then(|s| s.parse().ok()).unwrap_or(2.75);
    if bare.iter().any(|b| b == "--json") {
        println!(
            "{}",
            serde_json::json!({"grains": grains, "filling_factor": filling, "mean_coordination": coordination,
                "isolated_fraction": 0.0, "surface_z_m": height, "side_m": side, "height_m": height})
        );
    }
    Ok(())
}

/// Deterministic uniforms from the parameters and a tag.
fn hash_rng(key: &str, tag: &str) -> ChaCha8Rng {
    let d = Sha256::digest(format!("{key}|{tag}").as_bytes());
    ChaCha8Rng::from_seed(d.into())
}

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random::<f64>().max(1e-300);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

fn run(args: &[String]) -> Result<(), Fail> {
    let (kv, bare) = parse(args);
    let target: PathBuf = get(&kv, "--target")?;
    let np: u32 = get(&kv, "--np")?;
    let v: f64 = get(&kv, "--v")?;
    let sx: f64 = kv.get("--shift-x").map_or(Ok(0.0), |_| get(&kv, "--shift-x"))?;
    let sy: f64 = kv.get("--shift-y").map_or(Ok(0.0), |_| get(&kv, "--shift-y"))?;
    let seed: u64 = kv.get("--seed").map_or(Ok(1), |_| get(&kv, "--seed"))?;
    let dt: f64 = kv.get("--dt").map_or(Ok(5e-11), |_| get(&kv, "--dt"))?;
    let steps: u64 = match (kv.get("--steps"), kv.get("--duration")) {
        (Some(_), _) => get(&kv, "--steps")?,
        (None, Some(_)) => (get::<f64>(&kv, "--duration")? / dt).round() as u64,
        (None, None) => 400_000,
    };
    let every: u64 = kv.get("--checkpoint-every").map_or(Ok(steps.max(1)), |_| get(&kv, "--checkpoint-every"))?;
    let out: PathBuf = get(&kv, "--out")?;
    let resume = bare.iter().any(|b| b == "--resume");
    if np < 1 || v.is_nan() || v <= 0.0 || steps == 0 || every == 0 {
        return Err(Fail(2, format!("--np {np} --v {v} --steps {steps}: non-physical")));
    }
    let dump = std::fs::read_to_string(&target).map_err(|e| Fail(2, format!("--target {}: {e}", target.display())))?;
    let grains: u64 = dump
        .lines()
        .skip_while(|l| !l.starts_with("ITEM: NUMBER OF ATOMS"))
        .nth(1)
        .and_then(|l| l.trim().parse().ok())
        .ok_or_else(|| Fail(2, format!("--target {}: not a dump", target.display())))?;
    std::fs::create_dir_all(&out).map_err(|e| Fail(1, format!("{}: {e}", out.display())))?;
    let dir_name = out.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();

    // Two engines in one run directory would be a bug of the orchestrator: detect it.
    let lock = out.join(".fake-running");
    if let Ok(pid) = std::fs::read_to_string(&lock) {
        if Path::new(&format!("/proc/{}", pid.trim())).exists() && pid.trim() != std::process::id().to_string() {
            ledger(&format!("conflict {dir_name}"));
            return Err(Fail(1, "another engine runs in this directory".into()));
        }
    }
    let _ = std::fs::write(&lock, std::process::id().to_string());

    if env_list("FAKE_IMPACT_BAD_NP").contains(&np) {
        ledger(&format!("fail {dir_name} code=2"));
        return Err(Fail(2, format!("--np {np}: rejected (FAKE_IMPACT_BAD_NP)")));
    }
    let ckpt = out.join("checkpoint.json");
    let mut step: u64 = 0;
    if resume {
        if let Ok(text) = std::fs::read_to_string(&ckpt) {
            step = serde_json::from_str::<serde_json::Value>(&text)
                .ok()
                .and_then(|v| v.get("step").and_then(serde_json::Value::as_u64))
                .unwrap_or(0);
        }
    }
    ledger(&format!("start {dir_name} resume={} from={step}", u8::from(resume)));
    if env_list("FAKE_IMPACT_FAIL_ALWAYS_NP").contains(&np) {
        ledger(&format!("fail {dir_name} code=1"));
        return Err(Fail(1, "simulated failure (FAKE_IMPACT_FAIL_ALWAYS_NP)".into()));
    }
    let marker = out.join(".fake-failed-once");
    if env_list("FAKE_IMPACT_FAIL_ONCE_NP").contains(&np) && !marker.exists() {
        let _ = std::fs::write(&marker, "1");
        ledger(&format!("fail {dir_name} code=1"));
        return Err(Fail(1, "simulated failure (FAKE_IMPACT_FAIL_ONCE_NP)".into()));
    }
    let crash_marker = out.join(".fake-crashed-once");
    let crash = env_list("FAKE_IMPACT_CRASH_ONCE_NP").contains(&np) && !crash_marker.exists();

    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGUSR1, signal_hook::consts::SIGINT] {
        let _ = signal_hook::flag::register(sig, stop.clone());
    }
    let run_ms: f64 = std::env::var("FAKE_IMPACT_RUN_MS").ok().and_then(|s| s.parse().ok()).unwrap_or(0.0);
    // The step in `checkpoint.json`, and beside it a file named as the engine names its
    // checkpoints (`checkpoint-<step>.bin`, the two newest kept), which `sweep status` reads.
    let save = |step: u64| -> Result<(), Fail> {
        write_atomic(&ckpt, serde_json::json!({"step": step, "steps": steps}).to_string().as_bytes())?;
        write_atomic(&engine::io::checkpoint::checkpoint_path(&out, step), step.to_string().as_bytes())?;
        for (_, old) in engine::io::checkpoint::list_checkpoints(&out).into_iter().skip(2) {
            let _ = std::fs::remove_file(old);
        }
        Ok(())
    };
    let started = std::time::Instant::now();
    while step < steps {
        let chunk = every.min(steps - step);
        if !sleep_interruptible(run_ms * chunk as f64 / steps as f64, &stop) {
            save(step)?;
            ledger(&format!("interrupted {dir_name} step={step}"));
            eprintln!("fake-impact: interrupted at step {step}; checkpoint written");
            let _ = std::fs::remove_file(&lock);
            return Err(Fail(75, "interrupted".into()));
        }
        step += chunk;
        save(step)?;
        eprintln!("fake-impact: step {step}/{steps}");
        if crash && step * 2 >= steps && step < steps {
            let _ = std::fs::write(&crash_marker, "1");
            ledger(&format!("crash {dir_name} step={step}"));
            std::process::abort();
        }
    }

    let key = format!("{np}|{:x}|{:x}|{:x}|{seed}", v.to_bits(), sx.to_bits(), sy.to_bits());
    let sigma: f64 = std::env::var("FAKE_IMPACT_NOISE").ok().and_then(|s| s.parse().ok()).unwrap_or(0.05);
    let noise = |tag: &str| (sigma * normal(&mut hash_rng(&key, tag))).exp();
    let npf = f64::from(np);
    let large = np >= 100;
    // Fast mode (`--fast`) errs by +3 % in V and +6 % in Y (so a report can measure it).
    let fast = bare.iter().any(|b| b == "--fast");
    let volume = 1e-17 * v.powf(if large { 4.0 / 3.0 } else { 1.0 }) * npf.powf(2.0 / 3.0) * noise("volume") * if fast { 1.03 } else { 1.0 };
    let depth = 1e-6 * v.powf(if large { 4.0 / 9.0 } else { 1.0 / 3.0 }) * npf.cbrt() * noise("depth");
    // A floor above the height where r is measured (z_s − 2R) has no opening there: the engine
    // reports r = 0 (physics.md §9), and so does the double, e.g. for N_p = 1 at 1 m/s.
    let radius = if depth < 2.0 * GRAIN_RADIUS_M { 0.0 } else { (3.0 * volume / (2.0 * std::f64::consts::PI * depth)).sqrt() };
    let aspect_ratio = (radius > 0.0).then(|| depth / radius);
    let yield_n = (0.527 * v * npf.cbrt() * noise("yield") * if fast { 1.06 } else { 1.0 }).round() as u64;
    let u = 1.4e-15 * (v / 25.0).powf(0.75);
    let mut rng = hash_rng(&key, "energies");
    let energies: Vec<f64> = (0..yield_n.min(3000))
        .map(|_| {
            let s = rng.random::<f64>().sqrt();
            u * s / (1.0 - s).max(1e-12)
        })
        .collect();
    let from_projectile = yield_n.min(u64::from(np / 50));
    let energy = 0.5 * npf * GRAIN_MASS_KG * v * v;
    let result = serde_json::json!({
        "np": np, "v_m_s": v, "shift_m": [sx, sy], "seed": seed,
        "impact_energy_j": energy,
        "target": {"grains": grains, "filling_factor": 0.36, "mean_coordination": 2.75, "surface_z_m": 0.0},
        "crater": {"volume_m3": volume, "depth_m": depth, "radius_m": radius, "aspect_ratio": aspect_ratio,
                   "ellipsoid_volume_m3": 2.0 / 3.0 * std::f64::consts::PI * radius * radius * depth},
        "ejecta": {"yield": yield_n, "from_projectile": from_projectile, "from_target": yield_n - from_projectile,
                   "cluster_sizes": {"1": yield_n}, "energies_j": energies, "spectrum_u_j": u,
                   "mean_origin_depth_m": 1.1e-6 * (v / 25.0).powf(0.2) * noise("origin"),
                   "energy_fraction": energies.iter().sum::<f64>() / energy},
        // The engine's frame record: a bed drift of −2 nm per m/s, the lab-frame V 10 % larger.
        // The initial target's surface record: the highest grain centre 0.9 µm above z_s.
        "analysis": {"surface": {"surface_z_m": 0.0, "surface_z_grain_top_m": -0.2e-6, "top_grain_z_m": 0.9e-6},
                     "frames": {"measured_in": "bed", "bed_drift_m": [0.0, 0.0, -2e-9 * v], "drift_reference_grains": 100,
                                "other": {"frame": "lab", "volume_m3": 1.1 * volume, "depth_m": depth, "radius_m": radius,
                                          "yield": yield_n}}},
        "run": {"steps": steps, "dt_s": dt, "simulated_s": steps as f64 * dt, "wall_s": started.elapsed().as_secs_f64(),
                "particle_steps_per_s": 1e6, "engine_version": "fake-0.1.0"},
    });
    let mut result = result;
    if fast {
        // The early-stop checks of the engine's fast mode: one halfway with 90 % of the final
        // volume and 95 % of the yield, and the stop at the last step (the result itself).
        let probes = serde_json::json!([
            {"step": steps / 4, "bed_kinetic_fraction": 9e-3, "crater": null, "yield_grains": null},
            {"step": steps / 2, "bed_kinetic_fraction": 3e-3, "crater": [0.9 * volume, depth, radius],
             "yield_grains": (0.95 * yield_n as f64).round()},
            {"step": steps, "bed_kinetic_fraction": 1e-3, "crater": [volume, depth, radius], "yield_grains": yield_n},
        ]);
        result["run"]["early_stop"] = serde_json::json!({"step": steps, "reason": "settled (fake)", "projected_to_s": steps as f64 * dt, "probes": probes});
        result["run"]["early_stop_probes"] = probes;
    }
    std::fs::write(out.join("initial.dump"), &dump).map_err(|e| Fail(1, e.to_string()))?;
    std::fs::write(out.join("final.dump"), &dump).map_err(|e| Fail(1, e.to_string()))?;
    write_atomic(&out.join("result.json"), serde_json::to_string_pretty(&result).expect("json").as_bytes())?;
    ledger(&format!("done {dir_name}"));
    let _ = std::fs::remove_file(&lock);
    Ok(())
}

/// `collide --v V [--adhesion P] [--dt DT] --json`: a synthetic head-on collision.
fn collide(args: &[String]) -> Result<(), Fail> {
    let (kv, _) = parse(args);
    let v: f64 = get(&kv, "--v")?;
    let dt: f64 = kv.get("--dt").map_or(Ok(5e-11), |_| get(&kv, "--dt"))?;
    let adhesion = kv.get("--adhesion").map_or("eq2", String::as_str);
    if !(v.is_finite() && v > 0.0) {
        return Err(Fail(2, format!("--v {v}: must be a positive finite number")));
    }
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Fail(2, format!("--dt {dt}: must be a positive finite number")));
    }
    let v_stick = match adhesion {
        "eq2" => 0.4167,
        "dmt-reduced" => 0.212,
        other => return Err(Fail(2, format!("--adhesion {other}: expected eq2 or dmt-reduced"))),
    };
    ledger(&format!("collide v={v} adhesion={adhesion}"));
    let out = if v < v_stick {
        serde_json::json!({"v_in_m_s": v, "v_out_m_s": 0.0, "cor": 0.0, "stuck": true, "contact_time_s": 3.0035e-7})
    } else {
        let cor = 0.6 * (v / 2.0).powf(-0.1) * (1.0 - (v_stick / v).powi(2)).sqrt();
        serde_json::json!({"v_in_m_s": v, "v_out_m_s": cor * v, "cor": cor, "stuck": false,
                           "contact_time_s": 5.4e-9 * v.powf(-0.2)})
    };
    println!("{out}");
    Ok(())
}

/// `reanalyze --run DIR`: the engine contract of `impact reanalyze` (result.json rewritten with
/// `run.reanalysis`; exit 2 without a result). The fake's analysis never changes, so it says
/// "analysis unchanged", or with `FAKE_IMPACT_REANALYSIS_SCALE` = s multiplies the crater volume
/// by s and says "crater, analysis changed".
fn reanalyze(args: &[String]) -> Result<(), Fail> {
    let (kv, _) = parse(args);
    let dir = PathBuf::from(kv.get("--run").ok_or_else(|| Fail(2, "--run DIR is required".into()))?);
    let path = dir.join("result.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Fail(2, format!("--run {}: cannot read result.json ({e}): not a finished run", dir.display())))?;
    let mut v: serde_json::Value = serde_json::from_str(&text).map_err(|e| Fail(2, format!("{}: not JSON ({e})", path.display())))?;
    let scale: Option<f64> = std::env::var("FAKE_IMPACT_REANALYSIS_SCALE").ok().and_then(|s| s.parse().ok());
    if let Some(s) = scale {
        let volume = v["crater"]["volume_m3"].as_f64().unwrap_or(0.0);
        v["crater"]["volume_m3"] = serde_json::json!(volume * s);
    }
    v["run"]["reanalysis"] = serde_json::json!({"engine_version": "fake-0.1.0"});
    std::fs::write(&path, serde_json::to_vec_pretty(&v).expect("JSON")).map_err(|e| Fail(1, format!("{}: {e}", path.display())))?;
    ledger(&format!("reanalyze {}", dir.display()));
    println!("fake-impact: reanalyzed {}: {}", dir.display(), if scale.is_some() { "crater, analysis changed" } else { "analysis unchanged" });
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("version") => {
            let compat: u32 = std::env::var("FAKE_IMPACT_COMPAT").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
            println!("{}", serde_json::json!({"engine_version": "fake-0.1.0", "compat_version": compat}));
            Ok(())
        }
        Some("target") => target(&args[1..]),
        Some("run") => run(&args[1..]),
        Some("collide") => collide(&args[1..]),
        Some("reanalyze") => reanalyze(&args[1..]),
        other => Err(Fail(2, format!("unknown subcommand {other:?}"))),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Fail(code, msg)) => {
            eprintln!("fake-impact: {msg}");
            ExitCode::from(code)
        }
    }
}
