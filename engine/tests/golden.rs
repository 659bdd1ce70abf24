//! Golden regression: forces and torques of a fixed small configuration at step 0 and after 200
//! steps of the full model, against `tests/data/golden_forces.json` (committed). Optimisations
//! must not change the physics: they may change round-off only (tolerance 1e-9 of the largest
//! load). Regenerate deliberately, after a physics change, with `GOLDEN_REGENERATE=1`.

use crate::common::{aggregate, simulation};
use engine::contact::{ContactOptions, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Serialize, Deserialize, PartialEq, Debug)]
struct Golden {
    description: String,
    step0_force_n: Vec<[f64; 3]>,
    step0_torque_n_m: Vec<[f64; 3]>,
    step200_force_n: Vec<[f64; 3]>,
    step200_torque_n_m: Vec<[f64; 3]>,
}

fn arr(v: &[Vec3]) -> Vec<[f64; 3]> {
    v.iter().map(|x| [x.x, x.y, x.z]).collect()
}

fn compare(name: &str, got: &[[f64; 3]], want: &[[f64; 3]]) {
    assert_eq!(got.len(), want.len(), "{name}: length");
    let scale = want.iter().map(|w| (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt()).fold(0.0, f64::max);
    assert!(scale > 0.0, "{name}: all zero");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        for c in 0..3 {
            assert!((g[c] - w[c]).abs() <= 1e-9 * scale, "{name}[{k}][{c}]: {} vs {}", g[c], w[c]);
        }
    }
}

#[test]
fn forces_and_torques_match_golden_file() {
    let mut sim = simulation(aggregate(40, 21, 5.0, 1e6), ContactOptions::default(), 5e-11);
    let (f0, t0) = (arr(&sim.grains.force), arr(&sim.grains.torque));
    sim.run(200);
    let golden = Golden {
        description: "aggregate(n=40, seed=21, v_rms=5 m/s, w_rms=1e6 rad/s), silica, eq2, default contact options, dt=50 ps"
            .into(),
        step0_force_n: f0,
        step0_torque_n_m: t0,
        step200_force_n: arr(&sim.grains.force),
        step200_torque_n_m: arr(&sim.grains.torque),
    };
    let path = format!("{}/tests/data/golden_forces.json", env!("CARGO_MANIFEST_DIR"));
    if std::env::var_os("GOLDEN_REGENERATE").is_some() {
        std::fs::write(&path, serde_json::to_string_pretty(&golden).unwrap()).unwrap();
    }
    let want: Golden = serde_json::from_str(&std::fs::read_to_string(&path).expect("golden file missing")).unwrap();
    compare("step0 force", &golden.step0_force_n, &want.step0_force_n);
    // Fresh contacts have relaxed springs, so the initial torques vanish exactly.
    assert!(golden.step0_torque_n_m.iter().flatten().all(|&t| t == 0.0));
    assert_eq!(golden.step0_torque_n_m, want.step0_torque_n_m);
    compare("step200 force", &golden.step200_force_n, &want.step200_force_n);
    compare("step200 torque", &golden.step200_torque_n_m, &want.step200_torque_n_m);
}
