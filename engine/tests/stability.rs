//! Numerical stability (issue 8): convergence in the time step of the two-grain restitution
//! coefficient and of a small impact's energy budget, and the corners of the paper's grid
//! (N_p = 500 at 200 m/s, N_p = 1 at 5 m/s) on a reduced target. The full table, Δt = 10–100 ps,
//! is `cargo run --release -p engine --bin dt-sweep` (results/stability/dt-sweep-2026-12-13.log).

use engine::contact::{ContactOptions, Vec3};
use engine::material::Material;
use engine::neighbor::PairList;
use engine::pipeline::{EnergyLedger, Simulation, StepSettings};
use engine::scenes::collide::Collision;
use engine::scenes::impact::guard;
use engine::scenes::projectile::{ProjectileSpec, cut_projectile, impact_energy_j, launch};

use crate::scenes::target25;

/// Worst |COR − reference| over 8 contact phases at step `dt_s`.
fn worst_cor_error(v: f64, dt_s: f64, crossing_correction: bool, reference: f64) -> f64 {
    (0..8)
        .map(|k| {
            let mut c = Collision::new(v);
            c.dt_s = dt_s;
            c.contact_phase = k as f64 / 8.0;
            c.options.adhesion_crossing_correction = crossing_correction;
            let o = c.run().unwrap();
            assert!(!o.stuck, "v = {v}, dt = {dt_s}: stuck");
            (o.cor - reference).abs()
        })
        .fold(0.0, f64::max)
}

/// The converged COR: default integrator at 0.5 ps, contact at the start of a step.
fn converged_cor(v: f64) -> f64 {
    let mut c = Collision::new(v);
    c.dt_s = 0.5e-12;
    c.contact_phase = 0.0;
    c.run().unwrap().cor
}

/// The two-grain COR (Eq. 2, A = 0.5 ns) converges in Δt at first order, not second: the
/// viscoelastic damping force is evaluated with the half-step velocities of the LAMMPS
/// `nve/sphere` scheme (physics.md §4), a lag of Δt/2 in a velocity-dependent force. With A = 0
/// the same collisions converge at second order or better (two_grain.rs), so the damping is the
/// first-order term. Measured worst-phase errors against the 0.5 ps reference (dt-sweep log):
///
/// | v (m/s) | 10 ps | 25 ps | 50 ps | 100 ps | order 25→50 |
/// |---|---|---|---|---|---|
/// | 1 | 1.8e-4 | 4.8e-4 | 9.7e-4 | 2.3e-3 | 1.01 |
/// | 5 | 2.0e-4 | 5.8e-4 | 1.3e-3 | 2.9e-3 | 1.15 |
/// | 50 | 4.7e-4 | 1.2e-3 | 2.9e-3 | 6.7e-3 | 1.28 |
/// | 200 | 7.7e-4 | 2.2e-3 | 4.5e-3 | 1.1e-2 | 1.01 |
///
/// Tested for each v: the error grows monotonically from 10 to 25, 50 and 100 ps; the order
/// between 25 and 50 ps is at least 0.8; and every error is below 1.2e-4 per ps of step
/// (the measured worst is 1.07e-4 per ps, at 200 m/s and 100 ps).
#[test]
fn two_grain_cor_converges_at_first_order_in_the_time_step() {
    for v in [1.0, 5.0, 50.0, 200.0] {
        let reference = converged_cor(v);
        let dts_ps = [10.0, 25.0, 50.0, 100.0];
        let e: Vec<f64> = dts_ps.iter().map(|&dt| worst_cor_error(v, dt * 1e-12, true, reference)).collect();
        eprintln!("v = {v}: worst-phase COR errors {e:?} at {dts_ps:?} ps");
        for k in 1..e.len() {
            assert!(e[k] > e[k - 1], "v = {v}: error not growing with dt: {e:?}");
        }
        let order = (e[2] / e[1]).ln() / 2f64.ln();
        assert!(order >= 0.8, "v = {v}: order {order} between 25 and 50 ps ({e:?})");
        for (dt, err) in dts_ps.iter().zip(&e) {
            assert!(*err <= 1.2e-4 * dt, "v = {v}, dt = {dt} ps: error {err} above 1.2e-4 per ps");
        }
    }
}

