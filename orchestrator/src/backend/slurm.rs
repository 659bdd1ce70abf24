//! SLURM backend: the pending jobs as job arrays, one `sweep worker` per array task.
//!
//! - `launch` only queues a task; `flush` submits the queued tasks as one dense array
//!   `sbatch --array=0-(M-1)%K` over a manifest written for that submission
//!   (`slurm/<tag>/manifest.tsv`, line i = "ATTEMPT<TAB>RUN_DIR" of task i). The batch script
//!   `exec`s `sweep worker --attempt N DIR`, the same worker as the local backend, so the worker
//!   *is* the batch shell: `--signal=B:USR1@T` and scancel's SIGTERM reach it directly and it
//!   forwards them to the engine, which checkpoints and exits 75.
//! - Each run directory gets `slurm.json` (array job id, task index, attempt, log file) once the
//!   array is submitted: a later `sweep run` re-attaches to tasks still queued or running, and
//!   `sweep status` counts them.
//! - The files decide the outcome: `next_event` reports a task when its `exit.json` appears.
//!   `squeue` is only asked whether SLURM still has a task; one that SLURM no longer runs
//!   (a pending task cancelled with scancel leaves no record at all, a node failure, a kill at
//!   the time limit) and that left no exit record within `lost_after` is reported lost. The
//!   runner then resubmits it, within the retry budget, in a new dense array. `sacct` is not used
//!   (many clusters have no accounting for users).
//! - The worker's `--attempt` guard makes a task that SLURM starts late or twice harmless: it runs
//!   only if `task.json` is still its attempt and no other worker has claimed that attempt.

pub mod parse;

use super::{Backend, Event, Task};
use anyhow::Context;
use orchestrator::InputError;
use orchestrator::now_ms;
use orchestrator::rundir::{self, ExitRecord, RunDir, TaskFile};
use parse::{SQUEUE_FORMAT, SqueueRow, Tasks};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};
use std::path::{Path, PathBuf};
use std::process::Output;
use std::time::Duration;
use tokio::time::Instant;

/// The per-directory record of the SLURM task running an attempt.
pub const SLURM_FILE: &str = "slurm.json";

/// Tasks per array when neither the study nor the cluster says otherwise (SLURM's default
/// `MaxArraySize` is 1001: indices 0..=1000).
pub const DEFAULT_MAX_ARRAY_SIZE: u32 = 1000;

/// Longest wait for one SLURM client command.
const COMMAND_TIMEOUT: Duration = Duration::from_secs(120);

/// How long a stale task (of an orchestrator that is gone) gets to checkpoint after scancel.
const STALE_GRACE: Duration = Duration::from_secs(180);

/// The resolved settings of the SLURM backend.
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmSettings {
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `--time` (s, whole minutes).
    pub time_limit_s: Option<u64>,
    /// `%K` of `--array`.
    pub max_running: Option<u32>,
    /// Further sbatch arguments.
    pub sbatch_args: Vec<String>,
    /// `--signal=B:USR1@T` (s); 0: no signal.
    pub signal_before_s: u64,
    /// Tasks per array, and the most tasks in the queue at once.
    pub max_array_size: u32,
    /// Interval between looks at the run directories (squeue: at most twice per `lost_after`).
    pub poll: Duration,
    /// How long a task may be gone from squeue without an exit record before it is lost.
    pub lost_after: Duration,
    /// `--job-name` of every array (`sweep-<study>`).
    pub job_name: String,
}

/// `slurm.json` in a run directory: which array task runs which attempt.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct SlurmRef {
    /// The array's job id (`%A` of sbatch, `SLURM_ARRAY_JOB_ID`).
    pub array_job_id: u64,
    /// The task's index in the array (`SLURM_ARRAY_TASK_ID`).
    pub task_index: u32,
    /// The attempt the task runs.
    pub attempt: u32,
    /// The submission directory (manifest, batch script, logs).
    pub submission: PathBuf,
    /// The task's SLURM output file.
    pub log: PathBuf,
    /// When the array was submitted (ms).
    pub submitted_ms: i64,
}

impl SlurmRef {
    /// `ARRAY_INDEX`, as squeue and scancel name the task.
    pub fn id(&self) -> String {
        format!("{}_{}", self.array_job_id, self.task_index)
    }
}

