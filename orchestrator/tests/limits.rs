//! The study validation refuses exactly what the engine refuses (issue 8, gap A): at each
//! limit of `engine::limits` a study passes, just beyond it the study is refused naming the key;
//! and the real `impact` binary refuses at the same values (its pre-cut N_p test is a copy in
//! `impact run`, so that agreement is checked on the binary, not assumed).

use crate::util::*;
use engine::Material;
use engine::limits;
use orchestrator::spec::Spec;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const STUDY: &str = "name = \"l\"\n[target]\nside_m = 20e-6\nfilling = 0.36\n[run]\ndt_s = 5e-11\nsteps = 100\n[grid]\nv_m_s = [25.0, 50.0]\nnp = [5, 10]\n";

/// The study with each `(from, to)` replacement made, validated.
fn study(edits: &[(&str, &str)]) -> Result<Spec, String> {
    let mut text = STUDY.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from}");
        text = text.replace(from, to);
    }
    Spec::from_toml(Path::new("l.toml"), &text).map_err(|e| e.to_string())
}

/// The largest N_p that passes the engine's pre-cut test in a box of side `side_m`.
fn largest_fitting_np(side_m: f64) -> usize {
    let m = Material::silica();
    (1..=100_000).take_while(|&n| limits::check_projectile_fits(&m, n, side_m).is_ok()).last().unwrap()
}

/// `x` a relative 1e-12 below (`-1.0`) or above (`1.0`) itself, in the shortest exact text.
fn nudge(x: f64, sign: f64) -> String {
    format!("{:e}", x * (1.0 + sign * 1e-12))
}

const V: &str = "v_m_s = [25.0, 50.0]";
const DT: &str = "dt_s = 5e-11";
const NP: &str = "np = [5, 10]";

#[test]
fn speed_and_time_step_limits_are_the_engines() {
    let m = Material::silica();
    let v_max = limits::max_speed_m_s(&m);
    assert!(study(&[(V, &format!("v_m_s = [25.0, {}]", nudge(v_max, -1.0)))]).is_ok());
    let err = study(&[(V, &format!("v_m_s = [25.0, {}]", nudge(v_max, 1.0)))]).unwrap_err();
    assert!(err.contains("grid.v_m_s[1]") && err.contains("exceeds 497 m/s"), "{err}");

    // The time step is checked at the fastest speed of the grid, wherever it is listed.
    let dt_max = limits::max_time_step_s(&m, 200.0);
    let grid = "v_m_s = [200.0, 25.0]";
    assert!(study(&[(V, grid), (DT, &format!("dt_s = {}", nudge(dt_max, -1.0)))]).is_ok());
    let err = study(&[(V, grid), (DT, &format!("dt_s = {}", nudge(dt_max, 1.0)))]).unwrap_err();
    assert!(err.contains("run.dt_s") && err.contains("stability limit") && err.contains("at 200 m/s"), "{err}");

    assert!(study(&[("steps = 100", &format!("steps = {}", limits::MAX_STEPS))]).is_ok());
    let err = study(&[("steps = 100", &format!("steps = {}", limits::MAX_STEPS + 1))]).unwrap_err();
    assert!(err.contains("run.steps = 1000000001") && err.contains("exceeds 1000000000 steps"), "{err}");
}

#[test]
fn np_and_target_limits_are_the_engines() {
    // 20 µm: the engine's pre-cut test lets N_p = 517 through, not 518.
    let n = largest_fitting_np(20e-6);
    assert_eq!(n, 517);
    assert!(study(&[(NP, &format!("np = [5, {n}]"))]).is_ok());
    let err = study(&[(NP, &format!("np = [5, {}]", n + 1))]).unwrap_err();
    assert!(err.contains("grid.np[1] = 518") && err.contains("does not fit"), "{err}");
    // In a box wide enough for any N_p, the projectile cutter's cap is the limit.
    let wide = ("side_m = 20e-6", "side_m = 100e-6");
    assert!(study(&[wide, (NP, "np = [5000]")]).is_ok());
    let err = study(&[wide, (NP, "np = [5001]")]).unwrap_err();
    assert!(err.contains("grid.np[0] = 5001: 5001 is outside 1..=5000"), "{err}");

    // Target: side and height of at least 8 grain radii (one grain fits any box), filling ≤ 0.5.
    let r8 = 8.0 * Material::silica().grain_radius_m;
    let one = (NP, "np = [1]");
    assert!(study(&[("side_m = 20e-6", &format!("side_m = {r8:e}\nheight_m = {r8:e}")), one]).is_ok());
    let err = study(&[("side_m = 20e-6", &format!("side_m = {}", nudge(r8, -1.0))), one]).unwrap_err();
    assert!(err.contains("target.side_m") && err.contains("below 8 grain radii"), "{err}");
    let err = study(&[("side_m = 20e-6", &format!("side_m = 20e-6\nheight_m = {}", nudge(r8, -1.0)))]).unwrap_err();
    assert!(err.contains("target.height_m") && err.contains("below 8 grain radii"), "{err}");
    assert!(study(&[("filling = 0.36", "filling = 0.5")]).is_ok());
    let err = study(&[("filling = 0.36", "filling = 0.5000001")]).unwrap_err();
    assert!(err.contains("target.filling = 0.5000001") && err.contains("(0, 0.5]"), "{err}");
}

