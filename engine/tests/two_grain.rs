//! Two-grain head-on collisions against the model predictions of physics.md §7 and the LAMMPS
//! cross-checked reference in shared/reference/.

use engine::material::{AdhesionPreset, Material};
use engine::scenes::collide::Collision;

/// Reads a reference CSV (copied from shared/reference into tests/data/reference).
fn reference(name: &str) -> Vec<Vec<f64>> {
    let path = format!("{}/tests/data/reference/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines().skip(1).map(|l| l.split(',').map(|x| x.parse().unwrap()).collect()).collect()
}

fn cor(v: f64, preset: AdhesionPreset, dt_s: f64, phase: f64) -> engine::scenes::collide::CollisionOutcome {
    let mut c = Collision::new(v);
    c.material = Material::silica().with_adhesion(preset);
    c.dt_s = dt_s;
    c.contact_phase = phase;
    c.run().unwrap()
}

/// The same collision integrated by plain velocity Verlet (no adhesion crossing correction),
/// i.e. the numerics of LAMMPS and of the 50 ps reference column.
fn plain_verlet(v: f64, phase: f64) -> engine::scenes::collide::CollisionOutcome {
    let mut c = Collision::new(v);
    c.contact_phase = phase;
    c.options.adhesion_crossing_correction = false;
    c.run().unwrap()
}

/// Largest |COR − 1| over eight contact phases for `material`, asserting that nothing sticks.
fn worst_elastic_error(material: Material, v: f64, dt: f64, crossing_correction: bool) -> f64 {
    (0..8)
        .map(|k| {
            let mut c = Collision::new(v);
            c.material = material;
            c.dt_s = dt;
            c.contact_phase = k as f64 / 8.0;
            c.options.adhesion_crossing_correction = crossing_correction;
            let o = c.run().unwrap();
            assert!(!o.stuck, "stuck at v = {v}, dt = {dt}");
            (o.cor - 1.0).abs()
        })
        .fold(0.0, f64::max)
}

/// Plain velocity Verlet at 50 ps, Eq. 2 adhesion, reproduces the LAMMPS-checked 50 ps
/// reference column within ±0.005 (contact at the start of a step) for every v of the table,
/// sticking below 0.4 m/s.
#[test]
fn plain_verlet_cor_at_50ps_matches_lammps_reference() {
    for row in reference("two_grain_cor_eq2.csv") {
        let (v, expected) = (row[0], row[1]);
        let out = plain_verlet(v, 0.0);
        if expected == 0.0 {
            assert!(out.stuck, "v = {v}: expected to stick, got COR {}", out.cor);
        } else {
            assert!(!out.stuck && (out.cor - expected).abs() <= 0.005, "v = {v}: COR {} vs {expected}", out.cor);
        }
    }
}

/// The default integrator (with the adhesion crossing correction, see
/// `ContactLaw::crossing_impulse`) at 50 ps is within ±0.005 of the converged 0.5 ps reference
/// column at every contact phase (worst: 0.0037 at 100 m/s, the damped Hertz onset): the
/// correction removes the first-order adhesion step error.
#[test]
fn eq2_cor_at_50ps_matches_converged_reference_at_every_phase() {
    for row in reference("two_grain_cor_eq2.csv") {
        let (v, converged) = (row[0], row[2]);
        for k in 0..8 {
            let out = cor(v, AdhesionPreset::Eq2, 5e-11, k as f64 / 8.0);
            if converged == 0.0 {
                assert!(out.stuck, "v = {v}: expected to stick, got COR {}", out.cor);
            } else {
                assert!((out.cor - converged).abs() <= 0.005, "v = {v}, phase {k}/8: COR {} vs {converged}", out.cor);
            }
        }
    }
}

/// Plain Verlet at 50 ps: the COR depends on where in a step the contact begins; over eight
/// phases it stays in the reference band (16 phases of the LAMMPS cross-check) widened by 0.003.
#[test]
fn plain_verlet_cor_at_50ps_stays_in_the_phase_band() {
    for row in reference("two_grain_cor_eq2_50ps_band.csv") {
        let (v, lo, hi) = (row[0], row[1], row[2]);
        if hi == 0.0 {
            continue;
        }
        for k in 0..8 {
            let c = plain_verlet(v, k as f64 / 8.0).cor;
            assert!(c >= lo - 0.003 && c <= hi + 0.003, "v = {v}, phase {k}/8: COR {c} outside [{lo}, {hi}]");
        }
    }
}

/// Converged values (Δt = 1 ps) against the model-prediction table of physics.md §7, both
/// presets, ±0.005.
#[test]
fn cor_at_1ps_matches_physics_table_for_both_presets() {
    let v = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0];
    let eq2 = [0.331, 0.549, 0.587, 0.569, 0.536, 0.495, 0.434, 0.384, 0.333];
    let dmt = [0.577, 0.622, 0.616, 0.580, 0.541, 0.498, 0.435, 0.385, 0.334];
    for (k, &v) in v.iter().enumerate() {
        let a = cor(v, AdhesionPreset::Eq2, 1e-12, 0.0).cor;
        let b = cor(v, AdhesionPreset::DmtReduced, 1e-12, 0.0).cor;
        assert!((a - eq2[k]).abs() <= 0.005, "eq2 v = {v}: {a} vs {}", eq2[k]);
        assert!((b - dmt[k]).abs() <= 0.005, "dmt-reduced v = {v}: {b} vs {}", dmt[k]);
    }
}

