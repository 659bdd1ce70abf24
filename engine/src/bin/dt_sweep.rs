//! Time-step convergence sweep (issue 8): how the two-grain coefficient of restitution and the
//! observables of a small impact change with Δt = 10, 25, 50, 75, 100 ps, with the convergence
//! order estimated from successive step sizes; and the energy budget at the grid's corners.
//!
//!     cargo run --release -p engine --bin dt-sweep [-- --impact-duration 1e-6]
//!
//! Part 1, two grains (head-on, Eq. 2 adhesion, physics.md §7): COR at 1, 5, 50 and 200 m/s with
//! the default integrator (adhesion crossing correction on) and with plain velocity Verlet
//! (`adhesion_crossing_correction: false`, i.e. LAMMPS). The COR at coarse steps depends on where
//! in a step the contact begins, so every entry is evaluated at 8 contact phases; the error is the
//! worst of the 8 against a converged reference (default integrator at 0.5 ps, phase 0).
//!
//! Part 2, a small impact (N_p = 10 at 50 m/s into a 25 µm target, seed 1; projectile seed 5, as
//! the scene tests): yield, crater volume and depth (analysis of physics.md §9 on the snapshots
//! at launch and at the end), energy-budget closure relative to E_tot, the largest overlap seen
//! at any step (sampled every step), and the momentum drift. The impact is chaotic (a granular
//! bed), so observables that count grains or follow individual trajectories need not converge
//! smoothly; the orders are printed as measured.
//!
//! Part 3, the corners of the paper's grid on the same 25 µm target: N_p = 500 at 200 m/s for
//! 0.3 µs and N_p = 1 at 5 m/s for 0.5 µs, at 100, 50 and 25 ps: budget closure, largest
//! overlap, momentum drift, and the share of E_tot dissipated by damping.
//!
//! The order between Δt_a > Δt_b is p = ln(e_a/e_b)/ln(Δt_a/Δt_b), e the error against the
//! reference (two grains: the 0.5 ps value; impact: the 10 ps run for the observables, 0 for the
//! budget closure, which is exact in the limit).

use std::time::Instant;

use engine::analysis::{AnalysisOptions, analyze};
use engine::contact::ContactOptions;
use engine::material::Material;
use engine::neighbor::PairList;
use engine::pipeline::{Simulation, StepSettings};
use engine::scenes::collide::Collision;
use engine::scenes::projectile::{ProjectileSpec, cut_projectile, impact_energy_j, launch};
use engine::scenes::snapshot::to_snapshot;
use engine::scenes::target::{TargetSpec, build_target};

const DTS_PS: [f64; 5] = [10.0, 25.0, 50.0, 75.0, 100.0];
const SPEEDS: [f64; 4] = [1.0, 5.0, 50.0, 200.0];
const PHASES: usize = 8;

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1)).map(|v| v.parse().expect("number")).unwrap_or(default)
}

/// Order of convergence between two errors at two step sizes; "-" when undefined.
fn order(e_a: f64, e_b: f64, dt_a: f64, dt_b: f64) -> String {
    if e_a > 0.0 && e_b > 0.0 { format!("{:+.2}", (e_a / e_b).ln() / (dt_a / dt_b).ln()) } else { "-".into() }
}

fn cor(v: f64, dt_s: f64, phase: f64, crossing_correction: bool) -> f64 {
    let mut c = Collision::new(v);
    c.dt_s = dt_s;
    c.contact_phase = phase;
    c.options.adhesion_crossing_correction = crossing_correction;
    let o = c.run().expect("valid collision");
    assert!(!o.stuck, "v = {v} m/s stuck at dt = {dt_s}");
    o.cor
}

