//! The run directory: the only channel between the orchestrator and a worker.
//!
//! Workers never open the database. The orchestrator writes `task.json` (what to run), the worker
//! (`sweep worker DIR`, on any backend) keeps `worker.json` fresh while the engine runs and writes
//! `exit.json` when it ends, the engine writes its checkpoints, logs and `result.json`. Every file
//! that another process reads is written atomically (temporary name, then rename), so a reader
//! sees either the old or the new file, never half of one. The files decide the outcome: the
//! orchestrator ingests them after the worker exits, or at start-up after a crash.

use serde::{Deserialize, Serialize, de::DeserializeOwned};
use std::collections::BTreeMap;
use std::io;
use std::path::{Path, PathBuf};

/// What to run; written by the orchestrator before each attempt.
pub const TASK_FILE: &str = "task.json";
/// Liveness of the worker; rewritten by the worker every few seconds.
pub const HEARTBEAT_FILE: &str = "worker.json";
/// How the attempt ended; written once by the worker.
pub const EXIT_FILE: &str = "exit.json";
/// The engine's observables (interfaces.md).
pub const RESULT_FILE: &str = "result.json";
/// The engine's standard output, appended by every attempt.
pub const STDOUT_FILE: &str = "engine.stdout";
/// The engine's standard error (progress lines, errors), appended by every attempt.
pub const STDERR_FILE: &str = "engine.stderr";

/// What a task produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TaskKind {
    /// `impact run`: one impact.
    Run,
    /// `impact target`: a target for the cache.
    Target,
}

/// `task.json`: one attempt of one job, fully resolved (the worker needs nothing else).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TaskFile {
    /// Run or target.
    pub kind: TaskKind,
    /// Job or target identity.
    pub key: String,
    /// Attempt number (1, 2, …); echoed in the heartbeat and exit record.
    pub attempt: u32,
    /// The engine command line (program first).
    pub argv: Vec<String>,
    /// Environment added to the worker's (e.g. `RAYON_NUM_THREADS`).
    pub env: BTreeMap<String, String>,
    /// Whether `argv` continues from a checkpoint.
    pub resume: bool,
    /// When the orchestrator wrote it (ms since the epoch).
    pub created_ms: i64,
}

/// `worker.json`: the worker is alive and runs the engine as `engine_pid`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Heartbeat {
    /// Attempt being run.
    pub attempt: u32,
    /// Process id of the worker (also its process group).
    pub worker_pid: u32,
    /// Process id of the engine, once started.
    pub engine_pid: Option<u32>,
    /// Host name of the worker.
    pub host: String,
    /// When the attempt started (ms).
    pub started_ms: i64,
    /// Last refresh (ms).
    pub heartbeat_ms: i64,
}

/// `exit.json`: how an attempt ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExitRecord {
    /// Attempt this record belongs to.
    pub attempt: u32,
    /// Exit status of the engine, if it exited.
    pub exit_code: Option<i32>,
    /// Signal that ended the engine, if it was killed.
    pub signal: Option<i32>,
    /// Whether the attempt resumed from a checkpoint.
    pub resumed: bool,
    /// When the engine started (ms).
    pub started_ms: i64,
    /// When it ended (ms).
    pub ended_ms: i64,
    /// Why the worker stopped the engine, or could not start it.
    pub note: Option<String>,
}

/// What an exit means for the job (interfaces.md exit statuses).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitClass {
    /// 0: the outputs are complete.
    Success,
    /// 2: the engine rejected its input; retrying cannot help.
    BadInput,
    /// 75: stopped by SIGTERM/SIGUSR1 after writing a checkpoint; continue with `--resume`.
    Interrupted,
    /// 1, any other status, or killed by a signal: worth another attempt.
    Retryable,
}

impl ExitRecord {
    /// Classifies the exit.
    pub fn class(&self) -> ExitClass {
        match self.exit_code {
            Some(0) => ExitClass::Success,
            Some(2) => ExitClass::BadInput,
            Some(75) => ExitClass::Interrupted,
            _ => ExitClass::Retryable,
        }
    }

    /// A short human description ("exit 1", "killed by signal 9").
    pub fn describe(&self) -> String {
        let base = match (self.exit_code, self.signal) {
            (Some(c), _) => format!("exit {c}"),
            (None, Some(s)) => format!("killed by signal {s}"),
            (None, None) => "did not start".to_string(),
        };
        match &self.note {
            Some(n) => format!("{base} ({n})"),
            None => base,
        }
    }
}

/// Writes JSON atomically: a temporary file in the same directory, flushed, then renamed.
pub fn write_json_atomic<T: Serialize>(path: &Path, value: &T) -> io::Result<()> {
    let text = serde_json::to_vec_pretty(value).map_err(io::Error::other)?;
    write_atomic(path, &text)
}

/// Writes bytes atomically (temporary name in the same directory, then rename).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    use std::io::Write;
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("file");
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// Reads a JSON file; `Ok(None)` if it does not exist or cannot be parsed (a file from another
/// version, or one left by a crash before the atomic writers were used, is treated as absent).
pub fn read_json<T: DeserializeOwned>(path: &Path) -> io::Result<Option<T>> {
    match std::fs::read(path) {
        Ok(bytes) => Ok(serde_json::from_slice(&bytes).ok()),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(e),
    }
}