/// The SLURM task recorded in a run directory, if any.
pub fn read_ref(dir: &RunDir) -> Option<SlurmRef> {
    rundir::read_json::<SlurmRef>(&dir.dir.join(SLURM_FILE)).ok().flatten()
}

/// Single-quotes a string for sh.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// The batch script of one submission: task i runs `sweep worker` on line i+1 of the manifest.
pub fn batch_script(sweep_exe: &Path, manifest: &Path) -> String {
    format!(
        r#"#!/bin/sh
# Written by `sweep run --backend slurm` for one job array. Array task i runs the worker on line
# i+1 of the manifest ("ATTEMPT<TAB>RUN_DIR"): the same `sweep worker` as the local backend.
# `exec` makes the worker the batch shell itself, so --signal=B:USR1 (time limit) and the SIGTERM
# of scancel or preemption reach it directly; it forwards them to the engine, which writes its
# checkpoint and exits 75, and the orchestrator resubmits the job with --resume.
manifest={manifest}
line=$(sed -n "$((SLURM_ARRAY_TASK_ID + 1))p" "$manifest")
attempt=$(printf '%s\n' "$line" | cut -f1)
dir=$(printf '%s\n' "$line" | cut -f2-)
if [ -z "$line" ] || [ ! -d "$dir" ]; then
  echo "sweep: task ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}}: run directory '$dir' (line $((SLURM_ARRAY_TASK_ID + 1)) of $manifest) is not visible on $(hostname); run directories must be on a filesystem shared with the submit node" >&2
  exit 3
fi
echo "sweep: task ${{SLURM_ARRAY_JOB_ID}}_${{SLURM_ARRAY_TASK_ID}} on $(hostname) (restart ${{SLURM_RESTART_COUNT:-0}}): attempt $attempt in $dir"
exec {sweep} worker --attempt "$attempt" "$dir" 2>>"$dir/worker.log"
"#,
        manifest = sh_quote(&manifest.display().to_string()),
        sweep = sh_quote(&sweep_exe.display().to_string()),
    )
}

/// The sbatch options every submission (and the start-up check) shares.
pub fn common_options(s: &SlurmSettings, cpus: u32) -> Vec<String> {
    let mut v = vec![format!("--job-name={}", s.job_name), format!("--cpus-per-task={cpus}"), "--no-requeue".to_string()];
    if let Some(p) = &s.partition {
        v.push(format!("--partition={p}"));
    }
    if let Some(a) = &s.account {
        v.push(format!("--account={a}"));
    }
    if let Some(t) = s.time_limit_s {
        v.push(format!("--time={}", parse::time_spec(t)));
    }
    if s.signal_before_s > 0 {
        v.push(format!("--signal=B:USR1@{}", s.signal_before_s));
    }
    v.extend(s.sbatch_args.iter().cloned());
    v
}

/// The sbatch arguments submitting `count` tasks of `script` from the submission directory.
pub fn submit_args(s: &SlurmSettings, cpus: u32, count: usize, sub_dir: &Path, script: &Path) -> Vec<String> {
    let mut v = vec![
        "--parsable".to_string(),
        format!("--array={}", parse::array_spec(count, s.max_running)),
        format!("--chdir={}", sub_dir.display()),
        // Missing output directories make a task fail to launch: the logs/ dir exists before.
        format!("--output={}", sub_dir.join("logs").join("%A_%a.out").display()),
        // A task's log survives a requeue by SLURM (it would be truncated otherwise).
        "--open-mode=append".to_string(),
    ];
    v.extend(common_options(s, cpus));
    v.push(script.display().to_string());
    v
}

/// Runs a SLURM client command with a deadline.
async fn run(program: &str, args: &[String]) -> std::io::Result<Output> {
    let fut = tokio::process::Command::new(program).args(args).kill_on_drop(true).output();
    match tokio::time::timeout(COMMAND_TIMEOUT, fut).await {
        Ok(r) => r,
        Err(_) => Err(std::io::Error::new(std::io::ErrorKind::TimedOut, format!("{program}: no answer within {COMMAND_TIMEOUT:?}"))),
    }
}

/// `scancel ARGS`, waiting for it; its status proves nothing (0 even for unknown jobs).
fn scancel_now(args: &[String]) {
    let _ = std::process::Command::new("scancel")
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .status();
}

