//! Local backend: N worker processes on this machine.
//!
//! Each task runs as `sweep worker DIR --watch-stdin`, in a process group of its own (so a
//! Ctrl-C in the terminal reaches only the orchestrator, which then stops the workers in order),
//! with its standard input a pipe from the orchestrator. When the orchestrator dies, even by
//! SIGKILL, the pipe closes and the worker sends SIGTERM to the engine, which writes a checkpoint
//! and exits 75; the worker records that in `exit.json`. The next `sweep run` then resumes.

use super::{Backend, Event, Task};
use orchestrator::procs;
use orchestrator::rundir::{ExitRecord, RunDir};
use std::collections::HashMap;
use std::os::unix::process::ExitStatusExt;
use std::path::PathBuf;
use std::process::Stdio;
use std::time::Duration;
use tokio::process::{ChildStdin, Command};
use tokio::task::JoinSet;

/// How long a stale worker or engine gets to write its checkpoint before SIGKILL.
const STALE_GRACE: Duration = Duration::from_secs(120);

struct Running {
    pid: u32,
    /// Held open for the worker's lifetime: closing it tells the worker we are gone.
    _stdin: Option<ChildStdin>,
}

/// Worker processes on this machine.
pub struct LocalBackend {
    sweep_exe: PathBuf,
    capacity: usize,
    running: HashMap<String, Running>,
    joins: JoinSet<Event>,
}

impl LocalBackend {
    /// A backend running up to `capacity` workers, each `sweep_exe worker …`.
    pub fn new(sweep_exe: PathBuf, capacity: usize) -> LocalBackend {
        LocalBackend { sweep_exe, capacity, running: HashMap::new(), joins: JoinSet::new() }
    }
}

impl Backend for LocalBackend {
    fn name(&self) -> &'static str {
        "local"
    }

    fn capacity(&self) -> usize {
        self.capacity
    }

    fn in_flight(&self) -> usize {
        self.running.len()
    }

    async fn launch(&mut self, task: Task) -> anyhow::Result<()> {
        use anyhow::Context;
        let log = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(task.dir.dir.join("worker.log"))
            .with_context(|| format!("cannot write {}", task.dir.dir.display()))?;
        let mut child = Command::new(&self.sweep_exe)
            .arg("worker")
            .arg(&task.dir.dir)
            .arg("--watch-stdin")
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::from(log))
            .process_group(0)
            .spawn()
            .with_context(|| format!("cannot start {} worker", self.sweep_exe.display()))?;
        let pid = child.id().unwrap_or(0);
        let stdin = child.stdin.take();
        self.running.insert(task.key.clone(), Running { pid, _stdin: stdin });
        self.joins.spawn(async move {
            let status = child.wait().await;
            let record = task.dir.exit_record(task.attempt).unwrap_or_else(|| {
                // The worker died without an exit record (killed itself, or could not start).
                let (code, signal) = match &status {
                    Ok(s) => (s.code(), s.signal()),
                    Err(_) => (None, None),
                };
                ExitRecord {
                    attempt: task.attempt,
                    exit_code: code.filter(|c| *c != 0).or(Some(1)),
                    signal,
                    resumed: false,
                    started_ms: 0,
                    ended_ms: orchestrator::now_ms(),
                    note: Some(format!("worker ended without an exit record ({})", match status {
                        Ok(s) => s.to_string(),
                        Err(e) => e.to_string(),
                    })),
                }
            });
            Event { key: task.key, record, lost: false }
        });
        Ok(())
    }

    async fn flush(&mut self) -> anyhow::Result<()> {
        Ok(())
    }

    async fn next_event(&mut self) -> Option<Event> {
        let joined = self.joins.join_next().await?;
        match joined {
            Ok(ev) => {
                self.running.remove(&ev.key);
                Some(ev)
            }
            Err(e) => {
                // A panicked wait task: cannot happen short of a bug; report the first key lost.
                let key = self.running.keys().next().cloned()?;
                self.running.remove(&key);
                Some(Event {
                    key,
                    record: ExitRecord {
                        attempt: 0,
                        exit_code: Some(1),
                        signal: None,
                        resumed: false,
                        started_ms: 0,
                        ended_ms: orchestrator::now_ms(),
                        note: Some(format!("lost track of the worker: {e}")),
                    },
                    lost: false,
                })
            }
        }
    }

    fn interrupt_all(&mut self) {
        for r in self.running.values() {
            procs::signal(r.pid, procs::Sig::SIGTERM);
        }
    }

    fn kill_all(&mut self) {
        for r in self.running.values() {
            procs::signal_group(r.pid, procs::Sig::SIGKILL);
        }
    }

    async fn stop_stale(&self, dir: &RunDir) {
        stop_local_stale(dir).await;
    }
}

/// Stops a worker and engine of an earlier orchestrator still working in `dir` on this machine
/// (found through its heartbeat): SIGTERM so that the engine checkpoints, SIGKILL after a grace.
pub async fn stop_local_stale(dir: &RunDir) {
    let Some(hb) = dir.read_heartbeat() else { return };
    if hb.host != procs::hostname() {
        // Another machine's worker (shared filesystem): not ours to signal.
        return;
    }
    let marker = dir.dir.display().to_string();
    if procs::alive(hb.worker_pid, Some(&marker)) {
        // The worker forwards SIGTERM to the engine and writes exit.json once it has ended.
        procs::terminate(hb.worker_pid, Some(&marker), STALE_GRACE).await;
    }
    if let Some(engine) = hb.engine_pid {
        // An engine whose worker was killed runs on as an orphan; stop it the same way.
        procs::terminate(engine, Some(&marker), STALE_GRACE).await;
    }
}
