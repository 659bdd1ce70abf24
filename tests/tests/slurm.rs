//! End-to-end on the real one-node SLURM cluster (`scripts/slurm/start.sh`) with the real
//! `impact` engine: a small sweep on a 20 µm target runs through job arrays; one task gets
//! SIGUSR1 in its batch shell while it runs (`scancel --signal=USR1 --batch`, exactly what
//! `--signal=B:USR1@T` delivers before a time limit), checkpoints, is resubmitted with
//! `--resume`, and ends with the same result, byte for byte, as an uninterrupted run.
//! Without a cluster the test says that it is skipped and passes, except under CI (`CI` set).

use e2e::{bin, json, output, processes_with, wait_until};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const STUDY: &str = r#"name = "slurm_e2e"
description = "SLURM end-to-end: 2 speeds x 2 sizes on a 20 um target, 0.6 us per impact"
[target]
side_m = 20e-6
height_m = 20e-6
filling = 0.36
seed = 1
[run]
dt_s = 5e-11
steps = 12000
checkpoint_every = 600
seed = 1
threads_per_job = 1
max_attempts = 2
[grid]
v_m_s = [25, 50]
np = [2, 5]
[fit]
bootstrap = 200
[slurm]
max_running = 2
poll_s = 0.5
lost_after_s = 5
"#;

/// The test cluster's client environment: inherited if `SLURM_CONF` is set, else the `export`
/// lines of `$SLURM_STATE_DIR/env.sh` (default `/tmp/impact-slurm`); checked with sinfo.
fn cluster_env() -> Result<Vec<(String, String)>, String> {
    let env: Vec<(String, String)> = if std::env::var_os("SLURM_CONF").is_some() {
        Vec::new()
    } else {
        let state = std::env::var("SLURM_STATE_DIR").unwrap_or_else(|_| "/tmp/impact-slurm".into());
        let file = Path::new(&state).join("env.sh");
        let text = std::fs::read_to_string(&file).map_err(|e| format!("SLURM_CONF unset and no {} ({e})", file.display()))?;
        text.lines()
            .filter_map(|l| l.trim().strip_prefix("export "))
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, v)| (k.to_string(), v.trim_matches(['"', '\'']).to_string()))
            .collect()
    };
    let out = Command::new("sinfo")
        .args(["-h", "-N", "-o", "%T"])
        .envs(env.iter().cloned())
        .output()
        .map_err(|e| format!("cannot run sinfo ({e})"))?;
    let state = String::from_utf8_lossy(&out.stdout).trim().to_string();
    if out.status.success() && ["idle", "mix", "alloc"].iter().any(|s| state.starts_with(s)) {
        Ok(env)
    } else {
        Err(format!("sinfo: {state:?} {}", String::from_utf8_lossy(&out.stderr).trim()))
    }
}

fn read_json(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display())))
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn has_checkpoint(d: &Path) -> bool {
    std::fs::read_dir(d).map(|rd| rd.flatten().any(|e| e.file_name().to_string_lossy().starts_with("checkpoint-"))).unwrap_or(false)
}

