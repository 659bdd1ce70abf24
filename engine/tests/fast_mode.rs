//! Fast mode (issue 7): sleeping grains and early termination. What must hold exactly is tested
//! here (a resting grain that is hit behaves bit for bit as if it had never slept; sleep state
//! survives checkpoints; thread count does not matter; the ballistic projection; the stop rule);
//! the error of the approximations against the reference mode is measured by
//! results/bench/fast_vs_reference.py.

use engine::contact::{ContactOptions, Vec3};
use engine::grains::{Grains, kind};
use engine::io::checkpoint::{read_checkpoint, write_checkpoint};
use engine::material::Material;
use engine::pipeline::{Simulation, StepSettings};
use engine::scenes::projectile::{ProjectileSpec, cut_projectile, launch};
use engine::scenes::settle::{EarlyStopSettings, Settle, project_free_clusters};
use engine::scenes::snapshot::to_snapshot;
use engine::sleep::{AWAKE, SleepSettings};

use crate::common::simulation;
use crate::scenes::target25;

/// Two grains: one at rest at the origin of a 50 µm box, one approaching head-on at `v`.
fn two_grains(v: f64, gap_m: f64) -> Grains {
    let r = Material::silica().grain_radius_m;
    let mut g = Grains::default();
    let c = Vec3::new(25e-6, 25e-6, 25e-6);
    g.push(1, kind::TARGET, c, Vec3::zeros(), Vec3::zeros());
    g.push(2, kind::PROJECTILE, c + Vec3::new(2.0 * r + gap_m, 0.0, 0.0), Vec3::new(-v, 0.0, 0.0), Vec3::zeros());
    g
}

/// A grain asleep when it is hit wakes in the same step with its exact force and half kick:
/// the collision is bit-identical to the one without sleeping grains (the grain at rest would
/// not have moved before contact anyway).
#[test]
fn a_sleeping_grain_that_is_hit_collides_exactly_as_an_awake_one() {
    let r = Material::silica().grain_radius_m;
    for v in [0.5, 1.0, 20.0] {
        // Far enough that the resting grain falls asleep before the other arrives.
        let gap = 0.5 * r;
        let steps_to_contact = (gap / v / 5e-11) as u64;
        let settings = SleepSettings { check_every: 5, quiet_checks: 2, ..SleepSettings::default() };
        let mut sleepy = simulation(two_grains(v, gap), ContactOptions::default(), 5e-11);
        sleepy.enable_sleep(settings).unwrap();
        let mut plain = simulation(two_grains(v, gap), ContactOptions::default(), 5e-11);
        let total = steps_to_contact + 4000;
        let mut slept = false;
        for _ in 0..total {
            sleepy.step();
            plain.step();
            slept |= sleepy.sleep.as_ref().unwrap().state[0] != AWAKE;
        }
        assert!(slept || steps_to_contact < 10, "v = {v}: the resting grain never slept");
        assert_eq!(sleepy.grains.pos, plain.grains.pos, "v = {v}");
        assert_eq!(sleepy.grains.vel, plain.grains.vel, "v = {v}");
        assert_eq!(sleepy.grains.omega, plain.grains.omega, "v = {v}");
    }
}

/// A quiescent target falls asleep almost entirely, and then costs almost nothing per step.
#[test]
fn a_quiescent_target_sleeps_and_stops_costing() {
    let t = target25();
    let mut sim = Simulation::new(Material::silica(), ContactOptions::default(), t.domain, t.grains.clone(), StepSettings::default()).unwrap();
    sim.track_energy();
    sim.enable_sleep(SleepSettings::default()).unwrap();
    let s = SleepSettings::default();
    sim.run(s.check_every as u64 * (s.quiet_checks as u64 + 2));
    let (awake, _halo, asleep) = sim.sleep.as_ref().unwrap().counts();
    let n = sim.grains.len();
    assert!(asleep as f64 > 0.95 * n as f64, "asleep {asleep} of {n} (awake {awake})");
    let before = sim.work;
    sim.run(100);
    let evaluated = (sim.work.pair_evaluations - before.pair_evaluations) as f64 / 100.0;
    assert!(evaluated < 0.1 * sim.pairs.len() as f64, "{evaluated} pair evaluations per step of {} pairs", sim.pairs.len());
    // The kinetic energy removed is recorded: the relaxed target moves at < 0.01 m/s.
    let removed = sim.ledger.unwrap().sleep_removed_j;
    let bound = 0.5 * Material::silica().grain_mass_kg() * 0.01f64.powi(2) * n as f64;
    assert!(removed > 0.0 && removed < bound, "removed {removed} J, bound {bound} J");
}