fn two_grain() {
    println!("## Part 1: two-grain head-on COR (Eq. 2 adhesion, A = 0.5 ns)");
    println!("reference: default integrator at dt = 0.5 ps, contact phase 0 (plain Verlet at 0.5 ps in brackets)");
    println!("cor(ph.5): COR with the contact beginning mid-step; mean/worst over {PHASES} contact phases k/{PHASES};");
    println!("err: worst |COR - reference| over the phases; order: from the err of this and the previous (smaller) dt");
    for (name, corr) in [("default integrator (adhesion crossing correction on)", true), ("plain velocity Verlet (adhesion_crossing_correction: false)", false)] {
        println!();
        println!("### {name}");
        println!("{:>7} {:>7} {:>10} {:>10} {:>10} {:>10} {:>9}", "v(m/s)", "dt(ps)", "reference", "cor(ph.5)", "mean", "err", "order");
        for &v in &SPEEDS {
            let reference = cor(v, 0.5e-12, 0.0, true);
            let plain_ref = cor(v, 0.5e-12, 0.0, false);
            let mut prev: Option<(f64, f64)> = None;
            for &dt_ps in &DTS_PS {
                let dt = dt_ps * 1e-12;
                let c: Vec<f64> = (0..PHASES).map(|k| cor(v, dt, k as f64 / PHASES as f64, corr)).collect();
                let mid = cor(v, dt, 0.5, corr);
                let mean = c.iter().sum::<f64>() / PHASES as f64;
                let err = c.iter().map(|x| (x - reference).abs()).fold(0.0, f64::max);
                let ord = prev.map_or("-".into(), |(dt0, e0)| order(err, e0, dt_ps, dt0));
                let refs = if prev.is_none() { format!("{reference:.5}") } else { String::new() };
                println!("{v:>7} {dt_ps:>7} {refs:>10} {mid:>10.5} {mean:>10.5} {err:>10.2e} {ord:>9}");
                if prev.is_none() {
                    println!("{:>7} {:>7} {:>10}", "", "", format!("[{plain_ref:.5}]"));
                }
                prev = Some((dt_ps, err));
            }
        }
    }
}

struct ImpactRow {
    dt_ps: f64,
    shift_m: f64,
    yield_count: usize,
    from_projectile: usize,
    volume_m3: f64,
    depth_m: f64,
    closure: f64,
    max_overlap_r: f64,
    momentum_rel: f64,
    /// Budget closure at a quarter and at half of the duration.
    closure_quarter: f64,
    closure_half: f64,
    /// Energy dissipated by normal damping over E_tot.
    damping_fraction: f64,
    wall_s: f64,
}

fn impact(duration_s: f64) -> Vec<ImpactRow> {
    let m = Material::silica();
    let t0 = Instant::now();
    let target = build_target(&m, &TargetSpec::cube(25e-6, 1), &mut |_, _| {}).expect("target");
    let shape = cut_projectile(&m, 10, 0.36, 5).expect("projectile");
    println!();
    println!("## Part 2: small impact, N_p = 10 at 50 m/s into a 25 µm target (seed 1, {} grains), {duration_s:e} s from launch", target.grains.len());
    println!("target and projectile built in {:.1} s", t0.elapsed().as_secs_f64());
    let mut rows = Vec::new();
    for &dt_ps in &DTS_PS {
        rows.push(run_impact(&m, &target, &shape, (10, 50.0, 5), dt_ps, 0.0, duration_s));
    }
    // Sensitivity to the initial condition at the default step: the impact point moved by 1 nm.
    for shift in [1e-9, -1e-9] {
        rows.push(run_impact(&m, &target, &shape, (10, 50.0, 5), 50.0, shift, duration_s));
    }
    rows
}

