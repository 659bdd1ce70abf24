//! The `sweep` binary driving the fake engine (`fake-impact`): bad input, the outputs, retries,
//! crashes, SIGKILL and SIGTERM part-way with resume, and reuse of done jobs.

use crate::util::*;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

fn listing(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

fn small_grid(name: &str, steps: u64, every: u64) -> String {
    spec_text(name, &[25.0, 50.0, 100.0], &[5, 10, 20], steps, every, "")
}

#[test]
fn bad_input_exits_2_with_one_line_and_leaves_nothing_behind() {
    let good = small_grid("bad", 100, 10);
    let sub = |from: &str, to: &str| {
        assert!(good.contains(from), "{from}");
        good.replace(from, to)
    };
    // (case, spec text or None for no file, extra arguments, expected text)
    let cases: Vec<(&str, Option<String>, Vec<&str>, &str)> = vec![
        ("unknown key", Some(format!("{good}colour = 1\n")), vec![], "unknown field `colour`"),
        ("speed ≤ 0", Some(sub("v_m_s = [25.0", "v_m_s = [0.0")), vec![], "grid.v_m_s[0] = 0: must be a finite number > 0 (m/s)"),
        ("N_p < 1", Some(sub("np = [5,", "np = [0,")), vec![], "grid.np[0] = 0: a projectile has at least 1 grain"),
        ("negative duration", Some(sub("steps = 100", "duration_s = -1e-6")), vec![], "run.duration_s = -0.000001"),
        ("NaN", Some(sub("dt_s = 5e-11", "dt_s = nan")), vec![], "run.dt_s = NaN"),
        ("no such file", None, vec![], "cannot read the study file"),
        ("zero workers", Some(good.clone()), vec!["--workers", "0"], "--workers 0: must be ≥ 1"),
        ("zero threads", Some(good.clone()), vec!["--threads-per-job", "0"], "--threads-per-job 0"),
        ("slurm option without slurm", Some(good.clone()), vec!["--partition", "debug"], "--partition: a SLURM option, only with --backend slurm"),
        ("unknown backend", Some(good.clone()), vec!["--backend", "pbs"], "invalid value 'pbs'"),
        ("unknown option", Some(good.clone()), vec!["--frobnicate"], "unexpected argument '--frobnicate'"),
        ("no engine", Some(good.clone()), vec!["--impact-bin", "/nonexistent/impact"], "impact binary not found at /nonexistent/impact"),
        ("engine without version", Some(good.clone()), vec!["--impact-bin", "/bin/false"], "/bin/false version --json"),
    ];
    for (what, text, extra, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        if let Some(t) = &text {
            std::fs::write(dir.path().join("study.toml"), t).unwrap();
        }
        let mut args = vec!["run", "study.toml"];
        args.extend(extra);
        let mut c = Command::new(sweep_bin());
        c.args(&args).current_dir(dir.path()).env("SWEEP_IMPACT_BIN", fake_bin());
        let out = output(c, Duration::from_secs(30));
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: exit status; stderr {err}");
        assert_eq!(err.lines().count(), 1, "{what}: one line, got {err:?}");
        assert!(err.contains(expected), "{what}: expected {expected:?} in {err:?}");
        let left: BTreeSet<String> = listing(dir.path());
        let expect: BTreeSet<String> = text.iter().map(|_| "study.toml".to_string()).collect();
        assert_eq!(left, expect, "{what}: files left behind");
    }

    // A --db that is not a database: refused, left as it was, and no results directory made.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("study.toml"), &good).unwrap();
    std::fs::write(dir.path().join("notes.sqlite"), "not a database, only some text in a file").unwrap();
    let mut c = Command::new(sweep_bin());
    c.args(["run", "study.toml", "--db", "notes.sqlite"]).current_dir(dir.path()).env("SWEEP_IMPACT_BIN", fake_bin());
    let out = output(c, Duration::from_secs(30));
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_eq!(stderr(&out).lines().count(), 1);
    assert_eq!(listing(dir.path()), BTreeSet::from(["study.toml".to_string(), "notes.sqlite".to_string()]));
    assert_eq!(std::fs::read_to_string(dir.path().join("notes.sqlite")).unwrap(), "not a database, only some text in a file");

    // The read commands on a missing database: exit 2, nothing created.
    for sub in ["status", "fit", "results"] {
        let mut c = Command::new(sweep_bin());
        c.args([sub, "--db", "missing.sqlite"]).current_dir(dir.path());
        let out = output(c, Duration::from_secs(30));
        assert_eq!(out.status.code(), Some(2), "{sub}");
        assert!(stderr(&out).contains("no sweep database at missing.sqlite"), "{sub}: {}", stderr(&out));
    }
    let mut c = Command::new(sweep_bin());
    c.args(["plot", "--db", "missing.sqlite", "--out", "figs"]).current_dir(dir.path());
    assert_eq!(output(c, Duration::from_secs(30)).status.code(), Some(2));
    assert!(!dir.path().join("missing.sqlite").exists() && !dir.path().join("figs").exists());
}

#[test]
fn a_sweep_with_the_fake_engine_gives_every_output() {
    let text = spec_text(
        "full",
        &[25.0, 50.0, 100.0],
        &[5, 10, 20],
        200,
        50,
        "[[cells]]\nnp = [10]\nv_m_s = [50.0]\nimpacts = 3\nspectrum = true\n\
         [[snapshots]]\nnp = 10\nv_m_s = 50.0\nimpact = 1\ntimes_s = [2.5e-9, 5e-9]\n",
    );
    let study = Study::new(&text);
    let db = study.db.display().to_string();
    let plots = study.dir.path().join("figs");
    let out = output(
        study.sweep(&["run", &study.spec.display().to_string(), "--db", &db, "--workers", "2", "--plots", &plots.display().to_string()]),
        Duration::from_secs(90),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.starts_with("quantity"), "ends with the table: {stdout}");
    assert!(stdout.contains("ejecta energy spectra"));
    assert!(stdout.trim_end().ends_with("(14 files)"), "and the path of the plots: {stdout}");

    let s = study.status();
    for (k, v) in [("total", 13), ("done", 13), ("running", 0), ("pending", 0), ("failed", 0), ("attempts", 13)] {
        assert_eq!(s[k], v, "status {k}: {s}");
    }
    let ledger = study.ledger();
    assert_eq!(ledger.events("target").len(), 1, "the target is built once");
    assert_eq!(ledger.events("done").len(), 13);

    // results: one row per job with every observable.
    let csv = output(study.sweep(&["results", "--db", &db]), Duration::from_secs(30));
    let csv = String::from_utf8(csv.stdout).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 14);
    let head: Vec<&str> = lines[0].split(',').collect();
    for col in ["job", "np", "v_m_s", "shift_x_m", "impact_energy_j", "volume_m3", "depth_m", "radius_m", "aspect_ratio", "yield", "spectrum_u_j", "mean_origin_depth_m", "energy_fraction"] {
        assert!(head.contains(&col), "column {col} in {head:?}");
    }
    let vol = head.iter().position(|c| *c == "volume_m3").unwrap();
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert_eq!(f.len(), head.len(), "{l}");
        assert!(f[vol].parse::<f64>().unwrap() > 0.0);
    }
    let json = output(study.sweep(&["results", "--db", &db, "--format", "json"]), Duration::from_secs(30));
    let rows: Vec<Value> = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(rows.len(), 13);
    // The two snapshot runs: impact 1 of the cell (its seed and impact point) to 50 and 100 steps.
    let snaps: Vec<&Value> = rows.iter().filter(|r| r["snapshot"] == true).collect();
    assert_eq!(snaps.iter().map(|r| r["steps"].as_i64().unwrap()).collect::<Vec<_>>(), [50, 100]);
    let replayed = rows.iter().find(|r| r["snapshot"] == false && r["np"] == 10 && r["impact_index"] == 1).unwrap();
    for r in &snaps {
        for k in ["np", "v_m_s", "seed", "shift_m", "impact_index"] {
            assert_eq!(r[k], replayed[k], "{k}");
        }
    }
    // The frames of the values: the fake engine measures in the bed's frame with the lab's
    // beside it, and no crater of its reaches the slab's lower face.
    for (col, want) in [("box_limited", "false"), ("ejecta_frame", "lab")] {
        let k = head.iter().position(|c| *c == col).expect(col);
        assert!(lines[1..].iter().all(|l| l.split(',').nth(k) == Some(want)), "{col}: {want} in every row");
    }
    assert!(rows.iter().all(|r| r["box_limited"] == false && r["ejecta_frame"] == "lab"));
    let snap_col = head.iter().position(|c| *c == "snapshot").expect("snapshot column");
    assert_eq!(lines[1..].iter().filter(|l| l.split(',').nth(snap_col) == Some("true")).count(), 2);
    assert!(rows.iter().all(|r| r["state"] == "done" && r["observables"]["depth_m"].as_f64().unwrap() > 0.0));
    assert!(rows.iter().all(|r| r["result"]["ejecta"]["energies_j"].is_array()));

    // fit: the interfaces.md keys, stored in the database, deterministic, near the fake's laws.
    let fit = |s: &Study| {
        let out = output(s.sweep(&["fit", "--db", &db, "--json"]), Duration::from_secs(60));
        assert!(out.status.success(), "{}", stderr(&out));
        String::from_utf8(out.stdout).unwrap()
    };
    let first = fit(&study);
    assert_eq!(first, fit(&study), "fit output is deterministic");
    let fits: Vec<Value> = serde_json::from_str(&first).unwrap();
    for f in &fits {
        for key in ["quantity", "against", "regime", "exponent", "exponent_ci95", "prefactor", "points"] {
            assert!(f.get(key).is_some(), "{key} in {f}");
        }
    }
    let get = |q: &str, a: &str, r: &str| {
        fits.iter().find(|f| f["quantity"] == q && f["against"] == a && f["regime"] == r).unwrap_or_else(|| panic!("{q} {a} {r}"))
    };
    assert_eq!(get("volume", "energy", "all")["points"], 11, "the snapshot runs are not impacts of the grid");
    let alpha = get("volume", "v", "joint np<100")["exponent"].as_f64().unwrap();
    let beta = get("volume", "np", "joint np<100")["exponent"].as_f64().unwrap();
    let eps = get("yield", "v", "joint")["exponent"].as_f64().unwrap();
    assert!((alpha - 1.0).abs() < 0.1 && (beta - 2.0 / 3.0).abs() < 0.1 && (eps - 1.0).abs() < 0.1, "{alpha} {beta} {eps}");
    for q in ["volume", "depth", "radius", "aspect_ratio", "yield"] {
        for a in ["energy", "v", "np"] {
            get(q, a, "all");
        }
    }
    let stored = study.query_i64("SELECT 'fits', COUNT(*) FROM fits");
    assert_eq!(stored[0].1 as usize, fits.len());
    let spectra = study.query_i64("SELECT 'spectra', COUNT(*) FROM spectrum_fits");
    assert_eq!(spectra[0].1, 1, "one spectrum cell");

    // plot: SVG and PNG of Figs. 5, 6, 8, 9, 10, the local exponents and the exponents beside the paper's.
    let figs = study.dir.path().join("figs2");
    let out = output(study.sweep(&["plot", "--db", &db, "--out", &figs.display().to_string()]), Duration::from_secs(60));
    assert!(out.status.success(), "{}", stderr(&out));
    for name in ["fig5_volume", "fig6_depth", "fig8_yield_volume", "fig9_yield", "fig10_spectra", "fig_local_exponents", "fig_exponents"] {
        let png = std::fs::read(figs.join(format!("{name}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{name}.png");
        assert!(png.len() > 10_000, "{name}.png has content");
        let svg = std::fs::read_to_string(figs.join(format!("{name}.svg"))).unwrap();
        assert!(svg.contains("<svg") && svg.contains("<text"), "{name}.svg");
    }
    assert!(std::fs::read_to_string(figs.join("fig5_volume.svg")).unwrap().contains("V vs v"));
    assert_eq!(listing(&figs).len(), 14, "no temporary files left");
}

#[test]
fn failures_are_retried_within_the_budget() {
    let mut study = Study::new(&small_grid("retry", 100, 20));
    study.set("FAKE_IMPACT_FAIL_ONCE_NP", "5");
    let out = study.run(&["--workers", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    let s = study.status();
    assert_eq!((s["done"].as_i64(), s["failed"].as_i64()), (Some(9), Some(0)));
    // The three N_p = 5 jobs needed two attempts (one retryable failure), the others one.
    assert_eq!(s["attempts"], 12);
    assert_eq!(s["attempts_by_outcome"]["retryable"], 3);
    assert_eq!(s["failures"], 3);
    let np5: Vec<(String, i64)> = study.query_i64("SELECT j.hash, COUNT(*) FROM jobs j JOIN attempts a ON a.job_hash = j.hash WHERE j.np = 5 GROUP BY j.hash");
    assert_eq!(np5.len(), 3);
    assert!(np5.iter().all(|(_, n)| *n == 2));

    // Budget exhausted (exit 1 every time) and bad input (exit 2, never retried).
    let mut study = Study::new(&small_grid("budget", 100, 20).replace("max_attempts = 3", "max_attempts = 2"));
    study.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "5").set("FAKE_IMPACT_BAD_NP", "10");
    let out = study.run(&["--workers", "2"]);
    assert_eq!(out.status.code(), Some(1), "failed jobs give exit 1: {}", stderr(&out));
    let s = study.status();
    assert_eq!((s["done"].as_i64(), s["failed"].as_i64()), (Some(3), Some(6)));
    let per_np = study.query_i64("SELECT CAST(j.np AS TEXT), COUNT(*) FROM jobs j JOIN attempts a ON a.job_hash = j.hash GROUP BY j.np ORDER BY j.np");
    assert_eq!(per_np, vec![("5".into(), 6), ("10".into(), 3), ("20".into(), 3)], "2 attempts × 3 jobs, then 1 each");
    let fatal = study.query_i64("SELECT CAST(j.np AS TEXT), COUNT(*) FROM jobs j JOIN attempts a ON a.job_hash = j.hash WHERE a.outcome = 'fatal' GROUP BY j.np ORDER BY j.np");
    assert_eq!(fatal, vec![("5".into(), 3), ("10".into(), 3)]);
    assert!(s["failed_jobs"].as_array().unwrap().iter().any(|f| f["error"].as_str().unwrap().contains("gave up after 2 failed attempts")));
    assert!(s["failed_jobs"].as_array().unwrap().iter().any(|f| f["error"].as_str().unwrap().contains("engine rejected its input")));
    // Running again does not retry failed jobs; --retry-failed does (here the engine is fixed).
    let again = study.run(&[]);
    assert_eq!(again.status.code(), Some(1));
    assert_eq!(study.status()["attempts"], 12);
    study.unset("FAKE_IMPACT_FAIL_ALWAYS_NP").unset("FAKE_IMPACT_BAD_NP");
    let fixed = study.run(&["--retry-failed"]);
    assert!(fixed.status.success(), "{}", stderr(&fixed));
    assert_eq!(study.status()["done"], 9);
}

/// A target the engine refuses to build (exit 2: bad input, never retried) fails every job on
/// it with the engine's reason, runs none of them and gives exit 1.
#[test]
fn a_target_that_cannot_be_built_fails_its_jobs() {
    let mut study = Study::new(&small_grid("notarget", 100, 20));
    study.set("FAKE_IMPACT_TARGET_FAIL", "1");
    let out = study.run(&[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    let s = study.status();
    assert_eq!((s["done"].as_i64(), s["failed"].as_i64()), (Some(0), Some(9)), "{s}");
    assert!(s["failed_jobs"].as_array().unwrap().iter().all(|f| f["error"].as_str().unwrap().contains("target construction refused")), "{s}");
    assert!(stderr(&out).contains("9 jobs cannot run"), "{}", stderr(&out));
    assert!(study.ledger().done_counts().is_empty(), "no job ran");
}

#[test]
fn a_crashed_engine_is_retried_from_its_checkpoint() {
    let mut study = Study::new(&small_grid("crash", 1000, 100));
    study.set("FAKE_IMPACT_CRASH_ONCE_NP", "20").set("FAKE_IMPACT_RUN_MS", "50");
    let out = study.run(&["--workers", "3"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(study.status()["done"], 9);
    let ledger = study.ledger();
    let crashes = ledger.events("crash");
    assert_eq!(crashes.len(), 3, "{:?}", ledger.lines);
    for (job, at) in crashes {
        let step: u64 = at.trim_start_matches("step=").parse().unwrap();
        assert!(step >= 500);
        let resumed = ledger.events("start").into_iter().any(|(j, rest)| j == job && rest == format!("resume=1 from={step}"));
        assert!(resumed, "{job} continues from step {step}: {:?}", ledger.lines);
    }
    assert!(ledger.done_counts().values().all(|n| *n == 1));
}

/// Starts `sweep run` in the background on the study (2 workers, slow fake runs).
fn spawn_run(study: &Study) -> std::process::Child {
    let db = study.db.display().to_string();
    let mut c = study.sweep(&["run", &study.spec.display().to_string(), "--db", &db, "--workers", "2", "--no-plot"]);
    c.stdout(Stdio::null()).stderr(Stdio::null());
    c.spawn().unwrap()
}

/// Waits until the sweep is part-way: some jobs done, some running.
fn wait_part_way(study: &Study) {
    let ok = wait_until(Duration::from_secs(60), || {
        let l = study.ledger();
        l.events("done").len() >= 2 && l.in_progress() >= 1
    });
    assert!(ok, "the sweep never got part-way: {:?}", study.ledger().lines);
    // Let the running jobs get past a checkpoint or two.
    std::thread::sleep(Duration::from_millis(300));
}

/// After a resumed sweep: every job done exactly once, ingested once, interrupted ones resumed
/// from their checkpoint, nothing left running.
fn assert_exactly_once(study: &Study, total: usize) {
    let s = study.status();
    for (k, v) in [("total", total as i64), ("done", total as i64), ("running", 0), ("pending", 0), ("failed", 0)] {
        assert_eq!(s[k].as_i64(), Some(v), "status {k}: {s}");
    }
    let ledger = study.ledger();
    let done = ledger.done_counts();
    let jobs = plan_hashes(study);
    assert_eq!(jobs.len(), total);
    for j in &jobs {
        assert_eq!(done.get(j), Some(&1), "job {j} completed {:?} times: {:?}", done.get(j), ledger.lines);
    }
    assert!(ledger.events("conflict").is_empty(), "two engines shared a run directory");
    let ingested = study.query_i64("SELECT job_hash, ingestions FROM results");
    assert_eq!(ingested.len(), total);
    assert!(ingested.iter().all(|(_, n)| *n == 1), "{ingested:?}");
    let finished = study.query_i64("SELECT job_hash, COUNT(*) FROM attempts WHERE outcome IN ('done', 'adopted') GROUP BY job_hash");
    assert_eq!(finished.len(), total);
    assert!(finished.iter().all(|(_, n)| *n == 1), "{finished:?}");
    // Interrupted runs continued from where they stopped.
    let starts = ledger.events("start");
    for (job, at) in ledger.events("interrupted") {
        let step = at.trim_start_matches("step=");
        assert!(
            starts.iter().any(|(j, rest)| *j == job && *rest == format!("resume=1 from={step}")),
            "{job} interrupted at {step} was not resumed from there: {:?}",
            ledger.lines
        );
    }
    let dir = study.dir.path().display().to_string();
    assert!(wait_until(Duration::from_secs(10), || processes_with(&dir).is_empty()), "processes left: {:?}", processes_with(&dir));
}

#[test]
fn sigkill_part_way_then_run_again_does_every_job_exactly_once() {
    let mut study = Study::new(&spec_text("kill", &[25.0, 50.0, 100.0], &[5, 10, 20, 50], 1000, 100, ""));
    study.set("FAKE_IMPACT_RUN_MS", "1000");
    let mut child = spawn_run(&study);
    wait_part_way(&study);
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let s = study.status();
    let done_before = s["done"].as_i64().unwrap();
    assert!((2..12).contains(&done_before), "killed part-way: {s}");
    assert!(s["running"].as_i64().unwrap() >= 1, "jobs were running when killed: {s}");
    // The work left, costed from the finished jobs (each of the fake engine's runs sleeps 1 s).
    let f = &s["forecast"];
    assert_eq!((f["unfinished"].as_i64(), f["basis"].as_i64()), (Some(12 - done_before), Some(done_before)), "{s}");
    let per_job_s = f["worker_s_left"].as_f64().unwrap() / (12 - done_before) as f64;
    assert!((0.9..10.0).contains(&per_job_s), "{per_job_s} s per job left: {s}");
    // How far the running jobs had come, from their newest checkpoints (every 100 of 1000 steps,
    // 100 steps per 0.1 s of the fake engine's sleep).
    let running = s["running_jobs"].as_array().unwrap();
    assert_eq!(running.len() as i64, s["running"].as_i64().unwrap(), "{s}");
    for j in running {
        let step = j["checkpoint_step"].as_u64().unwrap_or(0);
        assert!(step % 100 == 0 && (100..=1000).contains(&step) && j["steps"] == 1000, "{j}");
        if let Some(rate) = j["steps_per_s"].as_f64() {
            assert!((50.0..2000.0).contains(&rate), "{rate} steps/s: {j}");
        }
    }
    // The workers notice that the orchestrator is gone and stop their engines at a checkpoint.
    let dir = study.dir.path().display().to_string();
    assert!(wait_until(Duration::from_secs(20), || processes_with(&dir).is_empty()), "workers outlived the orchestrator");
    assert!(!study.ledger().events("interrupted").is_empty(), "engines were stopped at a checkpoint");

    let out = study.run(&["--workers", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(stderr(&out).contains("recovered"), "{}", stderr(&out));
    assert_exactly_once(&study, 12);
    assert!(study.status()["forecast"].is_null(), "nothing left to forecast");
}

#[test]
fn sigkill_of_orchestrator_and_workers_leaves_orphans_that_are_adopted_or_stopped() {
    let mut study = Study::new(&spec_text("orphans", &[25.0, 50.0, 100.0], &[5, 10, 20, 50], 1000, 100, ""));
    study.set("FAKE_IMPACT_RUN_MS", "1500");
    let mut child = spawn_run(&study);
    wait_part_way(&study);
    // Kill the orchestrator and every live worker at once: engines run on as orphans.
    let mut workers = Vec::new();
    for e in std::fs::read_dir(study.db.parent().unwrap().join("runs")).unwrap().flatten() {
        let hb: Option<orchestrator::rundir::Heartbeat> = orchestrator::rundir::read_json(&e.path().join("worker.json")).unwrap();
        if let Some(hb) = hb {
            if orchestrator::procs::alive(hb.worker_pid, Some(&e.path().display().to_string())) {
                workers.push(hb.worker_pid);
            }
        }
    }
    child.kill().unwrap();
    for w in &workers {
        orchestrator::procs::signal(*w, nix::sys::signal::Signal::SIGKILL);
    }
    child.wait().unwrap();
    assert!(!workers.is_empty());
    let out = study.run(&["--workers", "2"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_exactly_once(&study, 12);
    let lost_or_adopted = study.query_i64("SELECT outcome, COUNT(*) FROM attempts WHERE outcome IN ('lost', 'adopted') GROUP BY outcome");
    assert!(!lost_or_adopted.is_empty(), "the orphans' jobs were settled from their run directories");
}

#[test]
fn sigterm_stops_the_workers_at_a_checkpoint_and_exits_75() {
    let mut study = Study::new(&spec_text("term", &[25.0, 50.0, 100.0], &[5, 10], 1000, 100, ""));
    study.set("FAKE_IMPACT_RUN_MS", "1000");
    let mut child = spawn_run(&study);
    wait_part_way(&study);
    orchestrator::procs::signal(child.id(), nix::sys::signal::Signal::SIGTERM);
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(75));
    let s = study.status();
    assert_eq!(s["running"], 0, "every claim was released: {s}");
    assert!(s["attempts_by_outcome"]["interrupted"].as_i64().unwrap() >= 1, "{s}");
    assert!(s["pending"].as_i64().unwrap() >= 1);
    let dir = study.dir.path().display().to_string();
    assert!(processes_with(&dir).is_empty(), "no worker outlives an orderly stop");
    let out = study.run(&[]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_exactly_once(&study, 6);
}

#[test]
fn done_jobs_are_never_run_again_in_this_sweep_or_another() {
    let study = Study::new(&spec_text("a", &[25.0, 50.0, 100.0], &[5, 10], 100, 50, ""));
    assert!(study.run(&[]).status.success());
    assert_eq!(study.ledger().events("start").len(), 6);
    // The same sweep again: nothing to run.
    assert!(study.run(&[]).status.success());
    assert_eq!(study.ledger().events("start").len(), 6);
    // Another sweep in the same database sharing three jobs: only the three new ones run.
    let b = study.dir.path().join("b.toml");
    std::fs::write(&b, spec_text("b", &[25.0, 50.0, 100.0], &[10, 20], 100, 50, "")).unwrap();
    let db = study.db.display().to_string();
    let out = output(study.sweep(&["run", &b.display().to_string(), "--db", &db, "--no-plot"]), Duration::from_secs(60));
    assert!(out.status.success(), "{}", stderr(&out));
    let starts = study.ledger().events("start");
    assert_eq!(starts.len(), 9);
    let b_status = output(study.sweep(&["status", "--db", &db, "--sweep", "b", "--json"]), Duration::from_secs(30));
    let b_status: Value = serde_json::from_slice(&b_status.stdout).unwrap();
    assert_eq!((b_status["total"].as_i64(), b_status["done"].as_i64()), (Some(6), Some(6)));
    // Another database next to it (same run directories): the results are adopted, not rerun.
    let other = study.db.with_file_name("other.sqlite").display().to_string();
    let out = output(study.sweep(&["run", &study.spec.display().to_string(), "--db", &other, "--no-plot"]), Duration::from_secs(60));
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(study.ledger().events("start").len(), 9, "nothing ran again");
    let s = output(study.sweep(&["status", "--db", &other, "--json"]), Duration::from_secs(30));
    let s: Value = serde_json::from_slice(&s.stdout).unwrap();
    assert_eq!((s["done"].as_i64(), s["attempts_by_outcome"]["adopted"].as_i64()), (Some(6), Some(6)));
    // A new engine compat version is a new job identity: everything runs again.
    let mut study2 = Study::new(&spec_text("c", &[25.0], &[5], 100, 50, ""));
    let h1 = plan_hashes(&study2);
    study2.set("FAKE_IMPACT_COMPAT", "2");
    let h2 = plan_hashes(&study2);
    assert_eq!(h1.len(), 1);
    assert_ne!(h1, h2);
    assert_eq!(plan_hashes(&study2), h2, "stable across invocations");
}

/// A sweep with finished jobs is not silently started over by an engine of another compat
/// version: refused (exit 2, one line naming both versions, nothing changed) unless
/// `--new-compat`, which then runs the new identities.
#[test]
fn another_compat_version_does_not_silently_restart_a_sweep() {
    let mut study = Study::new(&spec_text("d", &[25.0, 50.0], &[5], 100, 50, ""));
    assert!(study.run(&[]).status.success());
    assert_eq!(study.ledger().events("start").len(), 2);
    study.set("FAKE_IMPACT_COMPAT", "2");
    let out = study.run(&[]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.trim().lines().count() == 1 && err.contains("2 finished jobs of engine compat 1") && err.contains("--new-compat"), "{err}");
    let s = study.status();
    assert_eq!((s["total"].as_i64(), s["done"].as_i64()), (Some(2), Some(2)), "the sweep still holds its results: {s}");
    assert_eq!(study.ledger().events("start").len(), 2, "nothing ran");
    let out = study.run(&["--new-compat"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(study.ledger().events("start").len(), 4, "the compat-2 identities ran");
    // Back with the compat-1 engine: the compat-2 results are finished jobs of another version.
    study.unset("FAKE_IMPACT_COMPAT");
    assert_eq!(study.run(&[]).status.code(), Some(2));
}

/// `sweep reanalyze`: each finished job's run directory analysed again by the engine and its
/// stored result replaced (the new numbers, `run.reanalysis`, one more ingestion); a job without
/// its run directory is skipped and said; `--np`/`--v` choose one cell.
#[test]
fn reanalysis_replaces_the_stored_results() {
    let mut study = Study::new(&spec_text("r", &[25.0, 50.0, 100.0], &[5], 100, 50, ""));
    assert!(study.run(&[]).status.success());
    let db = study.db.display().to_string();
    let rows = |study: &Study| -> Vec<Value> {
        let out = output(study.sweep(&["results", "--db", &db, "--format", "json"]), Duration::from_secs(30));
        serde_json::from_slice::<Value>(&out.stdout).unwrap().as_array().unwrap().clone()
    };
    let before = rows(&study);
    let gone = before.iter().find(|r| r["v_m_s"] == 100.0).unwrap()["job"].as_str().unwrap().to_string();
    std::fs::remove_dir_all(study.db.parent().unwrap().join("runs").join(&gone)).unwrap();
    study.set("FAKE_IMPACT_REANALYSIS_SCALE", "2");
    let out = output(study.sweep(&["reanalyze", "--db", &db]), Duration::from_secs(60));
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("no run directory") && err.contains("reanalysed 2 of 3 runs (2 changed, 1 without a run directory, 0 failed)"), "{err}");
    let after = rows(&study);
    for (b, a) in before.iter().zip(&after) {
        let replaced = b["job"].as_str() != Some(gone.as_str());
        let (vb, va) = (b["observables"]["volume_m3"].as_f64().unwrap(), a["observables"]["volume_m3"].as_f64().unwrap());
        assert_eq!(va, if replaced { 2.0 * vb } else { vb }, "{}", a["job"]);
        assert_eq!(a["result"]["run"]["reanalysis"].is_object(), replaced);
        let n = |r: &Value| r["observables"]["ingestions"].as_f64().unwrap();
        assert_eq!(n(a) - n(b), if replaced { 1.0 } else { 0.0 });
    }
    // One cell only.
    let out = output(study.sweep(&["reanalyze", "--db", &db, "--np", "5", "--v", "50"]), Duration::from_secs(60));
    assert!(stderr(&out).contains("reanalysed 1 of 1 runs"), "{}", stderr(&out));
    let v50 = rows(&study).into_iter().find(|r| r["v_m_s"] == 50.0).unwrap();
    let b50 = before.iter().find(|r| r["v_m_s"] == 50.0).unwrap();
    assert_eq!(v50["observables"]["volume_m3"].as_f64().unwrap(), 4.0 * b50["observables"]["volume_m3"].as_f64().unwrap());
}