/// A small impact with sleeping grains, for the invariants below.
fn sleepy_impact() -> Simulation {
    let t = target25();
    let m = Material::silica();
    let mut grains = t.grains.clone();
    let shape = cut_projectile(&m, 10, 0.36, 2).unwrap();
    launch(&mut grains, &t.domain, &m, &shape, &ProjectileSpec { grains: 10, speed_m_s: 50.0, shift_m: [0.0, 0.0], seed: 2 }).unwrap();
    let mut sim = Simulation::new(m, ContactOptions::default(), t.domain, grains, StepSettings::default()).unwrap();
    sim.track_energy();
    sim.enable_sleep(SleepSettings { check_every: 20, quiet_checks: 2, ..SleepSettings::default() }).unwrap();
    sim
}

/// With sleeping grains, results are still the same for 1 and 2 threads, and a run restored
/// from a checkpoint (sleep state included) ends exactly where the uninterrupted run ends.
#[test]
fn sleep_is_thread_count_independent_and_survives_checkpoints() {
    let run = |threads: usize, split: Option<u64>| -> Simulation {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let mut sim = sleepy_impact();
            if let Some(k) = split {
                sim.run(k);
                let dir = tempfile::tempdir().unwrap();
                let path = dir.path().join("c.bin");
                write_checkpoint(&path, &sim, &ContactOptions::default(), "key").unwrap();
                sim = read_checkpoint(&path, "key").unwrap().0;
                sim.run(1500 - k);
            } else {
                sim.run(1500);
            }
            sim
        })
    };
    let one = run(1, None);
    let (awake, halo, asleep) = one.sleep.as_ref().unwrap().counts();
    assert!(asleep > 0 && awake > 0, "awake {awake}, halo {halo}, asleep {asleep}: the test must exercise both");
    let two = run(2, None);
    assert_eq!(one.grains.pos, two.grains.pos);
    assert_eq!(one.grains.vel, two.grains.vel);
    let resumed = run(1, Some(730));
    assert_eq!(one.grains.pos, resumed.grains.pos);
    assert_eq!(one.grains.omega, resumed.grains.omega);
    assert_eq!(one.sleep.as_ref().unwrap().state, resumed.sleep.as_ref().unwrap().state);
    assert_eq!(one.ledger, resumed.ledger);
}

/// The energy budget still closes with sleeping grains: E_mech + losses (sleep removals
/// included) stays at its initial value to the same bound as without them.
#[test]
fn energy_budget_closes_with_sleeping_grains() {
    let mut sim = sleepy_impact();
    let e0 = sim.energy().total_j();
    let e_tot = 0.5 * 10.0 * sim.material.grain_mass_kg() * 50.0f64.powi(2);
    sim.run(3000);
    let closure = (sim.energy().total_j() + sim.ledger.unwrap().lost_j() - e0) / e_tot;
    assert!(closure.abs() < 5e-3, "closure {closure:e} of E_tot");
    assert!(sim.ledger.unwrap().sleep_removed_j > 0.0);
}