/// What SLURM says about the tasks of `arrays`: `None` if squeue could not be asked (the
/// controller is unreachable: nothing can be concluded), else the task states by
/// (array job id, task index). Tasks it does not list are absent from the map.
pub async fn squeue(arrays: &BTreeSet<u64>) -> Option<HashMap<(u64, u32), SqueueRow>> {
    if arrays.is_empty() {
        return Some(HashMap::new());
    }
    let ids: Vec<String> = arrays.iter().map(u64::to_string).collect();
    let args = vec!["-h".into(), "-r".into(), "-t".into(), "all".into(), "-o".into(), SQUEUE_FORMAT.into(), "-j".into(), ids.join(",")];
    let out = run("squeue", &args).await.ok()?;
    let stderr = String::from_utf8_lossy(&out.stderr);
    if !out.status.success() {
        return parse::squeue_says_unknown(&stderr).then(HashMap::new);
    }
    let rows = parse::parse_squeue(&String::from_utf8_lossy(&out.stdout), SQUEUE_FORMAT).ok()?;
    let mut map = HashMap::new();
    for r in rows {
        match &r.tasks {
            Tasks::One(i) => {
                map.insert((r.array_job_id, *i), r.clone());
            }
            Tasks::Set(set) => {
                for i in set {
                    map.insert((r.array_job_id, *i), r.clone());
                }
            }
            // The record of tasks not listed one by one says nothing about a particular task.
            Tasks::Unlisted => {}
        }
    }
    Some(map)
}

/// Checks at start-up, before anything is created, that the cluster takes our submissions:
/// sbatch is there, `sbatch --test-only` accepts the options (partition, account, time limit,
/// extra arguments), and the array size fits the cluster's `MaxArraySize`.
pub fn check_cluster(s: &mut SlurmSettings, cpus: u32, explicit_max_array: bool) -> Result<(), InputError> {
    let opt = InputError::Option;
    match std::process::Command::new("sbatch").arg("--version").output() {
        Ok(o) if o.status.success() => {}
        Ok(o) => {
            return Err(opt(format!("--backend slurm: `sbatch --version` failed: {}", parse::sbatch_error(&String::from_utf8_lossy(&o.stderr)))));
        }
        Err(e) => {
            return Err(opt(format!(
                "--backend slurm: cannot run sbatch ({e}); SLURM's commands must be on PATH (and SLURM_CONF set if the cluster needs it)"
            )));
        }
    }
    if let Ok(o) = std::process::Command::new("scontrol").args(["show", "config"]).output() {
        if let Some(max) = o.status.success().then(|| parse::parse_max_array_size(&String::from_utf8_lossy(&o.stdout))).flatten() {
            if explicit_max_array && s.max_array_size > max {
                return Err(opt(format!(
                    "slurm.max_array_size = {}: larger than the cluster's MaxArraySize = {max} (array indices must stay below it)",
                    s.max_array_size
                )));
            }
            s.max_array_size = s.max_array_size.min(max.max(1));
        }
    }
    let mut args = vec!["--test-only".to_string(), "--array=0".into(), "--output=/dev/null".into()];
    args.extend(common_options(s, cpus));
    args.extend(["--wrap".to_string(), "true".to_string()]);
    let out = std::process::Command::new("sbatch")
        .args(&args)
        .output()
        .map_err(|e| opt(format!("--backend slurm: cannot run sbatch: {e}")))?;
    if !out.status.success() {
        let mut shown: Vec<String> = common_options(s, cpus);
        shown.retain(|a| !a.starts_with("--job-name") && a != "--no-requeue");
        return Err(opt(format!(
            "--backend slurm: the cluster refuses the submission options ({}): {}",
            shown.join(" "),
            parse::sbatch_error(&String::from_utf8_lossy(&out.stderr))
        )));
    }
    Ok(())
}

/// The last non-empty line of a file (its last 4 KiB), for messages about lost tasks.
fn last_line(path: &Path) -> Option<String> {
    let text = std::fs::read(path).ok()?;
    let tail = &text[text.len().saturating_sub(4096)..];
    let s = String::from_utf8_lossy(tail);
    s.lines().rev().map(str::trim).find(|l| !l.is_empty()).map(|l| l.chars().take(300).collect())
}

/// One task of this backend.
struct Tracked {
    task: Task,
    /// CPUs per task (`RAYON_NUM_THREADS` of its task file).
    cpus: u32,
    /// The array task running it, once submitted.
    sub: Option<SlurmRef>,
    /// Since when SLURM has no live task for it (while there is no exit record).
    gone_since: Option<Instant>,
    /// Cancelled by this orchestrator (interrupt): a missing task is then interrupted, not lost.
    cancelled: bool,
}