/// The `impact` binary of this workspace, built (or found up to date) by cargo in the target
/// directory of this test: the orchestrator's tests do not build the engine's binaries.
fn impact_bin() -> PathBuf {
    static BUILT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    BUILT
        .get_or_init(|| {
            let profile_dir = Path::new(sweep_bin()).parent().unwrap().to_path_buf();
            let target_dir = profile_dir.parent().unwrap();
            let manifest = Path::new(env!("CARGO_MANIFEST_DIR")).join("../Cargo.toml");
            let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
            c.args(["build", "-p", "engine", "--bin", "impact", "--manifest-path"]).arg(&manifest).arg("--target-dir").arg(target_dir);
            if profile_dir.ends_with("release") {
                c.arg("--release");
            }
            let out = output(c, Duration::from_secs(1800));
            assert!(out.status.success(), "building impact: {}", String::from_utf8_lossy(&out.stderr));
            profile_dir.join("impact")
        })
        .clone()
}

/// `impact args` in `dir`: (exit status, stderr).
fn impact(dir: &Path, args: &[&str]) -> (Option<i32>, String) {
    let mut c = Command::new(impact_bin());
    c.args(args).current_dir(dir);
    let out = output(c, Duration::from_secs(300));
    (out.status.code(), String::from_utf8_lossy(&out.stderr).to_string())
}

#[test]
fn the_impact_binary_refuses_at_the_same_limits() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let m = Material::silica();
    // Past every parameter check, `impact run` reads its target: a missing one then ends it.
    let passes = |what: &str, args: &[&str]| {
        let mut all = vec!["run", "--target", "missing.dump", "--out", "o"];
        all.extend_from_slice(args);
        let (code, err) = impact(d, &all);
        assert!(code == Some(2) && err.contains("missing.dump") && err.contains("cannot read the target"), "{what}: {code:?} {err}");
    };
    let refused = |what: &str, args: &[&str], expected: &str| {
        let mut all = vec!["run", "--target", "missing.dump", "--out", "o"];
        all.extend_from_slice(args);
        let (code, err) = impact(d, &all);
        assert!(code == Some(2) && err.contains(expected), "{what}: {code:?} {err}");
    };
    let v_max = limits::max_speed_m_s(&m);
    passes("speed at the limit", &["--np", "5", "--v", &nudge(v_max, -1.0), "--steps", "10"]);
    refused("speed beyond it", &["--np", "5", "--v", &nudge(v_max, 1.0), "--steps", "10"], "invalid v");
    let dt_max = limits::max_time_step_s(&m, 200.0);
    passes("time step at the limit", &["--np", "5", "--v", "200", "--dt", &nudge(dt_max, -1.0), "--steps", "10"]);
    refused("time step beyond it", &["--np", "5", "--v", "200", "--dt", &nudge(dt_max, 1.0), "--steps", "10"], "invalid dt");
    let (at, over) = (limits::MAX_STEPS.to_string(), (limits::MAX_STEPS + 1).to_string());
    passes("steps at the limit", &["--np", "5", "--v", "20", "--steps", &at]);
    refused("steps beyond it", &["--np", "5", "--v", "20", "--steps", &over], "invalid steps");
    passes("the largest N_p", &["--np", "5000", "--v", "20", "--steps", "10"]);
    refused("one more", &["--np", "5001", "--v", "20", "--steps", "10"], "invalid np");

    // N_p against the box, on a real 12 µm target: one grain more than the shared pre-cut test
    // allows is refused by that test in `impact run` ("≈" marks its estimate); at the limit
    // itself that test lets it through (the exact test on the cut shape may still refuse it).
    let (code, err) = impact(d, &["target", "--side", "12e-6", "--out", "t.dump"]);
    assert_eq!(code, Some(0), "{err}");
    let n = largest_fitting_np(12e-6);
    let over = (n + 1).to_string();
    let (code, err) = impact(d, &["run", "--target", "t.dump", "--np", &over, "--v", "20", "--steps", "1", "--out", "o1"]);
    assert!(code == Some(2) && err.contains("invalid np") && err.contains("(≈"), "np = {over}: {code:?} {err}");
    let at = n.to_string();
    let (code, err) = impact(d, &["run", "--target", "t.dump", "--np", &at, "--v", "20", "--steps", "1", "--out", "o2"]);
    assert!(code == Some(0) || (code == Some(2) && err.contains("does not fit") && !err.contains("(≈")), "np = {at}: {code:?} {err}");
    // And the orchestrator draws the line at the same N_p for this box.
    let box12 = ("side_m = 20e-6", "side_m = 12e-6");
    assert!(study(&[box12, (NP, &format!("np = [{n}]"))]).is_ok());
    assert!(study(&[box12, (NP, &format!("np = [{over}]"))]).unwrap_err().contains("does not fit"));
}
