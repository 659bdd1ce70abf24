//! Single-contact tests of physics.md §7: two grains at the equilibrium overlap, loaded slowly
//! by external forces or torques (quasi-static ramps over many oscillation periods).

use crate::common;
use engine::contact::{ContactHistory, ContactLaw, ContactOptions, PairEnergy, Vec3};
use engine::grains::{Grains, kind};
use engine::material::Material;
use engine::pipeline::Simulation;
use std::f64::consts::PI;

const DT: f64 = 5e-11;

/// Two resting grains along x at the equilibrium overlap: grain 0 is i (at +x), grain 1 is j.
fn resting_pair() -> Simulation {
    let m = Material::silica();
    let d = 2.0 * m.grain_radius_m - m.equilibrium_overlap_m();
    let c = Vec3::new(25e-6, 25e-6, 25e-6);
    let mut g = Grains::default();
    g.push(1, kind::TARGET, c + Vec3::new(0.5 * d, 0.0, 0.0), Vec3::zeros(), Vec3::zeros());
    g.push(2, kind::TARGET, c - Vec3::new(0.5 * d, 0.0, 0.0), Vec3::zeros(), Vec3::zeros());
    let mut sim = common::simulation(g, ContactOptions::default(), DT);
    sim.external_force = vec![Vec3::zeros(); 2];
    sim.external_torque = vec![Vec3::zeros(); 2];
    sim
}

fn history(sim: &Simulation) -> ContactHistory {
    assert_eq!(sim.pairs.len(), 1);
    sim.pairs.history[0]
}

/// Quasi-static pull-off: the tensile force that separates a resting contact is f_adh (within
/// 2 %, ramp over 200 ring-down times), and the work from δ_eq to 0 along the equilibrium path is
/// the well depth E_well = (3/5) f_adh δ_eq (quadrature of the kernel force, 1e-6).
#[test]
fn pull_off_at_adhesion_force_and_work_is_well_depth() {
    let m = Material::silica();
    let f_adh = m.adhesion_force_n();
    let mut sim = resting_pair();
    let ramp_steps = 60_000u64;
    let mut broke_at = None;
    for k in 0..2 * ramp_steps {
        let f = 1.5 * f_adh * k as f64 / ramp_steps as f64;
        sim.external_force = vec![Vec3::new(f, 0.0, 0.0), Vec3::new(-f, 0.0, 0.0)];
        sim.step();
        if (sim.grains.pos[0] - sim.grains.pos[1]).norm() >= 2.0 * m.grain_radius_m {
            broke_at = Some(f);
            break;
        }
    }
    let f = broke_at.expect("contact never broke");
    assert!((f / f_adh - 1.0).abs() < 0.02, "pull-off at {f} N vs f_adh {f_adh} N");

    // Work along the quasi-static path: ∫₀^δeq (f_adh − k_H δ^{3/2}) dδ from the kernel itself.
    let law = ContactLaw::new(&m, &ContactOptions::default()).unwrap();
    let (n, d_eq) = (20_000, m.equilibrium_overlap_m());
    let mut work = 0.0;
    for k in 0..n {
        let delta = (k as f64 + 0.5) / n as f64 * d_eq;
        let r = Vec3::new(2.0 * m.grain_radius_m - delta, 0.0, 0.0);
        let load = law
            .evaluate::<false>(r, Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0.0, &mut ContactHistory::ZERO.clone(), &mut PairEnergy::default())
            .unwrap();
        work += -load.force_i.x * d_eq / n as f64;
    }
    assert!((work / m.well_depth_j() - 1.0).abs() < 1e-6, "work {work} vs E_well {}", m.well_depth_j());
}

/// Counter-rotating torques ±τ ⊥ n (pure rolling): below D_r the pair sticks with a relative
/// rotation τ/(k_r R_red) (5 %); it yields at τ = D_r (3 %) and then rolls with growing relative
/// spin; no slip and no twist build up.
#[test]
fn rolling_sticks_below_and_yields_at_rolling_torque() {
    let m = Material::silica();
    let d_r = m.rolling_yield_torque_n_m();
    let k_r = 2.0 * m.adhesion_force_n();
    let mut sim = resting_pair();
    let ramp_steps = 120_000u64; // ≈ 20 rolling periods (0.3 µs each)
    let (mut checked_elastic, mut yielded_at, mut spin_at_yield) = (false, None, 0.0);
    for k in 0..ramp_steps {
        let tau = 2.0 * d_r * k as f64 / ramp_steps as f64;
        sim.external_torque = vec![Vec3::new(0.0, tau, 0.0), Vec3::new(0.0, -tau, 0.0)];
        sim.step();
        let h = history(&sim);
        if !checked_elastic && tau >= 0.5 * d_r {
            let angle = h.roll_m.norm() / m.reduced_radius_m();
            let expected = tau / (k_r * m.reduced_radius_m());
            assert!((angle / expected - 1.0).abs() < 0.05, "rolling angle {angle} vs {expected}");
            assert!(expected <= 2.7e-4);
            checked_elastic = true;
        }
        if yielded_at.is_none() && k_r * h.roll_m.norm() >= d_r * (1.0 - 1e-12) {
            yielded_at = Some(tau);
            spin_at_yield = (sim.grains.omega[0] - sim.grains.omega[1]).norm();
        }
        assert!(h.slide_m.norm() < 1e-6 * 9.7e-9, "slip built up: {}", h.slide_m.norm());
        assert!(h.twist_rad.abs() < 1e-12);
    }
    let tau = yielded_at.expect("rolling never yielded");
    assert!((tau / d_r - 1.0).abs() < 0.03, "rolling yielded at {tau} vs D_r {d_r}");
    let spin_end = (sim.grains.omega[0] - sim.grains.omega[1]).norm();
    assert!(spin_end > 10.0 * spin_at_yield.max(1.0), "no steady rolling: {spin_at_yield} → {spin_end}");
}