/// Job arrays on a SLURM cluster.
pub struct SlurmBackend {
    sweep_exe: PathBuf,
    settings: SlurmSettings,
    /// `slurm/` of the work directory: one subdirectory per submission.
    slurm_dir: PathBuf,
    tracked: HashMap<String, Tracked>,
    /// Keys launched and not submitted yet, in launch order.
    queued: Vec<String>,
    /// Ended tasks not yet handed to the runner.
    ready: VecDeque<Event>,
    next_poll: Instant,
    /// squeue is asked only for lost tasks, so less often than the files are looked at (a
    /// courtesy to the controller): at most twice per `lost_after`.
    next_squeue: Instant,
    stopping: bool,
    submissions: u32,
    /// Messages for the runner's progress display.
    notes: Vec<String>,
    squeue_failing: bool,
}

impl SlurmBackend {
    /// A backend submitting `sweep_exe worker …` tasks, with its submissions under `slurm_dir`.
    pub fn new(sweep_exe: PathBuf, settings: SlurmSettings, slurm_dir: PathBuf) -> SlurmBackend {
        SlurmBackend {
            sweep_exe,
            settings,
            slurm_dir,
            tracked: HashMap::new(),
            queued: Vec::new(),
            ready: VecDeque::new(),
            next_poll: Instant::now(),
            next_squeue: Instant::now(),
            stopping: false,
            submissions: 0,
            notes: Vec::new(),
            squeue_failing: false,
        }
    }

    /// Follows a task submitted by an earlier orchestrator (from its `slurm.json`) as if this
    /// one had submitted it.
    pub fn adopt(&mut self, task: Task, sub: SlurmRef) {
        self.tracked.insert(task.key.clone(), Tracked { task, cpus: 1, sub: Some(sub), gone_since: None, cancelled: false });
    }

    /// Messages for the progress display since the last call.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }

    fn push_event(&mut self, key: &str, record: ExitRecord, lost: bool) {
        self.tracked.remove(key);
        self.queued.retain(|k| k != key);
        self.ready.push_back(Event { key: key.to_string(), record, lost });
    }

    fn synthetic(attempt: u32, exit_code: Option<i32>, signal: Option<i32>, note: String) -> ExitRecord {
        ExitRecord { attempt, exit_code, signal, resumed: false, started_ms: 0, ended_ms: now_ms(), note: Some(note) }
    }

    /// Submits the queued tasks: one array per CPU count, at most `max_array_size` tasks each.
    async fn submit_queued(&mut self) -> anyhow::Result<()> {
        let mut groups: BTreeMap<u32, Vec<String>> = BTreeMap::new();
        for key in std::mem::take(&mut self.queued) {
            if let Some(t) = self.tracked.get(&key) {
                groups.entry(t.cpus).or_default().push(key);
            }
        }
        for (cpus, keys) in groups {
            for chunk in keys.chunks(self.settings.max_array_size.max(1) as usize) {
                if let Err(e) = self.submit(cpus, chunk).await {
                    // Whatever is not submitted stays queued (the error ends the run with those
                    // jobs still claimed; the next `sweep run` recovers them at no cost).
                    self.queued = self.tracked.iter().filter(|(_, t)| t.sub.is_none()).map(|(k, _)| k.clone()).collect();
                    return Err(e);
                }
            }
        }
        Ok(())
    }