/// Ballistic projection: a free grain flying away moves by v (t_end − t); the bed and a grain
/// heading back move with the bed's drift; the returning grain's energy counts as unsettled.
#[test]
fn free_clusters_are_carried_ballistically_and_the_bed_with_its_drift() {
    let m = Material::silica();
    let r = m.grain_radius_m;
    let bond = 2.0 * r - m.equilibrium_overlap_m();
    let mut g = Grains::default();
    let drift = Vec3::new(0.0, 0.0, -0.1);
    // The bed: a chain of 5 touching grains drifting down.
    for k in 0..5 {
        g.push(k + 1, kind::TARGET, Vec3::new(10e-6 + k as f64 * bond, 25e-6, 10e-6), drift, Vec3::zeros());
    }
    g.push(6, kind::TARGET, Vec3::new(20e-6, 25e-6, 20e-6), Vec3::new(0.5, 0.0, 2.0), Vec3::zeros());
    g.push(7, kind::TARGET, Vec3::new(30e-6, 25e-6, 20e-6), Vec3::new(0.0, 0.0, -1.0), Vec3::zeros());
    let sim = simulation(g, ContactOptions::default(), 5e-11);
    let t_end = 20e-6;
    let p = project_free_clusters(&sim, t_end);
    let dt = t_end - sim.time_s();
    assert_eq!((p.free_grains, p.returning_grains), (2, 1));
    assert!((p.bed_velocity_m_s - drift).norm() < 1e-15);
    let close = |a: Vec3, b: Vec3| (a - b).norm() < 1e-15;
    assert!(close(p.grains.pos[5], sim.grains.pos[5] + Vec3::new(0.5, 0.0, 2.0) * dt));
    assert!(close(p.grains.pos[6], sim.grains.pos[6] + drift * dt));
    assert!(close(p.grains.pos[0], sim.grains.pos[0] + drift * dt));
    let returning_ke = 0.5 * m.grain_mass_kg() * 1.0;
    assert!((p.unsettled_kinetic_j - returning_ke).abs() < 1e-9 * returning_ke, "{} vs {returning_ke}", p.unsettled_kinetic_j);
}

/// The stop rule: a bed at rest stops at the second check (two checks agree), not the first; a
/// kinetic-energy threshold it cannot meet never stops it; checks start at min_time_s.
#[test]
fn a_settled_bed_stops_at_the_second_check_and_only_then() {
    let t = target25();
    let m = Material::silica();
    let sim = Simulation::new(m, ContactOptions::default(), t.domain, t.grains.clone(), StepSettings::default()).unwrap();
    let initial = to_snapshot(&sim.grains, &sim.domain, m.grain_radius_m, 0);
    let opts = engine::analysis::AnalysisOptions { impact_energy_j: Some(1e-10), ..Default::default() };
    let settings = EarlyStopSettings { min_time_s: 1e-6, ..EarlyStopSettings::default() };
    let mut settle = Settle::new(settings).unwrap();
    assert!(!settle.due(10_000, 5e-11), "before min_time_s");
    assert!(settle.due(20_000, 5e-11) && !settle.due(20_001, 5e-11));
    let e_tot = 1e-10;
    assert!(settle.check(&sim, &initial, &opts, e_tot, 400_000).unwrap().is_none(), "one check is not enough");
    let report = settle.check(&sim, &initial, &opts, e_tot, 400_000).unwrap().expect("two agreeing checks stop the run");
    assert_eq!(report.probes.len(), 2);
    assert!((report.projected_to_s - 20e-6).abs() < 1e-18);
    let mut strict = Settle::new(EarlyStopSettings { bed_kinetic_fraction: 1e-300, ..settings }).unwrap();
    for _ in 0..3 {
        assert!(strict.check(&sim, &initial, &opts, e_tot, 400_000).unwrap().is_none());
    }
    assert!(strict.probes.iter().all(|p| p.crater.is_none()), "the analysis runs only once the bed is calm");
    // A window of two checks: the third check is the first that may stop, and its reason says so.
    let mut windowed = Settle::new(EarlyStopSettings { stable_checks: 2, ..settings }).unwrap();
    for k in 0..2 {
        assert!(windowed.check(&sim, &initial, &opts, e_tot, 400_000).unwrap().is_none(), "check {k} of a window of 2");
    }
    let report = windowed.check(&sim, &initial, &opts, e_tot, 400_000).unwrap().expect("three agreeing checks stop it");
    assert_eq!(report.probes.len(), 3);
    assert!(report.reason.contains("each of the 2 checks"), "{}", report.reason);
    assert!(EarlyStopSettings { stable_checks: 0, ..settings }.validate().is_err());
    // The window is left out of the identity at its default, so older run keys hold.
    let json = serde_json::to_string(&settings).unwrap();
    assert!(!json.contains("stable_checks"), "{json}");
    assert!(serde_json::to_string(&EarlyStopSettings { stable_checks: 2, ..settings }).unwrap().contains("\"stable_checks\":2"));
    assert!(EarlyStopSettings { check_every_s: 0.0, ..settings }.validate().is_err());
    assert!(SleepSettings { speed_m_s: f64::NAN, ..SleepSettings::default() }.validate().is_err());
}