/// Whether the engine left a checkpoint in `dir`: any entry whose name starts with
/// `checkpoint` (a file, or a non-empty directory such as `checkpoints/`).
pub fn has_checkpoint(dir: &Path) -> bool {
    let Ok(entries) = std::fs::read_dir(dir) else { return false };
    entries.flatten().any(|e| {
        let name = e.file_name();
        let Some(name) = name.to_str() else { return false };
        if !name.starts_with("checkpoint") || name.contains(".tmp") {
            return false;
        }
        match e.file_type() {
            Ok(t) if t.is_dir() => std::fs::read_dir(e.path()).map(|mut d| d.next().is_some()).unwrap_or(false),
            Ok(_) => e.metadata().map(|m| m.len() > 0).unwrap_or(false),
            Err(_) => false,
        }
    })
}

/// How far a running attempt has come, read from the engine's checkpoints (one every
/// `--checkpoint-every` steps, named by their step: `engine::io::checkpoint::list_checkpoints`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttemptProgress {
    /// Step of the newest checkpoint.
    pub checkpoint_step: u64,
    /// When it was written (ms since the epoch).
    pub checkpoint_ms: i64,
    /// Steps per second between the two newest checkpoints, where this attempt wrote both (a
    /// checkpoint of an earlier attempt would count the pause between them).
    pub steps_per_s: Option<f64>,
}

fn modified_ms(path: &Path) -> Option<i64> {
    let t = path.metadata().ok()?.modified().ok()?;
    i64::try_from(t.duration_since(std::time::UNIX_EPOCH).ok()?.as_millis()).ok()
}

/// Paths of the files of one run directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunDir {
    /// The directory.
    pub dir: PathBuf,
}

impl RunDir {
    /// Wraps a directory path.
    pub fn new(dir: impl Into<PathBuf>) -> RunDir {
        RunDir { dir: dir.into() }
    }
    /// `task.json`.
    pub fn task(&self) -> PathBuf {
        self.dir.join(TASK_FILE)
    }
    /// `worker.json`.
    pub fn heartbeat(&self) -> PathBuf {
        self.dir.join(HEARTBEAT_FILE)
    }
    /// `exit.json`.
    pub fn exit(&self) -> PathBuf {
        self.dir.join(EXIT_FILE)
    }
    /// `result.json`.
    pub fn result(&self) -> PathBuf {
        self.dir.join(RESULT_FILE)
    }
    /// Reads `exit.json` if it belongs to `attempt`.
    pub fn exit_record(&self, attempt: u32) -> Option<ExitRecord> {
        read_json::<ExitRecord>(&self.exit()).ok().flatten().filter(|r| r.attempt == attempt)
    }
    /// Reads `worker.json`.
    pub fn read_heartbeat(&self) -> Option<Heartbeat> {
        read_json::<Heartbeat>(&self.heartbeat()).ok().flatten()
    }
    /// The progress of the attempt that `worker.json` describes; `None` before its engine wrote
    /// a checkpoint or without a heartbeat.
    pub fn progress(&self) -> Option<AttemptProgress> {
        let started_ms = self.read_heartbeat()?.started_ms;
        let checkpoints = engine::io::checkpoint::list_checkpoints(&self.dir);
        let (step, path) = checkpoints.first()?;
        let checkpoint_ms = modified_ms(path)?;
        let steps_per_s = checkpoints.get(1).and_then(|(before, before_path)| {
            let before_ms = modified_ms(before_path)?;
            (before_ms >= started_ms && checkpoint_ms > before_ms && step > before)
                .then(|| (step - before) as f64 / ((checkpoint_ms - before_ms) as f64 / 1e3))
        });
        Some(AttemptProgress { checkpoint_step: *step, checkpoint_ms, steps_per_s })
    }
    /// Removes the previous attempt's worker files before a new attempt starts.
    pub fn clear_attempt_files(&self) -> io::Result<()> {
        for p in [self.exit(), self.heartbeat()] {
            match std::fs::remove_file(&p) {
                Ok(()) => {}
                Err(e) if e.kind() == io::ErrorKind::NotFound => {}
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, UNIX_EPOCH};

    fn heartbeat(dir: &RunDir, started_ms: i64) {
        let h = Heartbeat { attempt: 2, worker_pid: 1, engine_pid: Some(2), host: "h".into(), started_ms, heartbeat_ms: started_ms };
        write_json_atomic(&dir.heartbeat(), &h).unwrap();
    }

    fn checkpoint(dir: &RunDir, step: u64, written_ms: u64) {
        let path = engine::io::checkpoint::checkpoint_path(&dir.dir, step);
        let f = std::fs::File::create(&path).unwrap();
        f.set_modified(UNIX_EPOCH + Duration::from_millis(written_ms)).unwrap();
    }

    /// The newest checkpoint's step, and the rate between the two newest where this attempt
    /// wrote both: 20,000 steps in 200 s are 100 steps/s; a checkpoint of the attempt before
    /// (written before this one started) gives no rate.
    #[test]
    fn progress_reads_the_newest_checkpoints_of_this_attempt() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = RunDir::new(tmp.path());
        assert_eq!(dir.progress(), None, "no heartbeat, no checkpoint");
        heartbeat(&dir, 1_000_000);
        assert_eq!(dir.progress(), None, "no checkpoint yet");
        checkpoint(&dir, 280_000, 900_000);
        checkpoint(&dir, 300_000, 1_100_000);
        let p = dir.progress().unwrap();
        assert_eq!((p.checkpoint_step, p.checkpoint_ms, p.steps_per_s), (300_000, 1_100_000, None), "280000 is the earlier attempt's");
        checkpoint(&dir, 320_000, 1_300_000);
        let p = dir.progress().unwrap();
        assert_eq!((p.checkpoint_step, p.steps_per_s), (320_000, Some(100.0)));
    }
}
