//! Helpers: a temporary study directory, the `sweep` and `fake-impact` binaries, the fake's
//! ledger, and commands with deadlines.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The `sweep` binary under test.
pub fn sweep_bin() -> &'static str {
    env!("CARGO_BIN_EXE_sweep")
}

/// The fake engine.
pub fn fake_bin() -> &'static str {
    env!("CARGO_BIN_EXE_fake-impact")
}

/// A small study on the fake engine: `v` × `np`, one impact per cell plus `extra` (TOML appended).
pub fn spec_text(name: &str, v: &[f64], np: &[u32], steps: u64, every: u64, extra: &str) -> String {
    let vs: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
    let nps: Vec<String> = np.iter().map(|x| x.to_string()).collect();
    format!(
        r#"name = "{name}"
[target]
side_m = 20e-6
filling = 0.36
seed = 1
[run]
dt_s = 5e-11
steps = {steps}
checkpoint_every = {every}
seed = 1
max_attempts = 3
[grid]
v_m_s = [{}]
np = [{}]
shifts_m = [[0.0, 0.0], [2e-6, 0.0], [0.0, 2e-6]]
[fit]
bootstrap = 200
{extra}
"#,
        vs.join(", "),
        nps.join(", ")
    )
}

/// A temporary directory with a study file, a database path and the fake's ledger.
pub struct Study {
    pub dir: tempfile::TempDir,
    pub spec: PathBuf,
    pub db: PathBuf,
    pub env: BTreeMap<String, String>,
}

impl Study {
    pub fn new(text: &str) -> Study {
        let dir = tempfile::tempdir().expect("tempdir");
        let spec = dir.path().join("study.toml");
        std::fs::write(&spec, text).expect("write spec");
        let db = dir.path().join("res").join("study.sqlite");
        let mut env = BTreeMap::new();
        env.insert("FAKE_IMPACT_LEDGER".into(), dir.path().join("ledger").display().to_string());
        Study { dir, spec, db, env }
    }

    pub fn set(&mut self, k: &str, v: &str) -> &mut Study {
        self.env.insert(k.into(), v.into());
        self
    }

    pub fn unset(&mut self, k: &str) -> &mut Study {
        self.env.remove(k);
        self
    }

    /// A `sweep` command in the study directory with the fake engine.
    pub fn sweep(&self, args: &[&str]) -> Command {
        let mut c = Command::new(sweep_bin());
        c.args(args).current_dir(self.dir.path()).env("SWEEP_IMPACT_BIN", fake_bin());
        for k in [
            "FAKE_IMPACT_RUN_MS",
            "FAKE_IMPACT_FAIL_ONCE_NP",
            "FAKE_IMPACT_FAIL_ALWAYS_NP",
            "FAKE_IMPACT_BAD_NP",
            "FAKE_IMPACT_CRASH_ONCE_NP",
            "FAKE_IMPACT_COMPAT",
            "FAKE_IMPACT_NOISE",
            "FAKE_IMPACT_REANALYSIS_SCALE",
            "FAKE_IMPACT_TARGET_FAIL",
            "FAKE_IMPACT_TARGET_COORDINATION",
        ] {
            c.env_remove(k);
        }
        c.envs(&self.env);
        c
    }

    /// `sweep run` on the study with `--db` and the given extra arguments.
    pub fn run(&self, extra: &[&str]) -> Output {
        let db = self.db.display().to_string();
        let spec = self.spec.display().to_string();
        let mut args = vec!["run", spec.as_str(), "--db", db.as_str(), "--no-plot"];
        args.extend_from_slice(extra);
        output(self.sweep(&args), Duration::from_secs(90))
    }

