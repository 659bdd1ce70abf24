//! Benchmark of the analysis (issue 4): wall time of `analysis::analyze` on a synthetic
//! ~70,000-grain snapshot (70.7 µm periodic box, φ = 0.36, the paper's target size [P §2.1]) on
//! one thread, with a phase breakdown, plus the dump write/read times of the same snapshots.
//!
//! The final snapshot has a carved hemispherical crater (radius 12 µm, centred at z_s) and 300 of
//! the carved grains placed above the surface as monomer and dimer ejecta. The bed's top is the
//! insertion wall, where centres pile up, so z_s lies only ≈ 0.35 µm below the top centres and
//! the crater centred there measures ≈ 10 % above (2/3)πa³; the accuracy tests (flat cuts,
//! craters centred on the cut) are in engine/tests/analysis.rs.
//!
//! Usage: `bench-analysis [--threads N] [--seed S]` (defaults: 1 thread, seed 1).
//!
//! `bench-analysis --write-cases DIR` instead writes the synthetic craters of the OVITO
//! cross-check (`results/analysis/ovito_crosscheck.py`) as `DIR/<case>/{initial,final}.dump`:
//! 30 × 30 µm² beds at φ = 0.36 cut flat at z = 20 µm, with carved half-ellipsoids centred on the
//! cut plane.

use std::time::Instant;

use engine::analysis::{analyze, synthetic, AnalysisOptions};
use engine::io::dump::{read_dump, write_dump, Snapshot, TYPE_PROJECTILE};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn arg(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Writes the cross-check cases: (name, seed, lateral semi-axis, depth semi-axis).
fn write_cases(dir: &std::path::Path) -> anyhow::Result<()> {
    let cases = [("hemisphere_8um", 1, 8e-6, 8e-6), ("ellipsoid_6x10um", 2, 6e-6, 10e-6), ("shallow_8x5um", 3, 8e-6, 5e-6), ("none", 4, 0.0, 0.0)];
    for (name, seed, a, c) in cases {
        let bed = synthetic::cut_above(&synthetic::random_bed(&synthetic::BedSpec::silica(30e-6, 24e-6, seed))?, 20e-6);
        let fin = if a > 0.0 {
            synthetic::carve_ellipsoid(&bed, [15e-6, 15e-6, 20e-6], a, c).0
        } else {
            // No crater: every grain jiggled by up to ±0.1 µm per axis.
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut j = bed.clone();
            j.pos.iter_mut().flatten().for_each(|x| *x += (rng.random::<f64>() - 0.5) * 0.2e-6);
            j
        };
        let d = dir.join(name);
        std::fs::create_dir_all(&d)?;
        write_dump(&d.join("initial.dump"), &bed)?;
        write_dump(&d.join("final.dump"), &fin)?;
        println!("{name}: seed {seed}, a {a:e} m, c {c:e} m, carved volume (2/3)pi a^2 c = {:e} m3, {} -> {} grains", 2.0 / 3.0 * std::f64::consts::PI * a * a * c, bed.len(), fin.len());
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--write-cases") {
        let dir = args.get(i + 1).ok_or_else(|| anyhow::anyhow!("--write-cases needs a directory"))?;
        return write_cases(std::path::Path::new(dir));
    }
    let threads = arg("--threads", 1) as usize;
    let seed = arg("--seed", 1);
    let side = 70.7e-6;
    let t = Instant::now();
    let bed = synthetic::random_bed(&synthetic::BedSpec::silica(side, side, seed))?;
    println!("bed: {} grains, {:.1} µm box, phi 0.36, seed {seed}: built in {:.2} s", bed.len(), side * 1e6, t.elapsed().as_secs_f64());

    // z_s of the bed, then a crater at the surface and ejecta made of carved grains.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build()?;
    let opts = AnalysisOptions::default();
    let probe = pool.install(|| analyze(&bed, &bed, &opts))?;
    let z_s = probe.surface.surface_z_m;
    let (mut fin, removed) = synthetic::carve_ellipsoid(&bed, [side / 2.0, side / 2.0, z_s], 12e-6, 12e-6);
    let r = opts.grain_radius_m;
    let mut prev = [0.0; 3];
    for (k, &i) in removed.iter().take(300).enumerate() {
        // Every fifth grain touches the previous one (a dimer); the others fly alone on a grid.
        let pos = if k % 5 == 1 {
            [prev[0] + 2.0 * r - 1e-9, prev[1], prev[2]]
        } else {
            [5e-6 + 3e-6 * (k % 20) as f64, 5e-6 + 4e-6 * (k / 20) as f64, z_s + 10e-6 + 2e-6 * (k % 7) as f64]
        };
        prev = pos;
        fin.push(bed.id[i], bed.kind[i], pos, [0.0, 0.0, 1.0 + 0.01 * k as f64], [0.0; 3], r);
    }
    // Five projectile grains lodged at the crater floor.
    let next_id = bed.id.iter().max().copied().unwrap_or(0) + 1;
    for k in 0..5u64 {
        fin.push(next_id + k, TYPE_PROJECTILE, [side / 2.0 + 1.6e-6 * k as f64, side / 2.0, z_s - 11e-6], [0.0; 3], [0.0; 3], r);
    }

    let dir = tempfile_dir()?;
    let (pi, pf) = (dir.join("initial.dump"), dir.join("final.dump"));
    let t = Instant::now();
    write_dump(&pi, &bed)?;
    write_dump(&pf, &fin)?;
    let t_write = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let initial: Snapshot = read_dump(&pi)?;
    let final_: Snapshot = read_dump(&pf)?;
    let t_read = t.elapsed().as_secs_f64();
    std::fs::remove_dir_all(&dir).ok();
    println!("dumps: write 2 x ~{} grains {:.3} s, read {:.3} s", bed.len(), t_write, t_read);

    let (t, cpu0) = (Instant::now(), cpu_seconds());
    let a = pool.install(|| analyze(&initial, &final_, &opts))?;
    let wall = t.elapsed().as_secs_f64();
    let cpu = cpu_seconds().zip(cpu0).map(|(b, a)| format!("{:.2} s", b - a)).unwrap_or_else(|| "n/a".into());
    println!("analysis on {threads} thread(s): {wall:.3} s wall, {cpu} CPU (user + system, all threads of the process)");
    for (phase, s) in &a.timings_s {
        println!("  {phase:<18} {s:8.3} s");
    }
    let c = &a.crater;
    println!(
        "result: z_s {:.3} µm, V {:.1} µm³ (carved hemisphere 12 µm: {:.1} µm³), d {:.2} µm, r {:.2} µm, yield {} clusters {:?}, grid {:?} voxels",
        a.surface.surface_z_m * 1e6,
        c.volume_m3 * 1e18,
        2.0 / 3.0 * std::f64::consts::PI * 12f64.powi(3),
        c.depth_m * 1e6,
        c.radius_m * 1e6,
        a.ejecta.yield_count,
        a.ejecta.cluster_sizes,
        [(side / c.voxel_m[0]).round(), (side / c.voxel_m[1]).round()],
    );
    println!("goal: < 10 s on one core -> {}", if wall < 10.0 { "met" } else { "NOT met" });
    Ok(())
}

/// CPU time (user + system) of this process so far, from /proc/self/stat (Linux; USER_HZ = 100).
/// On a shared machine it shows the analysis' own cost when the wall time includes waiting.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// A fresh scratch directory under the system temp dir.
fn tempfile_dir() -> std::io::Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("bench-analysis-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    Ok(dir)
}