/// The adhesion crossing correction matters where the adhesive impulse is a large part of the
/// collision, i.e. at low speed: at 1 m/s plain Verlet's worst-phase error is 3.0–5.5 × the
/// corrected one at every step from 10 to 100 ps (tested: ≥ 2.5 ×). At 50 and 200 m/s the
/// collision is dominated by Hertz and damping and both integrators give the same COR to
/// within 2e-4 at every phase (measured ≤ 2e-5 at 50 ps).
#[test]
fn crossing_correction_matters_only_for_slow_collisions() {
    let reference = converged_cor(1.0);
    for dt_ps in [10.0, 25.0, 50.0, 75.0, 100.0] {
        let dt = dt_ps * 1e-12;
        let (corrected, plain) = (worst_cor_error(1.0, dt, true, reference), worst_cor_error(1.0, dt, false, reference));
        assert!(plain >= 2.5 * corrected, "dt = {dt_ps} ps: plain {plain} vs corrected {corrected}");
    }
    for v in [50.0, 200.0] {
        for k in 0..8 {
            let run = |corr: bool| {
                let mut c = Collision::new(v);
                c.contact_phase = k as f64 / 8.0;
                c.options.adhesion_crossing_correction = corr;
                c.run().unwrap().cor
            };
            let (a, b) = (run(true), run(false));
            assert!((a - b).abs() <= 2e-4, "v = {v}, phase {k}/8: {a} vs {b}");
        }
    }
}

/// What an impact run measures for the stability checks.
struct Outcome {
    /// (E_mech(end) + ledger losses − E_mech(0)) / E_tot.
    closure: f64,
    /// |Σ v(end) − Σ v(0)| / (N_p v): the momentum change relative to the projectile's.
    momentum_rel: f64,
    /// Largest overlap at any step, over R.
    max_overlap_r: f64,
    ledger: EnergyLedger,
}

/// N_p grains at v into the 25 µm test target for `steps` steps of `dt_s`, with the guard
/// (non-finite state, overlap > 0.3 R) every 200 steps and at the end.
fn impact(np: usize, v: f64, seed: u64, dt_s: f64, steps: u64) -> Outcome {
    let m = Material::silica();
    let r = m.grain_radius_m;
    let t = target25();
    let mut grains = t.grains.clone();
    let shape = cut_projectile(&m, np, 0.36, seed).unwrap();
    launch(&mut grains, &t.domain, &m, &shape, &ProjectileSpec { grains: np, speed_m_s: v, shift_m: [0.0, 0.0], seed }).unwrap();
    let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, grains, StepSettings { dt_s, ..StepSettings::default() }).unwrap();
    let e0 = sim.energy().total_j();
    let p0 = sim.grains.velocity_sum();
    sim.track_energy();
    let mut max_overlap: f64 = 0.0;
    for k in 1..=steps {
        sim.step();
        for p in &sim.pairs.pairs {
            max_overlap = max_overlap.max(2.0 * r - PairList::separation(&sim.grains.pos, p, &sim.domain).norm());
        }
        if k % 200 == 0 {
            guard(&sim, 0.3).unwrap();
        }
    }
    guard(&sim, 0.3).unwrap();
    let ledger = sim.ledger.unwrap();
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    assert!(sim.grains.pos.iter().chain(&sim.grains.vel).chain(&sim.grains.omega).all(finite), "non-finite state");
    let parts = sim.energy();
    for x in [parts.translational_j, parts.rotational_j, parts.normal_potential_j, parts.spring_potential_j, ledger.lost_j()] {
        assert!(x.is_finite(), "non-finite energy {parts:?} {ledger:?}");
    }
    Outcome {
        closure: (parts.total_j() + ledger.lost_j() - e0) / impact_energy_j(np, v, &m),
        momentum_rel: (sim.grains.velocity_sum() - p0).norm() / (np as f64 * v),
        max_overlap_r: max_overlap / r,
        ledger,
    }
}

