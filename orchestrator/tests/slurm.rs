//! The SLURM backend with the fake engine, against the real one-node cluster that
//! `scripts/slurm/start.sh` starts (found through `SLURM_CONF`, or the `env.sh` it writes):
//! job arrays, a task that fails once, cancelled pending and running tasks, an orchestrator
//! killed while its arrays run, the time-limit signal. Without a cluster these tests say that
//! they are skipped and pass, except under CI (`CI` set), where a missing cluster fails them.
//! The option checks and the worker's attempt guard need no cluster.

use crate::util::*;
use orchestrator::spec::Spec;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// One test at a time on the cluster: it has two CPUs, and each test's timing assumes they are
/// its own.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Fast polling for the tests (the defaults, 10 s and 60 s, suit a real cluster).
const FAST: &str = "[slurm]\npoll_s = 0.5\nlost_after_s = 3\n";

/// The test cluster: the client environment, held exclusively.
struct Cluster {
    env: Vec<(String, String)>,
    _lock: MutexGuard<'static, ()>,
}

/// The client environment of the test cluster: the inherited one if `SLURM_CONF` is set, else
/// the `export` lines of `$SLURM_STATE_DIR/env.sh` (default `/tmp/impact-slurm`).
fn cluster_env() -> Result<Vec<(String, String)>, String> {
    if std::env::var_os("SLURM_CONF").is_some() {
        return Ok(Vec::new());
    }
    let state = std::env::var("SLURM_STATE_DIR").unwrap_or_else(|_| "/tmp/impact-slurm".into());
    let file = Path::new(&state).join("env.sh");
    let text = std::fs::read_to_string(&file).map_err(|e| format!("SLURM_CONF unset and no {} ({e})", file.display()))?;
    Ok(text
        .lines()
        .filter_map(|l| l.trim().strip_prefix("export "))
        .filter_map(|kv| kv.split_once('='))
        .map(|(k, v)| (k.to_string(), v.trim_matches(['"', '\'']).to_string()))
        .collect())
}

impl Cluster {
    /// The cluster, or `None` after saying that `test` is skipped; panics under CI.
    fn get(test: &str) -> Option<Cluster> {
        let lock = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
        let found = cluster_env().and_then(|env| {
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
        });
        match found {
            Ok(env) => Some(Cluster { env, _lock: lock }),
            Err(why) if std::env::var_os("CI").is_some() => {
                panic!("{test}: CI needs the SLURM test cluster (.ci/run starts it with scripts/slurm/start.sh): {why}")
            }
            Err(why) => {
                eprintln!("SKIPPED {test}: no SLURM cluster ({why}); start one with scripts/slurm/start.sh");
                None
            }
        }
    }

    fn cmd(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.envs(self.env.iter().cloned());
        c
    }

    /// (task index, state) of the live tasks of an array.
    fn tasks(&self, array: u64) -> BTreeMap<u32, String> {
        let out = self.cmd("squeue").args(["-h", "-r", "-o", "%K|%T", "-j", &array.to_string()]).output().expect("squeue");
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_once('|'))
            .filter_map(|(k, s)| Some((k.trim().parse().ok()?, s.trim().to_string())))
            .collect()
    }

    fn scancel(&self, args: &[&str]) {
        let st = self.cmd("scancel").args(args).status().expect("scancel");
        assert!(st.success(), "scancel {args:?}");
    }
}

/// Cancels what a test left in the queue (its job name) when the test ends, passing or not.
struct Cancel<'a> {
    cluster: &'a Cluster,
    name: String,
}

impl Drop for Cancel<'_> {
    fn drop(&mut self) {
        let name = format!("sweep-{}", self.name);
        let _ = self.cluster.cmd("scancel").args(["-n", &name]).status();
        wait_until(Duration::from_secs(60), || {
            self.cluster.cmd("squeue").args(["-h", "-n", &name]).output().is_ok_and(|o| o.stdout.is_empty())
        });
    }
}