/// One impact of `(N_p, v, projectile seed)` at step `dt_ps` with the impact point shifted by
/// `shift_m` in x.
fn run_impact(
    m: &Material,
    target: &engine::scenes::target::Target,
    shape: &[engine::contact::Vec3],
    (np, v, seed): (usize, f64, u64),
    dt_ps: f64,
    shift_m: f64,
    duration_s: f64,
) -> ImpactRow {
    let r = m.grain_radius_m;
    let e_tot = impact_energy_j(np, v, m);
    let dt = dt_ps * 1e-12;
    let mut grains = target.grains.clone();
    let spec = ProjectileSpec { grains: np, speed_m_s: v, shift_m: [shift_m, 0.0], seed };
    let impact_xy = launch(&mut grains, &target.domain, m, shape, &spec).expect("launch");
    let mut sim = Simulation::new(*m, ContactOptions::default(), target.domain, grains, StepSettings { dt_s: dt, ..StepSettings::default() }).expect("simulation");
    let initial = to_snapshot(&sim.grains, &sim.domain, r, 0);
    let e0 = sim.energy().total_j();
    let p0 = sim.grains.velocity_sum();
    sim.track_energy();
    let steps = (duration_s / dt).round() as u64;
    let wall = Instant::now();
    let mut max_overlap: f64 = 0.0;
    let (mut closure_quarter, mut closure_half) = (f64::NAN, f64::NAN);
    for k in 1..=steps {
        sim.step();
        let pos = &sim.grains.pos;
        for p in &sim.pairs.pairs {
            max_overlap = max_overlap.max(2.0 * r - PairList::separation(pos, p, &sim.domain).norm());
        }
        if k == steps / 4 || k == steps / 2 {
            let c = (sim.energy().total_j() + sim.ledger.expect("ledger").lost_j() - e0) / e_tot;
            if k == steps / 4 { closure_quarter = c } else { closure_half = c }
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    engine::scenes::impact::guard(&sim, 0.3).expect("guard");
    let ledger = sim.ledger.expect("ledger");
    let closure = (sim.energy().total_j() + ledger.lost_j() - e0) / e_tot;
    let momentum_rel = (sim.grains.velocity_sum() - p0).norm() / (np as f64 * v);
    let damping_fraction = ledger.damping_j / e_tot;
    let final_ = to_snapshot(&sim.grains, &sim.domain, r, sim.step);
    let opts = AnalysisOptions { impact_xy_m: Some(impact_xy), impact_energy_j: Some(e_tot), ..AnalysisOptions::default() };
    let a = analyze(&initial, &final_, &opts).expect("analysis");
    eprintln!("dt = {dt_ps} ps, shift {shift_m:e} m: {steps} steps in {wall_s:.1} s");
    ImpactRow {
        dt_ps,
        shift_m,
        yield_count: a.ejecta.yield_count,
        from_projectile: a.ejecta.from_projectile,
        volume_m3: a.crater.volume_m3,
        depth_m: a.crater.depth_m,
        closure,
        max_overlap_r: max_overlap / r,
        momentum_rel,
        closure_quarter,
        closure_half,
        damping_fraction,
        wall_s,
    }
}

/// Part 3: the corners of the paper's grid on the 25 µm target.
fn corners() {
    let m = Material::silica();
    let target = build_target(&m, &TargetSpec::cube(25e-6, 1), &mut |_, _| {}).expect("target");
    println!();
    println!("## Part 3: grid corners on the 25 µm target (seed 1, {} grains)", target.grains.len());
    println!("damping: energy dissipated by normal damping / E_tot (shows the collision happened in the window)");
    for (np, v, seed, duration_s) in [(500usize, 200.0, 3u64, 0.3e-6), (1, 5.0, 1, 0.5e-6)] {
        let shape = cut_projectile(&m, np, 0.36, seed).expect("projectile");
        println!();
        println!("### N_p = {np} at {v} m/s (projectile seed {seed}, E_tot = {:.3e} J), {duration_s:e} s from launch", impact_energy_j(np, v, &m));
        println!("{:>7} {:>11} {:>11} {:>11} {:>8} {:>11} {:>8} {:>6} {:>7}", "dt(ps)", "closure", "at 1/4", "at 1/2", "maxδ/R", "|Δp|/p_proj", "damping", "yield", "wall(s)");
        let mut rows: Vec<ImpactRow> = Vec::new();
        for dt_ps in [100.0, 50.0, 25.0] {
            let r = run_impact(&m, &target, &shape, (np, v, seed), dt_ps, 0.0, duration_s);
            println!(
                "{:>7} {:>11.3e} {:>11.3e} {:>11.3e} {:>8.4} {:>11.1e} {:>8.3} {:>6} {:>7.1}",
                r.dt_ps, r.closure, r.closure_quarter, r.closure_half, r.max_overlap_r, r.momentum_rel, r.damping_fraction, r.yield_count, r.wall_s
            );
            rows.push(r);
        }
        println!(
            "closure order 100/50: {}, 50/25: {}",
            order(rows[0].closure.abs(), rows[1].closure.abs(), 100.0, 50.0),
            order(rows[1].closure.abs(), rows[2].closure.abs(), 50.0, 25.0)
        );
    }
}

fn print_impact(all: &[ImpactRow]) {
    println!("yield: grains ≥ 3.5 µm above z_s (proj: of them from the projectile); volume, depth: alpha-shape crater (physics.md §9);");
    println!("closure: (E_mech(end) + ledger losses − E_mech(0)) / E_tot, at the end and at 1/4 and 1/2 of the run; maxδ/R: largest overlap at any step");
    println!(
        "{:>7} {:>8} {:>6} {:>5} {:>12} {:>10} {:>11} {:>11} {:>11} {:>8} {:>11} {:>7}",
        "dt(ps)", "shift", "yield", "proj", "volume(µm³)", "depth(µm)", "closure", "at 1/4", "at 1/2", "maxδ/R", "|Δp|/p_proj", "wall(s)"
    );
    for r in all {
        println!(
            "{:>7} {:>8} {:>6} {:>5} {:>12.3} {:>10.4} {:>11.3e} {:>11.3e} {:>11.3e} {:>8.5} {:>11.1e} {:>7.1}",
            r.dt_ps,
            if r.shift_m == 0.0 { "0".to_string() } else { format!("{:+.0}nm", r.shift_m * 1e9) },
            r.yield_count,
            r.from_projectile,
            r.volume_m3 * 1e18,
            r.depth_m * 1e6,
            r.closure,
            r.closure_quarter,
            r.closure_half,
            r.max_overlap_r,
            r.momentum_rel,
            r.wall_s
        );
    }
    let rows: Vec<&ImpactRow> = all.iter().filter(|r| r.shift_m == 0.0).collect();
    let sens: Vec<&ImpactRow> = all.iter().filter(|r| r.shift_m != 0.0).collect();
    println!();
    println!("orders between successive dt (observables against the 10 ps run; closure against 0):");
    println!("{:>12} {:>8} {:>8} {:>8} {:>8} {:>8}", "dt pair", "yield", "volume", "depth", "maxδ/R", "closure");
    let f = rows[0];
    for w in rows[1..].windows(2) {
        let (a, b) = (&w[1], &w[0]); // a: coarser
        let o = |ea: f64, eb: f64| order(ea, eb, a.dt_ps, b.dt_ps);
        println!(
            "{:>12} {:>8} {:>8} {:>8} {:>8} {:>8}",
            format!("{}/{}", a.dt_ps, b.dt_ps),
            o((a.yield_count as f64 - f.yield_count as f64).abs(), (b.yield_count as f64 - f.yield_count as f64).abs()),
            o((a.volume_m3 - f.volume_m3).abs(), (b.volume_m3 - f.volume_m3).abs()),
            o((a.depth_m - f.depth_m).abs(), (b.depth_m - f.depth_m).abs()),
            o((a.max_overlap_r - f.max_overlap_r).abs(), (b.max_overlap_r - f.max_overlap_r).abs()),
            o(a.closure.abs(), b.closure.abs()),
        );
    }
    println!("closure order 25/10: {}", order(rows[1].closure.abs(), rows[0].closure.abs(), rows[1].dt_ps, rows[0].dt_ps));
    let base = rows.iter().find(|r| r.dt_ps == 50.0).expect("50 ps row");
    let spread = |get: &dyn Fn(&ImpactRow) -> f64| sens.iter().map(|r| (get(r) - get(base)).abs()).fold(0.0, f64::max);
    println!();
    println!(
        "sensitivity at 50 ps to a 1 nm shift of the impact point (chaos, not discretisation): |Δvolume| up to {:.1} µm³, |Δdepth| up to {:.3} µm, |Δyield| up to {}",
        spread(&|r| r.volume_m3) * 1e18,
        spread(&|r| r.depth_m) * 1e6,
        spread(&|r| r.yield_count as f64)
    );
}

fn main() {
    let duration = arg("--impact-duration", 1e-6);
    println!("$ cargo run --release -p engine --bin dt-sweep{}", if duration != 1e-6 { format!(" -- --impact-duration {duration:e}") } else { String::new() });
    println!("# engine {} (compat {}), {} threads", engine::ENGINE_VERSION, engine::COMPAT_VERSION, rayon::current_num_threads());
    let t = Instant::now();
    two_grain();
    eprintln!("two-grain part: {:.1} s", t.elapsed().as_secs_f64());
    let rows = impact(duration);
    print_impact(&rows);
    corners();
    println!();
    println!("# total wall time {:.0} s", t.elapsed().as_secs_f64());
}