    /// One `sbatch --array` over a new manifest.
    async fn submit(&mut self, cpus: u32, keys: &[String]) -> anyhow::Result<()> {
        self.submissions += 1;
        let tag = format!("{}-{}", now_ms(), self.submissions);
        let sub_dir = self.slurm_dir.join(&tag);
        std::fs::create_dir_all(sub_dir.join("logs")).with_context(|| format!("cannot create {}", sub_dir.display()))?;
        let mut manifest = String::new();
        for k in keys {
            let t = &self.tracked[k];
            let dir = t.task.dir.dir.display().to_string();
            anyhow::ensure!(!dir.contains(['\t', '\n']), "run directory {dir:?}: a tab or newline cannot go into a SLURM manifest");
            manifest += &format!("{}\t{dir}\n", t.task.attempt);
        }
        let manifest_path = sub_dir.join("manifest.tsv");
        rundir::write_atomic(&manifest_path, manifest.as_bytes())?;
        let script = sub_dir.join("batch.sh");
        rundir::write_atomic(&script, batch_script(&self.sweep_exe, &manifest_path).as_bytes())?;
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755))?;
        }
        let args = submit_args(&self.settings, cpus, keys.len(), &sub_dir, &script);
        let job = self.sbatch(&args).await?;
        let submitted_ms = now_ms();
        let mut tasks = Vec::new();
        for (i, k) in keys.iter().enumerate() {
            let Some(t) = self.tracked.get_mut(k) else { continue };
            let r = SlurmRef {
                array_job_id: job,
                task_index: i as u32,
                attempt: t.task.attempt,
                submission: sub_dir.clone(),
                log: sub_dir.join("logs").join(format!("{job}_{i}.out")),
                submitted_ms,
            };
            rundir::write_json_atomic(&t.task.dir.dir.join(SLURM_FILE), &r)?;
            tasks.push(serde_json::json!({"index": i, "key": k, "attempt": t.task.attempt, "dir": t.task.dir.dir}));
            t.sub = Some(r);
        }
        let record = serde_json::json!({"array_job_id": job, "submitted_ms": submitted_ms, "sbatch": args, "tasks": tasks});
        rundir::write_json_atomic(&sub_dir.join("submission.json"), &record)?;
        self.notes.push(format!(
            "submitted {} task{} as SLURM array {job} (--array={}, {cpus} CPU{} each; {})",
            keys.len(),
            if keys.len() == 1 { "" } else { "s" },
            parse::array_spec(keys.len(), self.settings.max_running),
            if cpus == 1 { "" } else { "s" },
            sub_dir.display()
        ));
        Ok(())
    }

    /// sbatch, retried when the controller was busy or unreachable. The worker's attempt guard
    /// makes a duplicate array (a submission that went through although sbatch timed out) harmless.
    async fn sbatch(&mut self, args: &[String]) -> anyhow::Result<u64> {
        let mut wait = Duration::from_secs(5);
        for round in 1..=4 {
            let message = match run("sbatch", args).await {
                Ok(out) if out.status.success() => {
                    return parse::parse_sbatch_parsable(&String::from_utf8_lossy(&out.stdout)).map_err(anyhow::Error::msg);
                }
                Ok(out) => parse::sbatch_error(&String::from_utf8_lossy(&out.stderr)),
                Err(e) => format!("cannot run sbatch: {e}"),
            };
            if round == 4 || !parse::sbatch_error_is_transient(&message) {
                anyhow::bail!("sbatch {}: {message}", args.join(" "));
            }
            self.notes.push(format!("sbatch failed ({message}); trying again in {}s", wait.as_secs()));
            tokio::time::sleep(wait).await;
            wait *= 3;
        }
        unreachable!("the last round returns")
    }

    /// One look at the run directories and at squeue; ended tasks go to `ready`.
    async fn poll(&mut self) {
        // The files first: an exit record decides, whatever SLURM says.
        let ended: Vec<(String, ExitRecord)> = self
            .tracked
            .iter()
            .filter(|(_, t)| t.sub.is_some())
            .filter_map(|(k, t)| t.task.dir.exit_record(t.task.attempt).map(|r| (k.clone(), r)))
            .collect();
        for (k, r) in ended {
            self.push_event(&k, r, false);
        }
        let arrays: BTreeSet<u64> = self.tracked.values().filter_map(|t| t.sub.as_ref().map(|s| s.array_job_id)).collect();
        if arrays.is_empty() || (Instant::now() < self.next_squeue && !self.stopping) {
            return;
        }
        self.next_squeue = Instant::now() + (self.settings.lost_after / 2).max(self.settings.poll);
        let Some(states) = squeue(&arrays).await else {
            if !self.squeue_failing {
                self.notes.push("squeue does not answer; waiting for the run directories only".into());
            }
            self.squeue_failing = true;
            return;
        };
        self.squeue_failing = false;
        let now = Instant::now();
        let mut gone = Vec::new();
        for (k, t) in self.tracked.iter_mut() {
            let Some(sub) = &t.sub else { continue };
            let row = states.get(&(sub.array_job_id, sub.task_index));
            if row.is_some_and(|r| r.state.is_alive()) {
                t.gone_since = None;
                continue;
            }
            let since = *t.gone_since.get_or_insert(now);
            let quick = self.stopping || t.cancelled;
            if quick || now.duration_since(since) >= self.settings.lost_after {
                gone.push((k.clone(), row.map(|r| (r.state_name.clone(), r.reason.clone()))));
            }
        }
        for (k, state) in gone {
            let Some(t) = self.tracked.get(&k) else { continue };
            let (dir, attempt) = (t.task.dir.clone(), t.task.attempt);
            let sub = t.sub.clone().expect("submitted");
            // The network filesystem may have shown the exit record late.
            if let Some(r) = dir.exit_record(attempt) {
                self.push_event(&k, r, false);
                continue;
            }
            if self.stopping || t.cancelled {
                let r = Self::synthetic(attempt, Some(75), None, format!("SLURM task {} cancelled by sweep", sub.id()));
                self.push_event(&k, r, false);
                continue;
            }
            // A worker that is still beating elsewhere (a duplicate submission) is not lost.
            let beat = dir.read_heartbeat().filter(|h| h.attempt == attempt);
            let lost_ms = self.settings.lost_after.as_millis() as i64;
            if beat.as_ref().is_some_and(|h| now_ms() - h.heartbeat_ms < lost_ms) {
                continue;
            }
            let what = match &state {
                Some((s, reason)) => format!("ended {s} ({reason})"),
                None => "is no longer known to SLURM (cancelled while pending?)".to_string(),
            };
            let log = last_line(&sub.log).map(|l| format!("; its log ends: {l}")).unwrap_or_default();
            let note = format!("lost: SLURM task {} {what} and left no exit record{log}", sub.id());
            // A worker that had started was killed (time limit, node failure); one that had not
            // never ran.
            let signal = beat.map(|_| 9);
            self.push_event(&k, Self::synthetic(attempt, None, signal, note), true);
        }
    }

    /// The submitted array ids in flight.
    fn arrays(&self) -> Vec<String> {
        let ids: BTreeSet<u64> = self.tracked.values().filter_map(|t| t.sub.as_ref().map(|s| s.array_job_id)).collect();
        ids.into_iter().map(|i| i.to_string()).collect()
    }
}