#[test]
fn the_real_engine_runs_through_job_arrays_and_a_signalled_task_resumes_to_the_same_result() {
    let env = match cluster_env() {
        Ok(env) => env,
        Err(why) if std::env::var_os("CI").is_some() => panic!("CI needs the SLURM test cluster (.ci/run starts it): {why}"),
        Err(why) => {
            eprintln!("SKIPPED the SLURM end-to-end test: no SLURM cluster ({why}); start one with scripts/slurm/start.sh");
            return;
        }
    };
    let t0 = Instant::now();
    let impact = bin("impact");
    let sweep = bin("sweep");
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("study.toml");
    std::fs::write(&spec, STUDY).unwrap();
    let db = dir.path().join("res").join("e2e.sqlite");
    let s = |args: &[&str]| {
        let mut c = Command::new(&sweep);
        c.args(args).arg("--db").arg(&db).current_dir(dir.path()).envs(env.iter().cloned());
        c
    };
    let cancel_all = || {
        let _ = Command::new("scancel").args(["-n", "sweep-slurm_e2e"]).envs(env.iter().cloned()).status();
    };

    let mut run = s(&["run", spec.to_str().unwrap(), "--backend", "slurm", "--no-fit"]);
    run.arg("--impact-bin").arg(&impact).stdout(Stdio::null()).stderr(Stdio::piped());
    let child = run.spawn().unwrap();
    let pid = child.id();

    // As soon as a job has written a checkpoint and is not done: SIGUSR1 to its batch shell.
    let runs = dir.path().join("res").join("runs");
    let mut signalled: Option<(PathBuf, Value)> = None;
    let found = wait_until(Duration::from_secs(240), || {
        let dirs: Vec<PathBuf> = std::fs::read_dir(&runs).map(|rd| rd.flatten().map(|e| e.path()).collect()).unwrap_or_default();
        signalled = dirs.into_iter().find(|d| has_checkpoint(d) && !d.join("result.json").exists() && d.join("slurm.json").exists()).map(|d| {
            let r = read_json(&d.join("slurm.json"));
            (d, r)
        });
        signalled.is_some()
    });
    if !found {
        cancel_all();
        let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
        panic!("no job got to a checkpoint");
    }
    let (job_dir, sub) = signalled.unwrap();
    let task = format!("{}_{}", sub["array_job_id"], sub["task_index"]);
    // Its status proves nothing: when the signal makes the task end at once, scancel retries
    // ("Job is in transitional state") and exits 229 ("already completing or completed"),
    // although the signal was delivered (fixtures/scancel_signal_batch_task_ends.txt). The
    // outcome is checked below, from the files and the database.
    let mut usr1 = Command::new("scancel");
    usr1.args(["-v", "--signal=USR1", "--batch", &task]).envs(env.iter().cloned());
    let sent = output(usr1, Duration::from_secs(60));
    let said = String::from_utf8_lossy(&sent.stderr).to_string();
    assert!(said.contains(&format!("Signal 10 to batch job {task}")), "{said}");

    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    let out = match rx.recv_timeout(Duration::from_secs(300)) {
        Ok(out) => out.unwrap(),
        Err(_) => {
            cancel_all();
            let _ = Command::new("kill").arg("-9").arg(pid.to_string()).status();
            panic!("sweep run --backend slurm did not finish within 300 s");
        }
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "sweep run failed ({}):\n{stderr}", out.status);

    // Everything through job arrays: the target (one task), the four jobs as one array of
    // four two at a time, and the signalled job again in a new array.
    let mut subs: Vec<Value> = std::fs::read_dir(dir.path().join("res").join("slurm"))
        .unwrap()
        .flatten()
        .map(|e| read_json(&e.path().join("submission.json")))
        .collect();
    subs.sort_by_key(|v| v["submitted_ms"].as_i64());
    let array_of = |v: &Value| v["sbatch"].as_array().unwrap().iter().find_map(|a| a.as_str().and_then(|a| a.strip_prefix("--array="))).unwrap().to_string();
    assert_eq!(subs.len(), 3, "{subs:?}");
    assert!(subs[0]["tasks"][0]["dir"].as_str().unwrap().ends_with(".build"), "the target was built in SLURM: {}", subs[0]);
    assert_eq!(array_of(&subs[1]), "0-3%2", "{}", subs[1]);
    assert_eq!(subs[1]["tasks"].as_array().unwrap().len(), 4);
    assert_eq!(array_of(&subs[2]), "0%2", "the resubmission is a new dense array: {}", subs[2]);
    assert_eq!(subs[2]["tasks"][0]["dir"].as_str(), Some(job_dir.to_str().unwrap()));

    let status = json(&output(s(&["status", "--json"]), Duration::from_secs(60)));
    assert_eq!((status["total"].as_i64(), status["done"].as_i64(), status["failed"].as_i64()), (Some(4), Some(4), Some(0)), "{status}");
    let outcomes = &status["attempts_by_outcome"];
    assert_eq!((outcomes["done"].as_i64(), outcomes["interrupted"].as_i64()), (Some(4), Some(1)), "{status}");

    // The signalled job stopped on SIGUSR1 after a checkpoint and continued from it.
    let result = read_json(&job_dir.join("result.json"));
    assert!(result["run"]["resumed_from_step"].as_u64().is_some_and(|s| s > 0 && s < 12_000), "{}", result["run"]);
    let exit = read_json(&job_dir.join("exit.json"));
    assert_eq!((exit["attempt"].as_u64(), exit["resumed"].as_bool()), (Some(2), Some(true)), "{exit}");

    // An uninterrupted run of the same command line gives the same result, byte for byte.
    let task = read_json(&job_dir.join("task.json"));
    let mut argv: Vec<String> = task["argv"].as_array().unwrap().iter().map(|a| a.as_str().unwrap().to_string()).collect();
    assert!(argv.iter().any(|a| a == "--resume"), "{argv:?}");
    argv.retain(|a| a != "--resume");
    let reference = dir.path().join("reference");
    let out_at = argv.iter().position(|a| a == "--out").unwrap() + 1;
    argv[out_at] = reference.display().to_string();
    let mut direct = Command::new(&argv[0]);
    direct.args(&argv[1..]).env("RAYON_NUM_THREADS", "1");
    let ran = output(direct, Duration::from_secs(300));
    assert!(ran.status.success(), "{}", String::from_utf8_lossy(&ran.stderr));
    let uninterrupted = read_json(&reference.join("result.json"));
    for key in ["impact_energy_j", "target", "crater", "ejecta"] {
        assert_eq!(result[key], uninterrupted[key], "{key} differs after the resume");
    }
    let a = std::fs::read(job_dir.join("final.dump")).unwrap();
    let b = std::fs::read(reference.join("final.dump")).unwrap();
    assert!(a == b, "final.dump differs after the resume ({} vs {} bytes)", a.len(), b.len());

    let tmp = dir.path().display().to_string();
    assert!(wait_until(Duration::from_secs(60), || processes_with(&tmp).is_empty()), "left running: {:?}", processes_with(&tmp));
    eprintln!("SLURM end-to-end with the real engine: {:.1} s", t0.elapsed().as_secs_f64());
}