/// Opposite torques ±τ n: the twisting spring yields at D_t = G a³/(3π) (3 %).
#[test]
fn twisting_yields_at_twisting_torque() {
    let m = Material::silica();
    let a_eq = m.contact_radius_m(m.equilibrium_overlap_m());
    let d_t = m.twisting_yield_torque_n_m(a_eq);
    let k_tw = 16.0 / 3.0 * m.shear_modulus_pa() * a_eq.powi(3);
    let mut sim = resting_pair();
    let ramp_steps = 100_000u64; // ≈ 20 twisting periods (0.24 µs each)
    for k in 0..ramp_steps {
        let tau = 2.0 * d_t * k as f64 / ramp_steps as f64;
        sim.external_torque = vec![Vec3::new(tau, 0.0, 0.0), Vec3::new(-tau, 0.0, 0.0)];
        sim.step();
        if k_tw * history(&sim).twist_rad.abs() >= d_t * (1.0 - 1e-9) {
            assert!((tau / d_t - 1.0).abs() < 0.03, "twist yielded at {tau} vs D_t {d_t}");
            // The critical angle is 1/(16π) rad (physics.md §3).
            assert!((history(&sim).twist_rad.abs() * 16.0 * PI - 1.0).abs() < 0.01);
            return;
        }
    }
    panic!("twisting never yielded");
}

/// Opposite tangential forces with the spins held at zero: the sliding spring yields when the
/// load reaches f_slide(a) = ½ G π a² (3 %), far above f_adh (27.6× at a_eq). The elastic slide
/// (9.7 nm) tilts the pair and opens the contact slightly, so a at yield is a few % below a_eq:
/// the test compares with f_slide at the current a.
#[test]
fn sliding_yields_at_sliding_force() {
    let m = Material::silica();
    let a_eq = m.contact_radius_m(m.equilibrium_overlap_m());
    let f_slide = m.sliding_yield_force_n(a_eq);
    assert!((f_slide / m.adhesion_force_n() - 27.6).abs() < 0.1);
    let mut sim = resting_pair();
    let ramp_steps = 20_000u64; // ≈ 100 tangential periods (≈ 10 ns each with spins held)
    for k in 0..ramp_steps {
        let f = 2.0 * f_slide * k as f64 / ramp_steps as f64;
        sim.external_force = vec![Vec3::new(0.0, f, 0.0), Vec3::new(0.0, -f, 0.0)];
        sim.step();
        for g in 0..2 {
            sim.grains.omega[g] = Vec3::zeros();
            sim.grains.torque[g] = Vec3::zeros();
        }
        let h = history(&sim);
        let a = m.contact_radius_m(2.0 * m.grain_radius_m - (sim.grains.pos[0] - sim.grains.pos[1]).norm());
        let k_s = 8.0 * m.pair_shear_modulus_pa() * a;
        if k_s * h.slide_m.norm() >= m.sliding_yield_force_n(a) * (1.0 - 1e-9) {
            let expected = m.sliding_yield_force_n(a);
            assert!((f / expected - 1.0).abs() < 0.03, "sliding yielded at {f} vs f_slide(a) {expected}");
            assert!((a / a_eq - 1.0).abs() < 0.1, "contact radius {a} vs a_eq {a_eq}");
            return;
        }
    }
    panic!("sliding never yielded");
}

/// A rigidly co-rotating pair keeps all three springs at zero (to round-off) over 10⁴ steps.
#[test]
fn rigidly_corotating_pair_keeps_springs_relaxed() {
    let mut sim = resting_pair();
    let omega = Vec3::new(0.0, 0.3e5, 1e5);
    for g in 0..2 {
        let r = sim.grains.pos[g] - Vec3::new(25e-6, 25e-6, 25e-6);
        sim.grains.vel[g] = omega.cross(&r);
        sim.grains.omega[g] = omega;
    }
    sim.refresh_forces();
    let start = sim.grains.pos[0] - sim.grains.pos[1];
    for _ in 0..10_000 {
        sim.step();
        let h = history(&sim);
        assert!(h.slide_m.norm() < 1e-6 * 9.7e-9, "slide {}", h.slide_m.norm());
        assert!(h.roll_m.norm() < 1e-6 * 1e-10, "roll {}", h.roll_m.norm());
        assert!(h.twist_rad.abs() < 1e-6 / (16.0 * PI), "twist {}", h.twist_rad);
    }
    // The pair really turned (by Ω t = 0.05 rad).
    let end = sim.grains.pos[0] - sim.grains.pos[1];
    assert!(start.angle(&end) > 0.04);
}