impl Backend for SlurmBackend {
    fn name(&self) -> &'static str {
        "slurm"
    }

    fn capacity(&self) -> usize {
        self.settings.max_array_size as usize
    }

    fn in_flight(&self) -> usize {
        self.tracked.len() + self.ready.len()
    }

    async fn launch(&mut self, task: Task) -> anyhow::Result<()> {
        let cpus = rundir::read_json::<TaskFile>(&task.dir.task())
            .ok()
            .flatten()
            .and_then(|t| t.env.get("RAYON_NUM_THREADS").and_then(|n| n.parse::<u32>().ok()))
            .unwrap_or(1)
            .max(1);
        self.queued.push(task.key.clone());
        self.tracked.insert(task.key.clone(), Tracked { task, cpus, sub: None, gone_since: None, cancelled: false });
        Ok(())
    }

    async fn flush(&mut self) -> anyhow::Result<()> {
        if self.queued.is_empty() || self.stopping {
            return Ok(());
        }
        // The runner handles buffered events (retries, resubmissions) one by one, flushing after
        // each: wait until they are all handled, so that they go out together in one array.
        if !self.ready.is_empty() {
            return Ok(());
        }
        self.submit_queued().await
    }

    async fn next_event(&mut self) -> Option<Event> {
        loop {
            if let Some(ev) = self.ready.pop_front() {
                return Some(ev);
            }
            if self.tracked.is_empty() {
                return None;
            }
            if !self.queued.is_empty() && !self.stopping {
                // Launched but not flushed (cannot happen with the runner's loop; kept safe).
                if let Err(e) = self.submit_queued().await {
                    for k in std::mem::take(&mut self.queued) {
                        let attempt = self.tracked.get(&k).map_or(0, |t| t.task.attempt);
                        self.push_event(&k, Self::synthetic(attempt, Some(1), None, format!("{e:#}")), false);
                    }
                }
                continue;
            }
            // Cancel-safe: the schedule lives in `self`, and `poll` changes state only after
            // each await has completed.
            tokio::time::sleep_until(self.next_poll).await;
            self.next_poll = Instant::now() + self.settings.poll;
            self.poll().await;
        }
    }

    fn interrupt_all(&mut self) {
        self.stopping = true;
        for k in std::mem::take(&mut self.queued) {
            let attempt = self.tracked.get(&k).map_or(0, |t| t.task.attempt);
            self.push_event(&k, Self::synthetic(attempt, Some(75), None, "interrupted before submission".into()), false);
        }
        let arrays = self.arrays();
        if arrays.is_empty() {
            return;
        }
        // Pending tasks first (they vanish), then the running ones get SIGTERM in their batch
        // shell, i.e. the worker, which has the engine checkpoint and exit 75. Not a plain
        // scancel: that would SIGKILL an engine still writing its checkpoint after KillWait.
        let mut pending = vec!["--state=PENDING".to_string()];
        pending.extend(arrays.iter().cloned());
        scancel_now(&pending);
        let mut running = vec!["--batch".to_string(), "--signal=TERM".into(), "--state=RUNNING".into()];
        running.extend(arrays);
        scancel_now(&running);
        for t in self.tracked.values_mut() {
            t.cancelled = true;
        }
        self.next_poll = Instant::now();
        self.next_squeue = Instant::now();
    }

    fn kill_all(&mut self) {
        self.stopping = true;
        let arrays = self.arrays();
        if !arrays.is_empty() {
            scancel_now(&arrays);
        }
        let keys: Vec<String> = self.tracked.keys().cloned().collect();
        for k in keys {
            let t = &self.tracked[&k];
            let rec = t.task.dir.exit_record(t.task.attempt).unwrap_or_else(|| {
                Self::synthetic(t.task.attempt, Some(75), None, "cancelled (scancel) by a second interrupt".into())
            });
            self.push_event(&k, rec, false);
        }
    }

    async fn stop_stale(&self, dir: &RunDir) {
        cancel_stale(dir).await;
        super::local::stop_local_stale(dir).await;
    }
}

