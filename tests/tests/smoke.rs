//! End-to-end: `sweep run sweeps/smoke.toml` with the real `impact` engine, killed with SIGKILL
//! part-way and run again, then every read command. Needs `impact version`, `impact target` and
//! `impact run` with checkpoints, exit 75 on SIGTERM and `--resume` (interfaces.md).

use e2e::{bin, json, output, processes_with, wait_until, workspace_root};
use std::process::{Command, Stdio};
use std::time::Duration;

/// Mass of a grain (kg): R = 0.76 µm, ρ = 2000 kg/m³ [P §2.2].
const GRAIN_MASS_KG: f64 = 3.68e-15;

#[test]
fn the_smoke_sweep_runs_with_the_real_engine() {
    let impact = bin("impact");
    let sweep = bin("sweep");
    let spec = workspace_root().join("sweeps").join("smoke.toml");
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("smoke.sqlite");
    let plots = dir.path().join("plots");
    let s = |args: &[&str]| {
        let mut c = Command::new(&sweep);
        c.args(args).arg("--db").arg(&db).current_dir(dir.path());
        c
    };

    // The engine's identity: compat_version is part of every job's hash.
    let mut v = Command::new(&impact);
    v.args(["version", "--json"]);
    let version = json(&output(v, Duration::from_secs(30)));
    assert!(version["compat_version"].as_u64().is_some(), "{version}");

    let run = || {
        let mut run = s(&["run", spec.to_str().unwrap(), "--workers", "2"]);
        run.arg("--impact-bin").arg(&impact).arg("--plots").arg(&plots);
        run
    };

    // Part-way: some jobs finished, others running with a checkpoint; then SIGKILL.
    let mut first = run();
    first.stdout(Stdio::null()).stderr(Stdio::null());
    let mut child = first.spawn().unwrap();
    let runs = dir.path().join("runs");
    let has = |d: &std::path::Path, prefix: &str| {
        std::fs::read_dir(d).map(|rd| rd.flatten().any(|e| e.file_name().to_string_lossy().starts_with(prefix))).unwrap_or(false)
    };
    let part_way = wait_until(Duration::from_secs(600), || {
        let dirs: Vec<_> = std::fs::read_dir(&runs).map(|rd| rd.flatten().map(|e| e.path()).collect()).unwrap_or_default();
        let done = dirs.iter().filter(|d| d.join("result.json").is_file()).count();
        let half = dirs.iter().filter(|d| !d.join("result.json").is_file() && has(d, "checkpoint-")).count();
        done >= 2 && half >= 1
    });
    assert!(part_way, "the sweep never got part-way (a checkpoint-* file in a run directory)");
    child.kill().unwrap();
    child.wait().unwrap();
    let tmp = dir.path().display().to_string();
    assert!(
        wait_until(Duration::from_secs(120), || processes_with(&tmp).is_empty()),
        "engines outlived the killed orchestrator: {:?}",
        processes_with(&tmp)
    );
    let killed = json(&output(s(&["status", "--json"]), Duration::from_secs(60)));
    assert!(killed["done"].as_i64().unwrap() < 9 && killed["stale"].as_i64().unwrap() >= 1, "{killed}");

    let out = output(run(), Duration::from_secs(900));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sweep run failed ({}):\n{stderr}", out.status);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.starts_with("quantity"), "the run ends with the fit table: {stdout}");
    assert!(stdout.contains("plots: "), "and the path of the plots: {stdout}");

    let status = json(&output(s(&["status", "--json"]), Duration::from_secs(60)));
    assert_eq!(status["total"], 9, "{status}");
    assert_eq!(status["done"], 9, "{status}");
    assert_eq!(status["failed"], 0, "{status}");
    let outcomes = &status["attempts_by_outcome"];
    let finished = outcomes["done"].as_i64().unwrap_or(0) + outcomes["adopted"].as_i64().unwrap_or(0);
    assert_eq!(finished, 9, "each job finished exactly once: {status}");
    assert!(outcomes["interrupted"].as_i64().unwrap_or(0) + outcomes["lost"].as_i64().unwrap_or(0) >= 1, "the kill interrupted a run: {status}");

    // Every job's result has the observables of interfaces.md, physically consistent.
    let rows = json(&output(s(&["results", "--format", "json"]), Duration::from_secs(60)));
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 9);
    // The interrupted runs continued from their checkpoints.
    let resumed = rows.iter().filter(|r| r["result"]["run"]["resumed_from_step"].as_u64().is_some_and(|s| s > 0)).count();
    assert!(resumed >= 1, "no result says it was resumed from a checkpoint (run.resumed_from_step)");
    for r in rows {
        let res = &r["result"];
        let np = r["np"].as_f64().unwrap();
        let v = r["v_m_s"].as_f64().unwrap();
        assert_eq!(res["np"].as_f64(), Some(np), "{res}");
        assert_eq!(res["v_m_s"].as_f64(), Some(v), "{res}");
        let e = res["impact_energy_j"].as_f64().unwrap();
        let nominal = 0.5 * np * GRAIN_MASS_KG * v * v;
        assert!((e / nominal - 1.0).abs() < 0.02, "E_tot {e} vs ½·N_p·m·v² {nominal}");
        // V = V_solid(t₀) − V_solid(t_end) and d = z_s − (deepest wall grain) (physics.md §9) may
        // come out slightly negative for a tiny crater; the radius is a width.
        let volume = res["crater"]["volume_m3"].as_f64().unwrap_or_else(|| panic!("crater.volume_m3 in {res}"));
        assert!(volume.is_finite() && volume.abs() < 20e-6f64.powi(3), "crater.volume_m3 = {volume}");
        let depth = res["crater"]["depth_m"].as_f64().unwrap_or_else(|| panic!("crater.depth_m in {res}"));
        assert!(depth.is_finite() && depth.abs() < 20e-6, "crater.depth_m = {depth}");
        let radius = res["crater"]["radius_m"].as_f64().unwrap_or_else(|| panic!("crater.radius_m in {res}"));
        assert!(radius.is_finite() && (0.0..20e-6).contains(&radius), "crater.radius_m = {radius}");
        let y = res["ejecta"]["yield"].as_f64().unwrap();
        assert!(y >= 0.0 && y.fract() == 0.0, "yield {y}");
        assert!(res["ejecta"]["energies_j"].is_array());
        assert_eq!(res["run"]["steps"].as_u64(), Some(80_000), "{res}");
        assert!(res["run"]["engine_version"].is_string());
        // The 20 µm target at filling 0.36: about 1 500 grains.
        let grains = res["target"]["grains"].as_f64().unwrap();
        let expected = 20e-6f64.powi(3) * 0.36 / (4.0 / 3.0 * std::f64::consts::PI * 0.76e-6f64.powi(3));
        assert!((grains / expected - 1.0).abs() < 0.25, "{grains} grains, expected about {expected:.0}");
    }

    // Fits: valid JSON rows, finite, stored; plots written.
    let fits = json(&output(s(&["fit", "--json"]), Duration::from_secs(120)));
    for f in fits.as_array().unwrap() {
        assert!(f["exponent"].as_f64().unwrap().is_finite(), "{f}");
        assert!(f["points"].as_i64().unwrap() >= 3, "{f}");
    }
    for name in ["fig5_volume", "fig6_depth", "fig8_yield_volume", "fig9_yield", "fig10_spectra", "fig_local_exponents", "fig_exponents"] {
        for ext in ["svg", "png"] {
            let p = plots.join(format!("{name}.{ext}"));
            assert!(std::fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false), "{}", p.display());
        }
    }

    // Running the finished sweep again runs nothing (identities are stable with the real engine).
    let attempts = status["attempts"].as_i64().unwrap();
    let mut again = s(&["run", spec.to_str().unwrap(), "--no-fit"]);
    again.arg("--impact-bin").arg(&impact);
    let out = output(again, Duration::from_secs(120));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let status = json(&output(s(&["status", "--json"]), Duration::from_secs(60)));
    assert_eq!(status["attempts"].as_i64(), Some(attempts), "nothing ran again: {status}");

    // `sweep reanalyze` (here of the N_p = 5 runs) re-runs the engine's analysis on the kept
    // dumps: with the engine that ran them it reproduces every stored result exactly, and the
    // stored rows are replaced (the marker `run.reanalysis` and the ingestion count show it).
    let before = rows.clone();
    let mut re = s(&["reanalyze", "--np", "5"]);
    re.arg("--impact-bin").arg(&impact);
    let out = output(re, Duration::from_secs(600));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sweep reanalyze failed ({}):\n{stderr}", out.status);
    let fives = before.iter().filter(|r| r["np"].as_f64() == Some(5.0)).count();
    assert!(fives >= 1 && stderr.contains(&format!("reanalysed {fives} of {fives} runs (0 changed")), "{stderr}");
    let after = json(&output(s(&["results", "--format", "json"]), Duration::from_secs(60)));
    for (b, a) in before.iter().zip(after.as_array().unwrap()) {
        let mut result = a["result"].clone();
        let marker = result["run"].as_object_mut().unwrap().remove("reanalysis");
        assert_eq!(marker.is_some(), b["np"].as_f64() == Some(5.0), "{}", a["result"]["run"]);
        assert_eq!(result, b["result"], "the reanalysed result differs");
        let (ni, na) = (b["observables"]["ingestions"].as_f64().unwrap(), a["observables"]["ingestions"].as_f64().unwrap());
        assert_eq!(na - ni, if marker.is_some() { 1.0 } else { 0.0 });
    }
    // Bad input: a directory of run directories that is not there.
    let mut bad = s(&["reanalyze", "--runs", "/nonexistent/runs"]);
    bad.arg("--impact-bin").arg(&impact);
    let out = output(bad, Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(String::from_utf8_lossy(&out.stderr).trim().lines().count(), 1);
}