/// A child process killed when the test ends.
struct Reap(Option<Child>);

impl Reap {
    fn wait(&mut self, limit: Duration) -> std::process::Output {
        wait_output(self.0.take().expect("running"), limit)
    }
    fn kill(&mut self) {
        if let Some(mut c) = self.0.take() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

impl Drop for Reap {
    fn drop(&mut self) {
        self.kill();
    }
}

/// `sweep run --backend slurm` on the study, with the cluster's environment.
fn slurm_run(study: &Study, cluster: &Cluster, extra: &[&str]) -> Command {
    let (db, spec) = (study.db.display().to_string(), study.spec.display().to_string());
    let mut args = vec!["run", spec.as_str(), "--db", db.as_str(), "--no-fit", "--backend", "slurm"];
    args.extend_from_slice(extra);
    let mut c = study.sweep(&args);
    c.envs(cluster.env.iter().cloned());
    c
}

fn spawn(mut c: Command) -> Reap {
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
    Reap(Some(c.spawn().expect("spawn sweep")))
}

fn status(study: &Study, cluster: &Cluster) -> Value {
    let db = study.db.display().to_string();
    let mut c = study.sweep(&["status", "--db", &db, "--json"]);
    c.envs(cluster.env.iter().cloned());
    let out = output(c, Duration::from_secs(60));
    assert!(out.status.success(), "status: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("status JSON")
}

fn results_dir(study: &Study) -> PathBuf {
    study.db.parent().unwrap().to_path_buf()
}

/// The submissions of a study (`slurm/*/submission.json`), in the order they were made.
fn submissions(study: &Study) -> Vec<Value> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(results_dir(study).join("slurm"))
        .map(|rd| rd.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    // Named <ms>-<n>: the counter orders submissions of one run, the time those of several.
    dirs.sort_by_key(|d| {
        let name = d.file_name().unwrap().to_string_lossy().to_string();
        let (ms, n) = name.split_once('-').unwrap_or(("0", "0"));
        (ms.parse::<u64>().unwrap_or(0), n.parse::<u64>().unwrap_or(0))
    });
    dirs.iter()
        .filter_map(|d| std::fs::read_to_string(d.join("submission.json")).ok())
        .map(|t| serde_json::from_str(&t).expect("submission.json"))
        .collect()
}

/// The submission of the jobs' first array (the one before it built the target).
fn job_array(study: &Study, jobs: usize) -> Option<Value> {
    submissions(study).into_iter().find(|s| s["tasks"].as_array().is_some_and(|t| t.len() == jobs))
}

fn sbatch_has(sub: &Value, arg: &str) -> bool {
    sub["sbatch"].as_array().unwrap().iter().any(|a| a == arg)
}

/// The `--np` of a job's task file.
fn task_np(dir: &Path) -> u32 {
    let t: Value = serde_json::from_str(&std::fs::read_to_string(dir.join("task.json")).unwrap()).unwrap();
    let argv: Vec<&str> = t["argv"].as_array().unwrap().iter().map(|a| a.as_str().unwrap()).collect();
    argv[argv.iter().position(|a| *a == "--np").unwrap() + 1].parse().unwrap()
}

/// (job, attempt number, outcome, resumed, error) of every attempt.
fn attempts(study: &Study) -> Vec<(String, i64, String, bool, String)> {
    let db = study.db.clone();
    tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(async move {
        let store = orchestrator::store::Store::open(&db).await.expect("open db");
        let rows: Vec<(String, i64, String, bool, Option<String>)> =
            sqlx::query_as("SELECT job_hash, number, outcome, resumed, error FROM attempts ORDER BY job_hash, number")
                .fetch_all(store.pool())
                .await
                .expect("attempts");
        store.close().await;
        rows.into_iter().map(|(j, n, o, r, e)| (j, n, o, r, e.unwrap_or_default())).collect()
    })
}

fn stderr_of(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).to_string()
}

#[test]
fn job_arrays_complete_and_failed_cancelled_and_lost_tasks_are_resubmitted() {
    let Some(cluster) = Cluster::get("job_arrays_complete_and_failed_cancelled_and_lost_tasks_are_resubmitted") else {
        return;
    };
    let t0 = Instant::now();
    let extra = format!("{FAST}max_running = 2\n");
    let mut study = Study::new(&spec_text("arrays", &[25.0, 50.0], &[5, 10, 20], 100, 10, &extra));
    study.set("FAKE_IMPACT_RUN_MS", "5000").set("FAKE_IMPACT_FAIL_ONCE_NP", "20");
    let _cancel = Cancel { cluster: &cluster, name: "arrays".into() };
    let mut run = spawn(slurm_run(&study, &cluster, &[]));

    // The six jobs go out as one dense array, two tasks at a time.
    assert!(wait_until(Duration::from_secs(90), || job_array(&study, 6).is_some()), "no array of the 6 jobs");
    let first = job_array(&study, 6).unwrap();
    assert!(sbatch_has(&first, "--array=0-5%2"), "{first}");
    assert!(sbatch_has(&first, "--no-requeue") && sbatch_has(&first, "--open-mode=append"), "{first}");
    let array = first["array_job_id"].as_u64().unwrap();
    let dir_of = |i: u32| PathBuf::from(first["tasks"][i as usize]["dir"].as_str().unwrap());
    let job_of = |i: u32| dir_of(i).file_name().unwrap().to_string_lossy().to_string();

    // Wait for a running task whose engine has started (not a fail-once job) while the last
    // tasks still wait for their turn; then cancel the last pending one and the running one.
    let mut pick = None;
    let found = wait_until(Duration::from_secs(60), || {
        let tasks = cluster.tasks(array);
        let started: BTreeSet<String> = study.ledger().events("start").into_iter().map(|(j, _)| j).collect();
        let done: BTreeSet<String> = study.ledger().events("done").into_iter().map(|(j, _)| j).collect();
        let running = tasks.iter().find(|(i, s)| {
            *s == "RUNNING" && task_np(&dir_of(**i)) != 20 && started.contains(&job_of(**i)) && !done.contains(&job_of(**i))
        });
        let pending = tasks.iter().filter(|(i, s)| *s == "PENDING" && task_np(&dir_of(**i)) != 20).map(|(i, _)| *i).max();
        if let (Some((r, _)), Some(p)) = (running, pending) {
            pick = Some((*r, p));
        }
        pick.is_some()
    });
    assert!(found, "never saw a running and a pending task at once: {:?}", cluster.tasks(array));
    let (running, pending) = pick.unwrap();

    // While it runs, `sweep status` sees queued and running tasks.
    let mid = status(&study, &cluster);
    assert!(mid["slurm"]["queued"].as_u64().unwrap() >= 1 && mid["slurm"]["running"].as_u64().unwrap() >= 1, "{mid}");
    assert!(mid["slurm"]["arrays"].as_array().unwrap().iter().any(|a| a.as_u64() == Some(array)), "{mid}");

    cluster.scancel(&[&format!("{array}_{pending}")]);
    cluster.scancel(&[&format!("{array}_{running}")]);
    let out = run.wait(Duration::from_secs(180));
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(0), "sweep run: {err}");

    let s = status(&study, &cluster);
    assert_eq!((s["total"].as_i64(), s["done"].as_i64(), s["failed"].as_i64()), (Some(6), Some(6), Some(0)), "{s}");
    let all = attempts(&study);
    let of = |job: &str| all.iter().filter(|a| a.0 == job).cloned().collect::<Vec<_>>();
    // The cancelled pending task left no trace in SLURM: lost, charged, and run again.
    let lost = of(&job_of(pending));
    assert_eq!(lost[0].2, "lost", "{lost:?}");
    assert!(lost[0].4.contains("is no longer known to SLURM"), "{lost:?}");
    assert_eq!(lost.last().unwrap().2, "done", "{lost:?}");
    // The cancelled running task got SIGTERM, checkpointed, and continued from its checkpoint.
    let cut = of(&job_of(running));
    assert_eq!(cut[0].2, "interrupted", "{cut:?}");
    assert!(cut.last().is_some_and(|a| a.2 == "done" && a.3), "the last attempt resumed: {cut:?}");
    let resumed = study.ledger().events("start").into_iter().filter(|(j, r)| *j == job_of(running) && r.starts_with("resume=1")).count();
    assert_eq!(resumed, 1, "{:?}", study.ledger().lines);
    // The two fail-once jobs failed once each and were retried.
    let retried: Vec<_> = all.iter().filter(|a| a.2 == "retryable").collect();
    assert_eq!(retried.len(), 2, "{all:?}");
    assert!(retried.iter().all(|a| a.4.contains("FAKE_IMPACT_FAIL_ONCE_NP")), "{retried:?}");
    assert_eq!(s["failures"].as_i64(), Some(3), "two failures and one lost task charged: {s}");
    // Each resubmission was a new dense array, and each job's last record names its task there.
    for sub in submissions(&study) {
        let n = sub["tasks"].as_array().unwrap().len();
        assert!(sbatch_has(&sub, &format!("--array={}%2", if n == 1 { "0".into() } else { format!("0-{}", n - 1) })), "{sub}");
        let idx: Vec<u64> = sub["tasks"].as_array().unwrap().iter().map(|t| t["index"].as_u64().unwrap()).collect();
        assert_eq!(idx, (0..n as u64).collect::<Vec<_>>(), "{sub}");
    }
    let again: Value = serde_json::from_str(&std::fs::read_to_string(dir_of(pending).join("slurm.json")).unwrap()).unwrap();
    assert_ne!(again["array_job_id"].as_u64(), Some(array), "resubmitted in another array: {again}");
    // Every job finished exactly once; never two engines in one directory.
    let done = study.ledger().done_counts();
    assert_eq!(done.len(), 6, "{done:?}");
    assert!(done.values().all(|n| *n == 1), "{done:?}");
    assert!(study.ledger().events("conflict").is_empty(), "{:?}", study.ledger().lines);
    assert!(cluster.tasks(array).is_empty(), "nothing of the array is left in the queue");
    eprintln!("job arrays with cancels and retries: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn a_killed_orchestrator_leaves_its_arrays_running_and_the_next_run_reattaches() {
    let Some(cluster) = Cluster::get("a_killed_orchestrator_leaves_its_arrays_running_and_the_next_run_reattaches") else {
        return;
    };
    let t0 = Instant::now();
    let extra = format!("{FAST}max_running = 2\n");
    let mut study = Study::new(&spec_text("reattach", &[25.0, 50.0], &[5, 10], 100, 10, &extra));
    study.set("FAKE_IMPACT_RUN_MS", "6000");
    let _cancel = Cancel { cluster: &cluster, name: "reattach".into() };
    let mut first = spawn(slurm_run(&study, &cluster, &[]));
    let started = wait_until(Duration::from_secs(90), || job_array(&study, 4).is_some() && !study.ledger().events("start").is_empty());
    assert!(started, "the array never started");
    first.kill();

    // SLURM carries on without the orchestrator; status sees the tasks waiting and running.
    let s = status(&study, &cluster);
    assert_eq!(s["running"].as_i64(), Some(4), "{s}");
    assert!(s["stale"].as_i64().unwrap() >= 1, "{s}");
    assert!(s["slurm"]["queued"].as_u64().unwrap() >= 1, "two tasks wait for the throttle: {s}");
    assert!(s["slurm"]["running"].as_u64().unwrap() >= 1, "{s}");

    let out = output(slurm_run(&study, &cluster, &[]), Duration::from_secs(120));
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("re-attached to "), "{err}");
    let s = status(&study, &cluster);
    assert_eq!(s["done"].as_i64(), Some(4), "{s}");
    assert_eq!(s["attempts"].as_i64(), Some(4), "no job was submitted twice: {s}");
    let ledger = study.ledger();
    let mut starts = BTreeMap::new();
    for (job, _) in ledger.events("start") {
        *starts.entry(job).or_insert(0) += 1;
    }
    assert_eq!(starts.len(), 4, "{:?}", ledger.lines);
    assert!(starts.values().all(|n| *n == 1), "each engine ran once, in its first array: {:?}", ledger.lines);
    assert_eq!(submissions(&study).len(), 2, "the target and the one array; nothing resubmitted");
    eprintln!("re-attach after SIGKILL: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn an_interrupted_run_cancels_its_tasks_and_the_next_run_resumes_them_from_the_shared_dir() {
    let Some(cluster) = Cluster::get("an_interrupted_run_cancels_its_tasks_and_the_next_run_resumes_them_from_the_shared_dir")
    else {
        return;
    };
    let t0 = Instant::now();
    let mut study = Study::new("");
    // Run directories on the "shared filesystem", the database elsewhere.
    let shared = study.dir.path().join("shared");
    let extra = format!("{FAST}max_running = 2\nshared_dir = \"{}\"\n", shared.display());
    std::fs::write(&study.spec, spec_text("interrupt", &[25.0, 50.0], &[5, 10], 100, 10, &extra)).unwrap();
    study.set("FAKE_IMPACT_RUN_MS", "8000");
    let _cancel = Cancel { cluster: &cluster, name: "interrupt".into() };
    let mut run = spawn(slurm_run(&study, &cluster, &[]));
    let first_array = || {
        std::fs::read_dir(shared.join("slurm")).ok().and_then(|rd| {
            rd.flatten()
                .filter_map(|e| std::fs::read_to_string(e.path().join("submission.json")).ok())
                .map(|t| serde_json::from_str::<Value>(&t).unwrap())
                .find(|v| v["tasks"].as_array().is_some_and(|t| t.len() == 4))
        })
    };
    let checkpoints = || {
        std::fs::read_dir(shared.join("runs")).map(|rd| rd.flatten().filter(|e| e.path().join("checkpoint.json").exists()).count()).unwrap_or(0)
    };
    let both = wait_until(Duration::from_secs(90), || first_array().is_some() && checkpoints() >= 2);
    assert!(both, "two engines never got to a checkpoint: {:?}", study.ledger().lines);
    let array = first_array().unwrap()["array_job_id"].as_u64().unwrap();
    let mid = status(&study, &cluster);
    assert_eq!(mid["slurm"]["running"].as_u64(), Some(2), "status finds the runs in slurm.shared_dir: {mid}");
    assert_eq!(mid["slurm"]["queued"].as_u64(), Some(2), "{mid}");

    // Ctrl-C: pending tasks are cancelled, running workers checkpoint; exit 75, nothing left.
    nix::sys::signal::kill(nix::unistd::Pid::from_raw(run.0.as_ref().unwrap().id() as i32), nix::sys::signal::Signal::SIGINT).unwrap();
    let out = run.wait(Duration::from_secs(60));
    assert_eq!(out.status.code(), Some(75), "{}", stderr_of(&out));
    assert!(wait_until(Duration::from_secs(30), || cluster.tasks(array).is_empty()), "{:?}", cluster.tasks(array));
    let s = status(&study, &cluster);
    assert_eq!((s["pending"].as_i64(), s["attempts_by_outcome"]["interrupted"].as_i64()), (Some(4), Some(4)), "{s}");
    assert_eq!(s["failures"].as_i64(), Some(0), "an interrupt costs no retry: {s}");
    assert_eq!(study.ledger().events("interrupted").len(), 2, "{:?}", study.ledger().lines);
    assert!(!results_dir(&study).join("runs").exists() && shared.join("runs").is_dir() && shared.join("cache").is_dir());

    let out = output(slurm_run(&study, &cluster, &[]), Duration::from_secs(120));
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let s = status(&study, &cluster);
    assert_eq!(s["done"].as_i64(), Some(4), "{s}");
    let ledger = study.ledger();
    let resumed = ledger.events("start").into_iter().filter(|(_, r)| r.starts_with("resume=1") && !r.ends_with("from=0")).count();
    assert_eq!(resumed, 2, "the two interrupted engines continued from their checkpoints: {:?}", ledger.lines);
    assert!(ledger.done_counts().values().all(|n| *n == 1) && ledger.done_counts().len() == 4, "{:?}", ledger.lines);
    eprintln!("interrupt and resume: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn a_task_warned_before_its_time_limit_checkpoints_and_continues() {
    let Some(cluster) = Cluster::get("a_task_warned_before_its_time_limit_checkpoints_and_continues") else { return };
    let t0 = Instant::now();
    // A one-minute limit with SIGUSR1 50 s before it: slurmctld looks every 30 s, so the signal
    // comes 10–40 s after the start, before the fake engine's 50 s are over (and the 60 s limit).
    let extra = format!("{FAST}time_limit_s = 60\nsignal_before_s = 50\n");
    let mut study = Study::new(&spec_text("timelimit", &[25.0], &[5], 1000, 10, &extra));
    study.set("FAKE_IMPACT_RUN_MS", "50000");
    let _cancel = Cancel { cluster: &cluster, name: "timelimit".into() };
    let out = output(slurm_run(&study, &cluster, &[]), Duration::from_secs(300));
    assert_eq!(out.status.code(), Some(0), "{}", stderr_of(&out));
    let sub = job_array(&study, 1).expect("a submission");
    assert!(sbatch_has(&sub, "--time=1") && sbatch_has(&sub, "--signal=B:USR1@50"), "{sub}");

    let all = attempts(&study);
    assert!(all.len() >= 2, "{all:?}");
    assert_eq!(all[0].2, "interrupted", "{all:?}");
    assert!(all[0].4.contains("stopped by SIGUSR1"), "the warning signal, not the limit: {all:?}");
    assert!(all.iter().all(|a| a.2 == "interrupted" || a.2 == "done"), "never killed at the limit: {all:?}");
    assert!(all.last().is_some_and(|a| a.2 == "done" && a.3), "{all:?}");
    // Stopped before the limit, and continued from that very checkpoint.
    let ledger = study.ledger();
    let (_, at) = ledger.events("interrupted").into_iter().next().expect("an interruption");
    let step: u64 = at.trim_start_matches("step=").parse().unwrap();
    assert!(step > 0 && step < 1000, "{at}");
    let resumed = ledger.events("start").into_iter().filter(|(_, r)| r == &format!("resume=1 from={step}")).count();
    assert_eq!(resumed, 1, "{:?}", ledger.lines);
    assert_eq!(ledger.done_counts().values().sum::<usize>(), 1);
    let windows = study.query_i64("SELECT job_hash, ended_ms - started_ms FROM attempts WHERE number = 1");
    assert!(windows[0].1 < 60_000, "the first attempt ended before its 60 s limit: {windows:?}");
    eprintln!("time-limit signal: {:.1} s", t0.elapsed().as_secs_f64());
}

#[test]
fn the_cluster_refuses_a_partition_before_anything_is_created() {
    let Some(cluster) = Cluster::get("the_cluster_refuses_a_partition_before_anything_is_created") else { return };
    let study = Study::new(&spec_text("refused", &[25.0], &[5], 100, 10, FAST));
    let out = output(slurm_run(&study, &cluster, &["--partition", "nopart"]), Duration::from_secs(60));
    let err = stderr_of(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("--partition=nopart") && err.contains("invalid partition specified: nopart"), "{err}");
    assert!(!results_dir(&study).exists(), "nothing created");
}

#[test]
fn slurm_options_are_checked_before_anything_is_created() {
    let good = spec_text("opts", &[25.0], &[5], 100, 10, "");
    // (case, study text, arguments, expected text, PATH)
    let cases: Vec<(&str, String, Vec<&str>, &str)> = vec![
        ("unknown key", format!("{good}[slurm]\npartiton = \"debug\"\n"), vec!["--backend", "slurm"], "unknown field `partiton`"),
        ("seconds", format!("{good}[slurm]\ntime_limit_s = 90\n"), vec!["--backend", "slurm"], "slurm.time_limit_s = 90: SLURM time limits are whole minutes"),
        ("own option", format!("{good}[slurm]\nsbatch_args = [\"--array=0-3\"]\n"), vec![], "slurm.sbatch_args[0] = \"--array=0-3\": sweep sets --array itself"),
        ("glued short option", format!("{good}[slurm]\nsbatch_args = [\"-pdebug\"]\n"), vec![], "sweep sets -p itself (use slurm.partition or --partition)"),
        ("poll too long", format!("{good}[slurm]\npoll_s = 7200\n"), vec![], "slurm.poll_s = 7200: at most 3600 s"),
        ("negative grace", format!("{good}[slurm]\nlost_after_s = -1\n"), vec![], "slurm.lost_after_s = -1: must be a number of seconds in [0, 86400]"),
        ("quiet", format!("{good}[slurm]\nsbatch_args = [\"-Q\"]\n"), vec![], "sweep sets -Q itself (it hides the job id that sweep reads)"),
        ("relative dir", format!("{good}[slurm]\nshared_dir = \"scratch\"\n"), vec![], "slurm.shared_dir = \"scratch\": must be an absolute path"),
        ("signal after limit", format!("{good}[slurm]\ntime_limit_s = 120\nsignal_before_s = 300\n"), vec![], "slurm.signal_before_s = 300: must be shorter than slurm.time_limit_s = 120"),
        ("cli limit under signal", format!("{good}[slurm]\nsignal_before_s = 100\n"), vec!["--backend", "slurm", "--time-limit-s", "60"], "--time-limit-s 60: must be longer than slurm.signal_before_s = 100"),
        ("zero cap", good.clone(), vec!["--backend", "slurm", "--max-running", "0"], "--max-running = 0: must be ≥ 1"),
        ("bad partition", good.clone(), vec!["--backend", "slurm", "--partition", "a b"], "--partition = \"a b\": must be a SLURM partition name"),
        ("cli own option", good.clone(), vec!["--backend", "slurm", "--sbatch-arg=--time=5"], "--sbatch-arg[0] = \"--time=5\": sweep sets --time itself"),
        ("workers", good.clone(), vec!["--backend", "slurm", "--workers", "2"], "--workers 2: the SLURM backend runs as many jobs as the cluster allows"),
        ("local with slurm options", good.clone(), vec!["--max-running", "3"], "--max-running: a SLURM option, only with --backend slurm"),
        ("no sbatch", good.clone(), vec!["--backend", "slurm"], "--backend slurm: cannot run sbatch"),
    ];
    for (what, text, extra, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("study.toml"), &text).unwrap();
        let mut c = Command::new(sweep_bin());
        c.arg("run").arg("study.toml").args(&extra).current_dir(dir.path()).env("SWEEP_IMPACT_BIN", fake_bin());
        if what == "no sbatch" {
            c.env("PATH", "/nonexistent");
        }
        let out = output(c, Duration::from_secs(30));
        let err = stderr_of(&out);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.lines().count(), 1, "{what}: one line: {err:?}");
        assert!(err.contains(expected), "{what}: expected {expected:?} in {err:?}");
        let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().flatten().map(|e| e.file_name()).collect();
        assert_eq!(left.len(), 1, "{what}: only the study file is left: {left:?}");
    }
}

#[test]
fn the_slurm_table_parses_with_its_defaults() {
    let good = spec_text("t", &[25.0], &[5], 100, 10, "");
    let plain = Spec::from_toml(Path::new("t.toml"), &good).unwrap();
    assert_eq!(plain.slurm, orchestrator::spec::SlurmSpec::default());
    assert_eq!((plain.slurm.poll_s, plain.slurm.lost_after_s), (10.0, 60.0));
    let full = format!(
        "{good}[slurm]\npartition = \"compute,debug\"\naccount = \"proj-42\"\ntime_limit_s = 7200\nmax_running = 8\nsbatch_args = [\"--qos=normal\", \"--mem-per-cpu=2G\"]\nsignal_before_s = 600\nmax_array_size = 500\nshared_dir = \"/scratch/me\"\npoll_s = 30\nlost_after_s = 120\n"
    );
    let s = Spec::from_toml(Path::new("t.toml"), &full).unwrap().slurm;
    assert_eq!(s.partition.as_deref(), Some("compute,debug"));
    assert_eq!(s.account.as_deref(), Some("proj-42"));
    assert_eq!((s.time_limit_s, s.max_running, s.signal_before_s, s.max_array_size), (Some(7200), Some(8), Some(600), Some(500)));
    assert_eq!(s.sbatch_args, vec!["--qos=normal".to_string(), "--mem-per-cpu=2G".to_string()]);
    assert_eq!(s.shared_dir.as_deref(), Some(Path::new("/scratch/me")));
    assert_eq!((s.poll_s, s.lost_after_s), (30.0, 120.0));
    // Not part of any identity: the same jobs with or without the table.
    let plan = |text: &str| {
        let st = Study::new(text);
        plan_hashes(&st)
    };
    assert_eq!(plan(&good), plan(&full));
}

/// `sweep worker --attempt N`: runs attempt N once, and not at all once superseded.
#[test]
fn a_worker_runs_an_attempt_at_most_once() {
    let study = Study::new(&spec_text("guard", &[25.0], &[5], 100, 10, ""));
    let d = study.dir.path();
    let target = d.join("t.dump");
    let made = Command::new(fake_bin()).args(["target", "--side", "20e-6", "--out"]).arg(&target).status().unwrap();
    assert!(made.success());
    let run = d.join("run");
    std::fs::create_dir_all(&run).unwrap();
    let task = |attempt: u32| {
        serde_json::json!({
            "kind": "run", "key": "k", "attempt": attempt, "resume": false, "created_ms": 0, "env": {},
            "argv": [fake_bin(), "run", "--target", target, "--np", "5", "--v", "25", "--steps", "10", "--out", run],
        })
    };
    std::fs::write(run.join("task.json"), task(2).to_string()).unwrap();
    let worker = |attempt: &str| {
        let mut c = study.sweep(&["worker", "--attempt", attempt, run.to_str().unwrap()]);
        c.env("FAKE_IMPACT_LEDGER", d.join("ledger"));
        output(c, Duration::from_secs(30))
    };
    let late = worker("1");
    assert_eq!(late.status.code(), Some(0));
    assert!(stderr_of(&late).contains("attempt 1 was superseded by attempt 2"), "{}", stderr_of(&late));
    assert!(!run.join("exit.json").exists() && study.ledger().lines.is_empty(), "nothing ran");

    let ran = worker("2");
    assert_eq!(ran.status.code(), Some(0), "{}", stderr_of(&ran));
    let exit: Value = serde_json::from_str(&std::fs::read_to_string(run.join("exit.json")).unwrap()).unwrap();
    assert_eq!((exit["attempt"].as_u64(), exit["exit_code"].as_i64()), (Some(2), Some(0)));
    assert_eq!(study.ledger().events("start").len(), 1);

    let twice = worker("2");
    assert!(stderr_of(&twice).contains("attempt 2 has already ended"), "{}", stderr_of(&twice));
    std::fs::remove_file(run.join("exit.json")).unwrap();
    let duplicate = worker("2");
    assert_eq!(duplicate.status.code(), Some(0));
    assert!(stderr_of(&duplicate).contains("attempt 2 was already started by another worker"), "{}", stderr_of(&duplicate));
    assert_eq!(study.ledger().events("start").len(), 1, "the engine ran once: {:?}", study.ledger().lines);
}