/// Makes sure the SLURM task recorded in `dir` (by an orchestrator that is gone) no longer
/// runs: scancel (SIGTERM: the engine checkpoints) and wait until SLURM has let go of it.
/// Nothing happens without a `slurm.json`, or when squeue cannot be asked.
pub async fn cancel_stale(dir: &RunDir) {
    let Some(r) = read_ref(dir) else { return };
    if dir.exit_record(r.attempt).is_some() {
        return;
    }
    let arrays = BTreeSet::from([r.array_job_id]);
    let alive = || async {
        squeue(&arrays).await.is_some_and(|m| m.get(&(r.array_job_id, r.task_index)).is_some_and(|row| row.state.is_alive()))
    };
    if !alive().await {
        return;
    }
    scancel_now(&[r.id()]);
    let start = Instant::now();
    while alive().await && start.elapsed() < STALE_GRACE {
        tokio::time::sleep(Duration::from_secs(1)).await;
    }
}

/// Where the running jobs of a sweep are in SLURM (for `sweep status`).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Census {
    /// Waiting in the queue.
    pub queued: usize,
    /// Running on a node.
    pub running: usize,
    /// The worker wrote its exit record; `sweep run` ingests it.
    pub ended: usize,
    /// SLURM no longer has the task and there is no exit record: `sweep run` resubmits it.
    pub lost: usize,
    /// squeue could not be asked.
    pub unknown: usize,
    /// The arrays these tasks belong to.
    pub arrays: Vec<u64>,
}