    /// `sweep status --json`.
    pub fn status(&self) -> serde_json::Value {
        let db = self.db.display().to_string();
        let out = output(self.sweep(&["status", "--db", &db, "--json"]), Duration::from_secs(30));
        assert!(out.status.success(), "status failed: {}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("status JSON")
    }

    pub fn ledger(&self) -> Ledger {
        Ledger::read(&self.dir.path().join("ledger"))
    }

    /// Rows of a query on the study's database (via the library).
    pub fn query_i64(&self, sql: &str) -> Vec<(String, i64)> {
        let db = self.db.clone();
        let sql = sql.to_string();
        tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(async move {
            let store = orchestrator::store::Store::open(&db).await.expect("open db");
            let rows: Vec<(String, i64)> = sqlx::query_as(&sql).fetch_all(store.pool()).await.expect("query");
            store.close().await;
            rows
        })
    }
}

/// Runs a command to completion within `limit` (killed and failed otherwise). Output is read
/// while the command runs (a full pipe would otherwise stall it).
pub fn output(mut c: Command, limit: Duration) -> Output {
    c.stdout(Stdio::piped()).stderr(Stdio::piped());
    let child = c.spawn().expect("spawn");
    wait_output(child, limit)
}

pub fn wait_output(child: Child, limit: Duration) -> Output {
    let pid = child.id();
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let _ = tx.send(child.wait_with_output());
    });
    match rx.recv_timeout(limit) {
        Ok(out) => out.expect("output"),
        Err(_) => {
            orchestrator::procs::signal(pid, nix::sys::signal::Signal::SIGKILL);
            let out = rx.recv().expect("output after kill").expect("output");
            panic!("command did not finish within {limit:?}; stderr: {}", String::from_utf8_lossy(&out.stderr));
        }
    }
}

/// Polls `cond` until true or the deadline passes.
pub fn wait_until(limit: Duration, mut cond: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < limit {
        if cond() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}

/// The fake engine's ledger: one line per event, keyed by run directory name (= job hash).
#[derive(Debug, Default)]
pub struct Ledger {
    pub lines: Vec<String>,
}

impl Ledger {
    pub fn read(path: &Path) -> Ledger {
        let text = std::fs::read_to_string(path).unwrap_or_default();
        Ledger { lines: text.lines().map(str::to_string).collect() }
    }

    /// Lines of one kind ("start", "done", …) as (job, rest).
    pub fn events(&self, kind: &str) -> Vec<(String, String)> {
        self.lines
            .iter()
            .filter_map(|l| {
                let mut it = l.splitn(3, ' ');
                (it.next()? == kind).then(|| (it.next().unwrap_or("").to_string(), it.next().unwrap_or("").to_string()))
            })
            .collect()
    }

    /// How many times each job completed.
    pub fn done_counts(&self) -> HashMap<String, usize> {
        let mut m = HashMap::new();
        for (job, _) in self.events("done") {
            *m.entry(job).or_default() += 1;
        }
        m
    }

    /// Jobs started and not (yet) done, interrupted or failed since their last start.
    pub fn in_progress(&self) -> usize {
        let mut open: HashMap<String, bool> = HashMap::new();
        for l in &self.lines {
            let mut it = l.split(' ');
            let (Some(kind), Some(job)) = (it.next(), it.next()) else { continue };
            match kind {
                "start" => {
                    open.insert(job.to_string(), true);
                }
                "done" | "interrupted" | "fail" | "crash" => {
                    open.insert(job.to_string(), false);
                }
                _ => {}
            }
        }
        open.values().filter(|v| **v).count()
    }
}

/// Job hashes of a study, in grid order (`sweep plan --json`).
pub fn plan_hashes(study: &Study) -> Vec<String> {
    let out = output(study.sweep(&["plan", &study.spec.display().to_string(), "--json"]), Duration::from_secs(30));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["jobs"].as_array().unwrap().iter().map(|j| j["job"].as_str().unwrap().to_string()).collect()
}

/// Processes whose command line contains `needle` (to check that nothing is left running).
pub fn processes_with(needle: &str) -> Vec<u32> {
    let mut pids = Vec::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        let Ok(pid) = e.file_name().to_string_lossy().parse::<u32>() else { continue };
        let Ok(cmd) = std::fs::read(format!("/proc/{pid}/cmdline")) else { continue };
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
        let zombie = stat.rsplit_once(')').is_some_and(|(_, r)| r.trim_start().starts_with('Z'));
        if !zombie && String::from_utf8_lossy(&cmd).replace('\0', " ").contains(needle) {
            pids.push(pid);
        }
    }
    pids
}
