//! Invariants of free clusters: momentum, angular momentum, energy, thread-count determinism,
//! and a golden file of forces and torques.

use crate::common::{aggregate, simulation};
use engine::contact::{ContactOptions, Vec3};
use engine::material::Material;
use engine::pipeline::Simulation;

fn angular_momentum(sim: &Simulation) -> Vec3 {
    let m = sim.material.grain_mass_kg();
    let i = sim.material.moment_of_inertia_kg_m2();
    sim.grains.angular_momentum_per_mass(i / m) * m
}

/// Linear and angular momentum of an isolated cluster (full model: damping, yielding, contacts
/// forming and breaking at 2 m/s) are conserved to round-off over 5000 steps.
#[test]
fn momentum_and_angular_momentum_are_conserved() {
    let mut sim = simulation(aggregate(100, 3, 2.0, 2e6), ContactOptions::default(), 5e-11);
    let m = sim.material.grain_mass_kg();
    let p0 = sim.grains.velocity_sum() * m;
    let l0 = angular_momentum(&sim);
    // Scales: Σ m|v| and Σ (m|x||v| + I|ω|).
    let p_scale: f64 = sim.grains.vel.iter().map(|v| m * v.norm()).sum();
    let l_scale: f64 = sim.grains.pos.iter().zip(&sim.grains.vel).map(|(x, v)| m * x.norm() * v.norm()).sum::<f64>()
        + sim.grains.omega.iter().map(|w| sim.material.moment_of_inertia_kg_m2() * w.norm()).sum::<f64>();
    sim.track_energy();
    sim.run(5000);
    // The run exercised the dissipative physics (not a trivially quiet cluster).
    let ledger = sim.ledger.unwrap();
    assert!(ledger.damping_j > 0.0 && ledger.rolling_yield_j > 0.0, "{ledger:?}");
    let dp = (sim.grains.velocity_sum() * m - p0).norm();
    let dl = (angular_momentum(&sim) - l0).norm();
    assert!(dp <= 1e-12 * p_scale, "Δp = {dp} (scale {p_scale})");
    assert!(dl <= 1e-12 * l_scale, "ΔL = {dl} (scale {l_scale})");
}

/// Total energy of a free 100-grain cluster with damping and yielding switched off.
///
/// Two facts shape this test (physics.md §3, §7). (1) The model itself is not conservative: the
/// sliding and twisting stiffnesses follow a(δ) while the springs are held (LAMMPS `mindlin`
/// behaviour), so ½k|s|² changes without work; measured, that alone is 1.2e-5 of the total
/// energy here, independent of Δt. The ledger records that work exactly, and the conserved
/// quantity is E_mech − W_stiffness. (2) Velocity Verlet conserves that up to a bounded error
/// ∝ Δt² (≈ 1e-7 at 20 ps here), plus O(f_adh v Δt) whenever a contact forms. So: below 1e-6 of
/// the total at Δt = 5 ps over 10⁵ steps, no secular drift, and a smaller error at the smaller
/// step.
#[test]
fn energy_is_conserved_without_dissipation() {
    let options = ContactOptions { no_yielding: true, ..ContactOptions::default() };
    let run = |dt: f64, steps: u64| -> (f64, f64, f64) {
        let mut material = Material::silica();
        material.dissipation_a_s = 0.0;
        let mut sim = Simulation::new(
            material,
            options,
            engine::domain::Domain::square(50e-6).unwrap(),
            aggregate(100, 5, 0.02, 2e4),
            engine::pipeline::StepSettings { dt_s: dt, ..Default::default() },
        )
        .unwrap();
        sim.track_energy();
        let e0 = sim.energy().total_j();
        let (mut worst, mut first_half, mut second_half) = (0.0f64, 0.0f64, 0.0f64);
        for k in 0..steps {
            sim.step();
            if k % 100 == 99 {
                let de = (sim.energy().total_j() + sim.ledger.unwrap().lost_j() - e0).abs();
                worst = worst.max(de);
                if k < steps / 2 { first_half = first_half.max(de) } else { second_half = second_half.max(de) }
            }
        }
        let ledger = sim.ledger.unwrap();
        assert!(ledger.stiffness_work_j != 0.0 && ledger.damping_j == 0.0, "{ledger:?}");
        (worst / e0.abs(), first_half / e0.abs(), second_half / e0.abs())
    };
    let (fine, early, late) = run(5e-12, 100_000);
    assert!(fine <= 1e-6, "relative energy error {fine} at 5 ps");
    assert!(late <= 3.0 * early + 1e-12, "energy drifts: {early} then {late}");
    let (coarse, _, _) = run(2e-11, 25_000);
    eprintln!("energy error: {coarse:.3e} at 20 ps, {fine:.3e} at 5 ps (halves: {early:.3e}, {late:.3e})");
    assert!(coarse > fine, "error {coarse} at 20 ps vs {fine} at 5 ps");
}

/// Bit-identical results with 1 and 2 threads (3000 grains, so the parallel phases really split).
#[test]
fn same_result_bit_for_bit_with_one_and_two_threads() {
    let run = |threads: usize| -> Vec<u64> {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = simulation(aggregate(3000, 9, 3.0, 1e6), ContactOptions::default(), 5e-11);
            sim.run(300);
            let g = &sim.grains;
            g.pos.iter().chain(&g.vel).chain(&g.omega).flat_map(|v| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()).collect()
        })
    };
    assert!(run(1) == run(2), "1 and 2 threads differ");
}