/// Counts the SLURM tasks of running jobs, given as (run directory, attempt); `None` if none of
/// them was submitted to SLURM.
pub async fn census(jobs: &[(RunDir, u32)]) -> Option<Census> {
    let refs: Vec<(&RunDir, SlurmRef)> =
        jobs.iter().filter_map(|(d, a)| read_ref(d).filter(|r| r.attempt == *a).map(|r| (d, r))).collect();
    if refs.is_empty() {
        return None;
    }
    let arrays: BTreeSet<u64> = refs.iter().map(|(_, r)| r.array_job_id).collect();
    let states = squeue(&arrays).await;
    let mut c = Census { arrays: arrays.iter().copied().collect(), ..Census::default() };
    for (dir, r) in &refs {
        if dir.exit_record(r.attempt).is_some() {
            c.ended += 1;
            continue;
        }
        match &states {
            None => c.unknown += 1,
            Some(m) => match m.get(&(r.array_job_id, r.task_index)).map(|row| row.state) {
                Some(s) if s.is_queued() => c.queued += 1,
                Some(s) if s.is_alive() => c.running += 1,
                _ => c.lost += 1,
            },
        }
    }
    Some(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> SlurmSettings {
        SlurmSettings {
            partition: Some("debug".into()),
            account: Some("proj42".into()),
            time_limit_s: Some(7200),
            max_running: Some(4),
            sbatch_args: vec!["--qos=normal".into()],
            signal_before_s: 300,
            max_array_size: 1000,
            poll: Duration::from_secs(10),
            lost_after: Duration::from_secs(60),
            job_name: "sweep-demo".into(),
        }
    }

    #[test]
    fn the_submission_is_a_dense_throttled_array_with_the_checkpoint_signal() {
        let args = submit_args(&settings(), 2, 12, Path::new("/shared/slurm/s1"), Path::new("/shared/slurm/s1/batch.sh"));
        for expected in [
            "--parsable",
            "--array=0-11%4",
            "--chdir=/shared/slurm/s1",
            "--output=/shared/slurm/s1/logs/%A_%a.out",
            "--open-mode=append",
            "--job-name=sweep-demo",
            "--cpus-per-task=2",
            "--no-requeue",
            "--partition=debug",
            "--account=proj42",
            "--time=120",
            "--signal=B:USR1@300",
            "--qos=normal",
        ] {
            assert!(args.contains(&expected.to_string()), "{expected} in {args:?}");
        }
        assert_eq!(args.last().map(String::as_str), Some("/shared/slurm/s1/batch.sh"), "the script comes last");
        assert!(!args.iter().any(|a| a == "-Q" || a == "--quiet"), "-Q hides the id of --parsable");
        let mut plain = settings();
        plain.partition = None;
        plain.account = None;
        plain.time_limit_s = None;
        plain.max_running = None;
        plain.signal_before_s = 0;
        plain.sbatch_args.clear();
        let args = submit_args(&plain, 1, 1, Path::new("/s"), Path::new("/s/b.sh"));
        assert!(args.contains(&"--array=0".to_string()), "{args:?}");
        assert!(!args.iter().any(|a| a.starts_with("--partition") || a.starts_with("--time") || a.starts_with("--signal")), "{args:?}");
    }

    #[test]
    fn the_batch_script_execs_the_worker_of_its_manifest_line() {
        let s = batch_script(Path::new("/opt/it's/sweep"), Path::new("/shared/slurm/s1/manifest.tsv"));
        assert!(s.starts_with("#!/bin/sh\n"));
        assert!(s.contains("manifest='/shared/slurm/s1/manifest.tsv'"), "{s}");
        assert!(s.contains(r#"exec '/opt/it'\''s/sweep' worker --attempt "$attempt" "$dir""#), "quoted for sh: {s}");
        assert!(s.contains(r#"sed -n "$((SLURM_ARRAY_TASK_ID + 1))p""#), "line i+1 for task i");
    }

    /// The script, run by sh with a fake `sweep`, picks the right line and passes the attempt.
    #[test]
    fn the_batch_script_runs_under_sh() {
        let dir = tempfile::tempdir().unwrap();
        let run_a = dir.path().join("run a");
        let run_b = dir.path().join("run-b");
        std::fs::create_dir_all(&run_a).unwrap();
        std::fs::create_dir_all(&run_b).unwrap();
        let manifest = dir.path().join("manifest.tsv");
        std::fs::write(&manifest, format!("3\t{}\n1\t{}\n", run_a.display(), run_b.display())).unwrap();
        let fake = dir.path().join("sweep");
        std::fs::write(&fake, "#!/bin/sh\necho \"args: $*\"\n").unwrap();
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
        }
        let script = dir.path().join("batch.sh");
        std::fs::write(&script, batch_script(&fake, &manifest)).unwrap();
        let run = |task: &str| {
            std::process::Command::new("sh")
                .arg(&script)
                .env("SLURM_ARRAY_TASK_ID", task)
                .env("SLURM_ARRAY_JOB_ID", "12")
                .output()
                .unwrap()
        };
        let out = run("0");
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{out:?}");
        assert!(text.contains(&format!("args: worker --attempt 3 {}", run_a.display())), "{text}");
        let out = run("1");
        assert!(String::from_utf8_lossy(&out.stdout).contains(&format!("args: worker --attempt 1 {}", run_b.display())));
        let out = run("2");
        assert_eq!(out.status.code(), Some(3), "no line 3");
        assert!(String::from_utf8_lossy(&out.stderr).contains("not visible on"), "{out:?}");
    }
}
