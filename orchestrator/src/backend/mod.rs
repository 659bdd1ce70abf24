//! Where tasks run. A backend starts workers (`sweep worker DIR`) for prepared run directories
//! and reports when they end; it never touches the database, and the outcome of a task is always
//! read from its run directory (`exit.json`, `result.json`), so every backend shares one worker
//! path and one ingestion path.
//!
//! - [`local::LocalBackend`]: worker processes on this machine, each in its own process group,
//!   watching a pipe from the orchestrator so that they checkpoint and stop when it dies.
//! - [`slurm::SlurmBackend`]: `launch` queues tasks, `flush` submits them as one
//!   `sbatch --array=0-(M-1)%K` job array over a manifest, `next_event` polls the run directories
//!   for exit records (the files decide, not `squeue`; squeue only tells that a task without one
//!   is lost), `interrupt_all` cancels the pending tasks and sends SIGTERM to the running
//!   workers, and `stop_stale` cancels a task recorded by an earlier orchestrator.

pub mod local;
pub mod slurm;

use orchestrator::rundir::{ExitRecord, RunDir};
use std::future::Future;

/// A prepared run directory (its `task.json` written) to be run by a worker.
#[derive(Debug, Clone)]
pub struct Task {
    /// Job or target identity.
    pub key: String,
    /// The run directory.
    pub dir: RunDir,
    /// Attempt number (echoed by the worker's exit record).
    pub attempt: u32,
}

/// A task ended: its exit record, as written by the worker (or reconstructed by the backend
/// when the worker died without writing one).
#[derive(Debug, Clone)]
pub struct Event {
    /// Job or target identity.
    pub key: String,
    /// How it ended.
    pub record: ExitRecord,
    /// The backend lost the task: it stopped without an exit record (e.g. a SLURM task
    /// cancelled while pending); the record is reconstructed.
    pub lost: bool,
}

/// The interface every backend implements (static dispatch; see [`AnyBackend`]).
pub trait Backend {
    /// Name stored with each attempt ("local", "slurm").
    fn name(&self) -> &'static str;
    /// Tasks that may be in flight at once.
    fn capacity(&self) -> usize;
    /// Tasks launched and not yet reported.
    fn in_flight(&self) -> usize;
    /// Starts (or queues, for batching backends) a task.
    fn launch(&mut self, task: Task) -> impl Future<Output = anyhow::Result<()>>;
    /// Submits queued tasks; a no-op for backends that start tasks in `launch`.
    fn flush(&mut self) -> impl Future<Output = anyhow::Result<()>>;
    /// Waits for the next task to end; `None` when nothing is in flight. Cancel-safe.
    fn next_event(&mut self) -> impl Future<Output = Option<Event>>;
    /// Asks every task to checkpoint and stop (SIGTERM to the workers).
    fn interrupt_all(&mut self);
    /// Ends every task now (SIGKILL), for a second interrupt.
    fn kill_all(&mut self);
    /// Makes sure no process of an earlier orchestrator still works in `dir` (a heartbeat left
    /// behind): asks it to checkpoint and stop, and waits for it.
    fn stop_stale(&self, dir: &RunDir) -> impl Future<Output = ()>;
}

/// The backends, for selection at run time.
pub enum AnyBackend {
    /// Local worker processes.
    Local(local::LocalBackend),
    /// SLURM job arrays.
    Slurm(Box<slurm::SlurmBackend>),
}

impl Backend for AnyBackend {
    fn name(&self) -> &'static str {
        match self {
            AnyBackend::Local(b) => b.name(),
            AnyBackend::Slurm(b) => b.name(),
        }
    }
    fn capacity(&self) -> usize {
        match self {
            AnyBackend::Local(b) => b.capacity(),
            AnyBackend::Slurm(b) => b.capacity(),
        }
    }
    fn in_flight(&self) -> usize {
        match self {
            AnyBackend::Local(b) => b.in_flight(),
            AnyBackend::Slurm(b) => b.in_flight(),
        }
    }
    async fn launch(&mut self, task: Task) -> anyhow::Result<()> {
        match self {
            AnyBackend::Local(b) => b.launch(task).await,
            AnyBackend::Slurm(b) => b.launch(task).await,
        }
    }
    async fn flush(&mut self) -> anyhow::Result<()> {
        match self {
            AnyBackend::Local(b) => b.flush().await,
            AnyBackend::Slurm(b) => b.flush().await,
        }
    }
    async fn next_event(&mut self) -> Option<Event> {
        match self {
            AnyBackend::Local(b) => b.next_event().await,
            AnyBackend::Slurm(b) => b.next_event().await,
        }
    }
    fn interrupt_all(&mut self) {
        match self {
            AnyBackend::Local(b) => b.interrupt_all(),
            AnyBackend::Slurm(b) => b.interrupt_all(),
        }
    }
    fn kill_all(&mut self) {
        match self {
            AnyBackend::Local(b) => b.kill_all(),
            AnyBackend::Slurm(b) => b.kill_all(),
        }
    }
    async fn stop_stale(&self, dir: &RunDir) {
        match self {
            // A run directory may name a SLURM task from an earlier `--backend slurm` run.
            AnyBackend::Local(b) => {
                slurm::cancel_stale(dir).await;
                b.stop_stale(dir).await
            }
            AnyBackend::Slurm(b) => b.stop_stale(dir).await,
        }
    }
}