/// The budget closure of a small impact (N_p = 10 at 50 m/s, 0.25 µs) at the coarse end of
/// the step range, where `impact_energy_budget_closes_at_second_order` (50 → 25 ps) does not
/// look: measured −5.60e-3 at 100 ps, −3.09e-3 at 75 ps, −1.35e-3 at 50 ps (orders 2.07 and
/// 2.04; dt-sweep log). Tested: negative (the discretisation loses energy) and shrinking at
/// order ≥ 1.7 per step pair, |closure| ≤ 7e-3 at 100 ps. The largest overlap stays near
/// 0.035 R (far below the guard's 0.3 R) and within 3 % between 100 and 50 ps.
#[test]
fn small_impact_budget_closure_is_second_order_from_100_to_50_ps() {
    let dts_ps = [100.0, 75.0, 50.0];
    let runs: Vec<Outcome> = dts_ps.iter().map(|&dt| impact(10, 50.0, 5, dt * 1e-12, (0.25e-6 / (dt * 1e-12)).round() as u64)).collect();
    for (dt, o) in dts_ps.iter().zip(&runs) {
        eprintln!("dt = {dt} ps: closure {:.3e}, max overlap {:.5} R, momentum {:.1e}", o.closure, o.max_overlap_r, o.momentum_rel);
        assert!(o.closure < 0.0, "dt = {dt} ps: closure {}", o.closure);
        assert!(o.max_overlap_r < 0.05, "dt = {dt} ps: max overlap {} R", o.max_overlap_r);
    }
    assert!(runs[0].closure.abs() <= 7e-3, "closure {} at 100 ps", runs[0].closure);
    for k in 1..3 {
        let order = (runs[k - 1].closure / runs[k].closure).ln() / (dts_ps[k - 1] / dts_ps[k]).ln();
        assert!(order >= 1.7, "closure order {order} between {} and {} ps", dts_ps[k - 1], dts_ps[k]);
    }
    let (a, b) = (runs[0].max_overlap_r, runs[2].max_overlap_r);
    assert!((a / b - 1.0).abs() <= 0.03, "max overlap {a} R at 100 ps vs {b} R at 50 ps");
}

/// Corner of the paper's grid: N_p = 500 at 200 m/s (the largest, fastest projectile,
/// E_tot = 3.7e-8 J) into the 25 µm target (the smallest box that fits a 500-grain aggregate,
/// r_p = 8.5 µm), 0.3 µs at 50 ps: the aggregate ploughs through most of the bed, damping takes
/// 59 % of E_tot, the largest overlap is 0.11 R. Budget closure measured (dt-sweep log):
/// −3.87e-3 at 100 ps, −1.12e-3 at 50 ps, −2.99e-4 at 25 ps (order 1.8–1.9). Tested at 50 ps: no
/// non-finite value, the guard (overlap ≤ 0.3 R) passes every 200 steps, momentum conserved to
/// 1e-6 of the projectile's (measured 3e-15), the collision happened (damping > 10 % of E_tot),
/// |closure| ≤ 2e-3 and the largest overlap below 0.15 R.
#[test]
fn corner_500_grains_at_200_m_s_stays_finite_and_closes_its_budget() {
    let e_tot = impact_energy_j(500, 200.0, &Material::silica());
    let o = impact(500, 200.0, 3, 5e-11, 6000);
    eprintln!("N_p = 500 at 200 m/s: closure {:.3e}, momentum {:.1e}, max overlap {:.4} R, ledger {:?}", o.closure, o.momentum_rel, o.max_overlap_r, o.ledger);
    assert!(o.momentum_rel <= 1e-6, "momentum change {}", o.momentum_rel);
    assert!(o.ledger.damping_j > 0.1 * e_tot, "damping {} of E_tot {e_tot}: no collision?", o.ledger.damping_j);
    assert!(o.closure.abs() <= 2e-3, "closure {}", o.closure);
    assert!(o.max_overlap_r < 0.15, "max overlap {} R", o.max_overlap_r);
}

/// Corner of the paper's grid: N_p = 1 at 5 m/s (the smallest, slowest projectile,
/// E_tot = 4.6e-14 J) into the 25 µm target, 0.5 µs at 50 ps: the grain bounces off or sticks at
/// the surface, damping takes 36 % of E_tot, the largest overlap is 0.005 R. Budget closure
/// measured: −3.66e-4 at 100 ps, +3.08e-5 at 50 ps, −6.66e-5 at 25 ps: small but not monotone below
/// 50 ps. It is the impact's own error, not the bed's (the bed alone drifts by < 1e-10 of this
/// E_tot in 0.5 µs): one grain makes few contacts, so the crossing errors of individual contacts,
/// whose sequence changes with the step, do not average out. Tested at 50 ps: finite, guard,
/// momentum to 1e-6, damping > 10 % of E_tot, |closure| ≤ 1e-4.
#[test]
fn corner_1_grain_at_5_m_s_stays_finite_and_closes_its_budget() {
    let e_tot = impact_energy_j(1, 5.0, &Material::silica());
    let o = impact(1, 5.0, 1, 5e-11, 10_000);
    eprintln!("N_p = 1 at 5 m/s: closure {:.3e}, momentum {:.1e}, max overlap {:.4} R, ledger {:?}", o.closure, o.momentum_rel, o.max_overlap_r, o.ledger);
    assert!(o.momentum_rel <= 1e-6, "momentum change {}", o.momentum_rel);
    assert!(o.ledger.damping_j > 0.1 * e_tot, "damping {} of E_tot {e_tot}: no collision?", o.ledger.damping_j);
    assert!(o.closure.abs() <= 1e-4, "closure {}", o.closure);
}