/// At 50 ps for the DMT-reduced preset (no 50 ps reference exists): within ±0.005 of the
/// physics.md table, which is the converged value; the 50 ps step error is below that.
#[test]
fn dmt_reduced_cor_at_50ps_matches_physics_table() {
    let v = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0];
    let dmt = [0.577, 0.622, 0.616, 0.580, 0.541, 0.498, 0.435, 0.385, 0.334];
    for (k, &v) in v.iter().enumerate() {
        let c = cor(v, AdhesionPreset::DmtReduced, 5e-11, 0.0).cor;
        assert!((c - dmt[k]).abs() <= 0.005, "v = {v}: {c} vs {}", dmt[k]);
    }
}

/// Sticking velocity at 50 ps within ±2 % of the converged references: 0.4135 m/s (Eq. 2,
/// 0.5 ps, LAMMPS-checked) and 0.212 m/s (DMT-reduced, physics.md §7); plain Verlet within
/// ±2 % of its own 50 ps value, 0.4167 m/s.
#[test]
fn sticking_velocity_for_both_presets() {
    for (preset, expected) in [(AdhesionPreset::Eq2, 0.4135), (AdhesionPreset::DmtReduced, 0.212)] {
        let mut c = Collision::new(1.0);
        c.material = Material::silica().with_adhesion(preset);
        c.contact_phase = 0.0;
        let v = c.sticking_velocity(0.05, 1.0, 1e-3).unwrap();
        assert!((v / expected - 1.0).abs() <= 0.02, "{preset:?}: v_stick {v} vs {expected}");
    }
    let mut c = Collision::new(1.0);
    c.contact_phase = 0.0;
    c.options.adhesion_crossing_correction = false;
    let v = c.sticking_velocity(0.05, 1.0, 1e-3).unwrap();
    assert!((v / 0.4167 - 1.0).abs() <= 0.02, "plain Verlet: v_stick {v} vs 0.4167");
}

/// Without damping (A = 0) a collision is elastic. With plain Verlet the COR is 1 only in the
/// limit Δt → 0: the adhesive force steps from −f_adh to 0 at δ = 0, and Verlet makes an
/// O(f_adh v Δt) energy error at each crossing (physics.md §7): |1 − COR| reaches 3e-3 at 1 m/s
/// and 50 ps. The issue asked for 1 to 1e-6, which no fixed-step scheme reaches across a force
/// step at 50 ps. The default integrator corrects the misplaced adhesive impulse, which makes
/// the error second order. Measured worst case over 8 phases (|1 − COR|):
///
/// | Δt | 0.05 m/s | 0.1 | 0.5 | 1 | 10 | 200 |
/// |---|---|---|---|---|---|---|
/// | 50 ps | 5.2e-3 | 1.1e-3 | 4.9e-5 | 7.7e-6 | 1.0e-5 | 9.8e-5 |
/// | 12.5 ps | 5.0e-4 | 6.9e-5 | 2.9e-6 | 1.4e-6 | 3.7e-7 | 5.2e-6 |
/// | 3.125 ps | 2.8e-5 | 6.2e-6 | 2.0e-7 | 7.1e-8 | 3.3e-8 | 1.5e-7 |
///
/// Tested: nothing sticks, even far below the well-depth speed (0.27 m/s); from 0.5 m/s up the
/// error is below 2e-4 at 50 ps and 1e-6 at 3.125 ps; up to 0.5 m/s, where the adhesion step
/// dominates, it falls at least 8× per 4× smaller step (order ≥ 1.5).
#[test]
fn undamped_collisions_are_elastic_with_the_crossing_correction() {
    let mut m = Material::silica();
    m.dissipation_a_s = 0.0;
    let worst = |v: f64, dt: f64| worst_elastic_error(m, v, dt, true);
    for v in [0.05, 0.1, 0.5, 1.0, 10.0, 200.0] {
        let (e50, e12) = (worst(v, 5e-11), worst(v, 1.25e-11));
        // Where the adhesion step dominates (slow collisions), the order is ≥ 1.5.
        if v <= 0.5 {
            assert!(e50 >= 8.0 * e12, "v = {v}: {e50} → {e12} is below order 1.5");
        }
        if v >= 0.5 {
            assert!(e50 <= 2e-4, "v = {v}: |COR−1| = {e50} at 50 ps");
            let e3 = worst(v, 3.125e-12);
            assert!(e3 <= 1e-6, "v = {v}: |COR−1| = {e3} at 3.125 ps");
        }
    }
}

