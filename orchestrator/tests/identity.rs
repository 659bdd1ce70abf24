//! Job identity: stable across runs and machines (a pinned golden value) and sensitive to every
//! parameter that can change a result; blind to those that cannot.

use orchestrator::identity::{JobParams, TargetParams, parse_job_json};
use orchestrator::spec::Spec;
use proptest::prelude::*;
use std::path::Path;

fn base() -> JobParams {
    JobParams {
        target: TargetParams { side_m: 70.7e-6, height_m: 70.7e-6, filling: 0.36, seed: 1, extra_args: vec![] },
        np: 50,
        v_m_s: 150.0,
        shift_x_m: 0.0,
        shift_y_m: 0.0,
        seed: 1,
        steps: 400_000,
        dt_s: 5e-11,
        extra_args: vec![],
    }
}

#[test]
fn identity_is_pinned() {
    // The canonical form is part of the database's meaning: changing it orphans every stored job.
    let p = base();
    assert_eq!(
        p.canonical_json(1),
        r#"{"kind":"impact-run","compat_version":1,"params":{"target":{"side_m":0.0000707,"height_m":0.0000707,"filling":0.36,"seed":1,"extra_args":[]},"np":50,"v_m_s":150.0,"shift_x_m":0.0,"shift_y_m":0.0,"seed":1,"steps":400000,"dt_s":5e-11,"extra_args":[]}}"#
    );
    assert_eq!(p.hash(1), GOLDEN);
    assert_eq!(p.hash(1).len(), 64);
    let (compat, back) = parse_job_json(&p.canonical_json(1)).unwrap();
    assert_eq!((compat, back), (1, p));
}

/// sha256 of the canonical JSON above.
const GOLDEN: &str = "fbea4c3bf3ae84a0020772ddc53a95e6ba4794c665c978e90d98161a61ad51ae";

#[test]
fn negative_zero_is_zero() {
    let mut p = base();
    p.shift_x_m = -0.0;
    assert_eq!(p.hash(1), base().hash(1));
}

#[test]
fn settings_that_cannot_change_results_are_not_in_the_identity() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../sweeps/smoke.toml")).unwrap();
    let a = Spec::from_toml(Path::new("a.toml"), &text).unwrap();
    let b = Spec::from_toml(
        Path::new("b.toml"),
        &text
            .replace("name = \"smoke\"", "name = \"other\"")
            .replace("checkpoint_every = 1000", "checkpoint_every = 7")
            .replace("threads_per_job = 1", "threads_per_job = 2")
            .replace("max_attempts = 2", "max_attempts = 5"),
    )
    .unwrap();
    let hashes = |s: &Spec| -> Vec<String> { s.impacts().iter().map(|i| JobParams::from_impact(s, i).hash(1)).collect() };
    assert_eq!(hashes(&a), hashes(&b));
    // … and every impact of a grid is a distinct job.
    let mut h = hashes(&a);
    h.sort();
    h.dedup();
    assert_eq!(h.len(), a.impacts().len());
}

fn arb_params() -> impl Strategy<Value = JobParams> {
    (
        (1e-6f64..1e-4, 1e-6f64..1e-4, 0.05f64..0.7, 0u64..1000),
        (1u32..1000, 0.1f64..500.0, -5e-6f64..5e-6, -5e-6f64..5e-6, 0u64..1000),
        (1u64..1_000_000, 1e-12f64..1e-9, proptest::collection::vec("[a-z-]{1,8}", 0..3)),
    )
        .prop_map(|((side, height, filling, tseed), (np, v, sx, sy, seed), (steps, dt, extra))| JobParams {
            target: TargetParams { side_m: side, height_m: height, filling, seed: tseed, extra_args: vec![] },
            np,
            v_m_s: v,
            shift_x_m: sx,
            shift_y_m: sy,
            seed,
            steps,
            dt_s: dt,
            extra_args: extra,
        })
}

/// Every way of changing one parameter.
fn mutations(p: &JobParams) -> Vec<(&'static str, JobParams)> {
    let m = |f: &dyn Fn(&mut JobParams)| {
        let mut q = p.clone();
        f(&mut q);
        q
    };
    let bump = |x: f64| if x == 0.0 { 1e-9 } else { x * (1.0 + 1e-12) };
    vec![
        ("target.side_m", m(&|q| q.target.side_m = bump(q.target.side_m))),
        ("target.height_m", m(&|q| q.target.height_m = bump(q.target.height_m))),
        ("target.filling", m(&|q| q.target.filling = bump(q.target.filling))),
        ("target.seed", m(&|q| q.target.seed += 1)),
        ("target.extra_args", m(&|q| q.target.extra_args.push("--x".into()))),
        ("np", m(&|q| q.np += 1)),
        ("v_m_s", m(&|q| q.v_m_s = bump(q.v_m_s))),
        ("shift_x_m", m(&|q| q.shift_x_m = bump(q.shift_x_m))),
        ("shift_y_m", m(&|q| q.shift_y_m = bump(q.shift_y_m))),
        ("seed", m(&|q| q.seed += 1)),
        ("steps", m(&|q| q.steps += 1)),
        ("dt_s", m(&|q| q.dt_s = bump(q.dt_s))),
        ("extra_args", m(&|q| q.extra_args.push("--fast".into()))),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn identity_is_a_function_of_the_parameters(p in arb_params(), compat in 0u32..10) {
        prop_assert_eq!(p.hash(compat), p.clone().hash(compat));
        let (c, back) = parse_job_json(&p.canonical_json(compat)).unwrap();
        prop_assert_eq!(c, compat);
        prop_assert_eq!(back.hash(compat), p.hash(compat));
    }

    #[test]
    fn every_parameter_changes_the_identity(p in arb_params(), compat in 0u32..10) {
        let h = p.hash(compat);
        prop_assert_ne!(&h, &p.hash(compat + 1), "compat_version");
        for (what, q) in mutations(&p) {
            prop_assert_ne!(&h, &q.hash(compat), "{} did not change the identity", what);
        }
    }
}