/// Plain Verlet (correction off): |COR − 1| ≤ 2 f_adh Δt / (m_eff v) (the two-crossing bound) at
/// every phase, and first-order convergence of the worst case over phases.
#[test]
fn plain_verlet_undamped_collisions_converge_to_elastic_at_first_order() {
    let mut m = Material::silica();
    m.dissipation_a_s = 0.0;
    let m_eff = 0.5 * m.grain_mass_kg();
    let worst = |v: f64, dt: f64| -> f64 {
        let e = worst_elastic_error(m, v, dt, false);
        let bound = 2.0 * m.adhesion_force_n() * dt / (m_eff * v);
        assert!(e <= bound, "v = {v}, dt = {dt}: |COR−1| = {e} > {bound}");
        e
    };
    for v in [0.05, 1.0, 100.0] {
        let _ = worst(v, 5e-11);
    }
    // Order of convergence of the worst case at 1 m/s over Δt = 50, 12.5, 3.125 ps.
    let e: Vec<f64> = [5e-11, 1.25e-11, 3.125e-12].iter().map(|&dt| worst(1.0, dt)).collect();
    let order = ((e[0] / e[2]).ln() / 16f64.ln()).abs();
    assert!((0.6..=1.6).contains(&order), "observed order {order} from {e:?}");
}

/// With neither damping nor adhesion the force is continuous (pure Hertz), and velocity Verlet
/// returns the energy up to a step error that vanishes faster than Δt²: measured worst case over
/// contact phases 1e-4 at 50 ps and 200 m/s (the δ^{3/2} onset is not smooth, so the error is
/// not the (ωΔt)² of a smooth force). Tested: the error falls at least 12× per 4× smaller step
/// (second order or better), and COR = 1 to 1e-6 at Δt = 3.125 ps.
#[test]
fn pure_hertz_is_elastic_with_second_order_convergence() {
    let mut m = Material::silica();
    m.dissipation_a_s = 0.0;
    m.surface_energy_j_m2 = 0.0;
    let worst = |v: f64, dt: f64| worst_elastic_error(m, v, dt, true);
    for v in [0.5, 5.0, 50.0, 200.0] {
        let (coarse, fine) = (worst(v, 5e-11), worst(v, 1.25e-11));
        assert!(coarse <= 2e-4, "v = {v}: |COR−1| = {coarse} at 50 ps");
        assert!(coarse >= 12.0 * fine, "v = {v}: {coarse} → {fine} is below second order");
        let finest = worst(v, 3.125e-12);
        assert!(finest <= 1e-6, "v = {v}: |COR−1| = {finest} at 3.125 ps");
    }
}

/// Contact durations against physics.md §4 (full model: 3.70 ns at 5 m/s, 1.93 ns at 200 m/s),
/// within two time steps.
#[test]
fn contact_time_matches_physics_table() {
    for (v, t) in [(5.0, 3.70e-9), (200.0, 1.93e-9)] {
        let o = cor(v, AdhesionPreset::Eq2, 5e-11, 0.0);
        assert!((o.contact_time_s - t).abs() <= 2.0 * 5e-11, "v = {v}: {} vs {t}", o.contact_time_s);
    }
}

