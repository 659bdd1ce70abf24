//! `sweep run`: register the grid, recover what an earlier run left behind, build the target,
//! run the jobs through a backend, ingest their results, then fit and plot.
//!
//! Resume after any crash rests on three facts: (1) a job is done only once its result is in the
//! database, in the same transaction that marks it done; (2) each run directory says by itself
//! how its last attempt ended (`exit.json`, `result.json`, checkpoints); (3) at start-up, jobs
//! still `running` under an orchestrator that is gone are settled from those files — processes
//! of the old run still alive are first asked to checkpoint and stop — and then either ingested,
//! or put back to pending to continue from their checkpoint. With the SLURM backend, a job whose
//! array task is still queued or running in the cluster (its `slurm.json`) is not stopped but
//! re-attached: this orchestrator takes over the claim and waits for the task's files.

use crate::backend::local::LocalBackend;
use crate::backend::slurm::{self, SlurmBackend};
use crate::backend::{AnyBackend, Backend, Event, Task};
use crate::commands;
use crate::config::RunConfig;
use crate::engine::{self, Engine};
use crate::progress::{Progress, human};
use anyhow::Context;
use orchestrator::InputError;
use orchestrator::archive::files;
use orchestrator::forecast::Forecast;
use orchestrator::identity::{JobParams, TargetParams, parse_target_json, sha256_hex};
use orchestrator::ingest::parse_result;
use orchestrator::procs;
use orchestrator::rundir::{self, ExitClass, ExitRecord, RunDir, TaskFile, TaskKind};
use orchestrator::store::{NewJob, Outcome, Owner, RunningJob, Store};
use orchestrator::now_ms;
use std::collections::{BTreeMap, HashMap, VecDeque};
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use tokio::signal::unix::{Signal, SignalKind, signal};

/// Exit status of an interrupted `sweep run` (as the engine's: resumable).
pub const EXIT_INTERRUPTED: u8 = 75;

/// How long a claim of another host's orchestrator counts as alive without a heartbeat.
const FOREIGN_LEASE_MS: i64 = 10 * 60 * 1000;

/// Interruptions by an outside signal tolerated per job before they count as failures.
const MAX_OUTSIDE_INTERRUPTS: u32 = 5;

/// Stops by SIGUSR1 (the SLURM time-limit warning) tolerated per job and run: a job longer than
/// the time limit continues over many submissions, but one that never gets anywhere stops.
const MAX_TIME_LIMIT_STOPS: u32 = 100;

/// The worker's note when SIGUSR1 stopped the engine (`--signal=B:USR1@T` before a time limit).
const USR1_NOTE: &str = "stopped by SIGUSR1";

struct Signals {
    int: Signal,
    term: Signal,
}

impl Signals {
    fn new() -> anyhow::Result<Signals> {
        Ok(Signals {
            int: signal(SignalKind::interrupt()).context("SIGINT handler")?,
            term: signal(SignalKind::terminate()).context("SIGTERM handler")?,
        })
    }
    async fn recv(&mut self) {
        tokio::select! {
            _ = self.int.recv() => {}
            _ = self.term.recv() => {}
        }
    }
}

/// How an attempt ended, for [`Runner::settle_job`].
struct End<'a> {
    /// The exit record (the worker's, or reconstructed by the backend).
    record: &'a ExitRecord,
    /// Wall time of the attempt as seen from here.
    wall: Duration,
    /// Settled at start-up for an orchestrator that is gone.
    recovering: bool,
    /// The backend lost the task (no exit record): recorded as `lost`, charged to the budget.
    lost: bool,
}

/// A task in flight.
struct Flight {
    attempt: i64,
    failures: i64,
    max_attempts: i64,
    params: Option<JobParams>,
    /// Canonical JSON of a target being built (to build it again).
    target_json: Option<String>,
    label: String,
    started: Instant,
}

struct Runner {
    cfg: RunConfig,
    store: Store,
    engine: Engine,
    owner: Owner,
    sweep_id: i64,
    backend: AnyBackend,
    progress: Progress,
    signals: Signals,
    heartbeat: tokio::time::Interval,
    stopping: bool,
    flights: HashMap<String, Flight>,
    outside_interrupts: HashMap<String, u32>,
    time_limit_stops: HashMap<String, u32>,
    target_attempts: HashMap<String, i64>,
}

/// The first field in which a rebuilt target's description (`impact target --json`) differs
/// from the recorded one, as `name old → new`; `None` if they agree on every field both have (an
/// engine may add fields; a recorded description that does not parse has nothing to compare).
fn target_difference(recorded: &str, built: &serde_json::Value) -> Option<String> {
    let old: serde_json::Value = serde_json::from_str(recorded).ok()?;
    let (old, new) = (old.as_object()?, built.as_object()?);
    old.iter().find_map(|(k, a)| {
        let b = new.get(k)?;
        (a != b).then(|| format!("{k} {} → {}", clip(&a.to_string()), clip(&b.to_string())))
    })
}

/// A JSON value's text cut to 60 characters for a one-line message.
fn clip(s: &str) -> String {
    if s.chars().count() <= 60 { s.to_string() } else { format!("{}…", s.chars().take(60).collect::<String>()) }
}

/// A job in progress lines: cell, impact point, seed and simulated time (which tells a snapshot
/// run from its grid impact).
pub(crate) fn label(p: &JobParams) -> String {
    format!(
        "np={} v={} m/s at ({}, {}) µm seed {} to {} µs",
        p.np,
        p.v_m_s,
        (p.shift_x_m * 1e6 * 1000.0).round() / 1000.0,
        (p.shift_y_m * 1e6 * 1000.0).round() / 1000.0,
        p.seed,
        (p.steps as f64 * p.dt_s * 1e6 * 1e4).round() / 1e4
    )
}

/// The last non-empty line of a log file (its last 4 KiB), for error messages.
fn last_line(path: &Path) -> Option<String> {
    let mut f = std::fs::File::open(path).ok()?;
    let len = f.metadata().ok()?.len();
    f.seek(SeekFrom::Start(len.saturating_sub(4096))).ok()?;
    let mut buf = Vec::new();
    f.read_to_end(&mut buf).ok()?;
    let text = String::from_utf8_lossy(&buf);
    let line = text.lines().rev().map(str::trim).find(|l| !l.is_empty() && !l.starts_with("== sweep worker"))?;
    Some(line.chars().take(300).collect())
}

/// The first directory of `dir`'s ancestry that does not exist yet (to undo its creation).
pub(crate) fn first_missing(dir: &Path) -> Option<PathBuf> {
    let mut missing = None;
    let mut cur = Some(dir);
    while let Some(d) = cur {
        if d.exists() {
            break;
        }
        missing = Some(d.to_path_buf());
        cur = d.parent();
    }
    missing
}

/// Refuses (bad input) to run a sweep whose finished jobs are of another compat version than
/// `engine`'s, unless `--new-compat`: the job identities include the compat version, so the
/// sweep would start over and its report would lose every finished result.
async fn check_compat(store: &Store, name: &str, cfg: &RunConfig, engine: &Engine) -> anyhow::Result<()> {
    let Some(old) = store.sweep_by_name(name).await? else { return Ok(()) };
    if old.compat_version == i64::from(engine.compat_version) || cfg.new_compat {
        return Ok(());
    }
    let done = store.status(old.id).await?.done;
    if done == 0 {
        return Ok(());
    }
    Err(InputError::Engine(format!(
        "sweep {name} in {} has {done} finished jobs of engine compat {} (engine {}); {} is compat {}: its jobs would start over. Resume with an engine of compat {}, use another --db, or pass --new-compat",
        cfg.db_path.display(),
        old.compat_version,
        old.engine_version,
        engine.bin.display(),
        engine.compat_version,
        old.compat_version
    ))
    .into())
}

/// `--archive`: its folder may be written only if it holds no archive yet, or this sweep's with no
/// finished job that the database lacks — a sweep started afresh on a new machine would otherwise
/// overwrite the committed record of the work done elsewhere (as `sweep report` refuses).
async fn check_archive(store: &Store, name: &str, dir: &Path) -> anyhow::Result<()> {
    if !dir.join(files::INDEX).exists() {
        return Ok(());
    }
    let old = files::read(dir).map_err(|e| InputError::Option(format!("--archive {}: {e}", dir.display())))?;
    if old.sweep.name != name {
        return Err(InputError::Option(format!("--archive {}: holds the archive of sweep {}, not of {name}", dir.display(), old.sweep.name)).into());
    }
    match store.sweep_by_name(name).await? {
        Some(sweep) => {
            let ours = store.export(sweep.id).await?;
            crate::report_command::keeps_read(dir, &old, store, &sweep, &ours).await
        }
        None if old.finished().next().is_none() => Ok(()),
        None => Err(crate::report_command::lacks(dir, old.finished().count(), name, store)),
    }
}

/// Runs a study to completion (or until interrupted); returns the exit status.
pub async fn run(cfg: RunConfig) -> anyhow::Result<u8> {
    let engine = engine::probe(&cfg.impact_bin).await?;
    let compat = engine.compat_version;
    let spec = &cfg.spec;

    // Identities of the whole grid, before anything is written.
    let target = TargetParams::from_spec(&spec.target);
    let target_hash = target.hash(compat);
    let target_json = target.canonical_json(compat);
    let jobs: Vec<NewJob> = spec
        .impacts()
        .iter()
        .enumerate()
        .map(|(i, imp)| {
            let p = JobParams::from_impact(spec, imp);
            NewJob {
                hash: p.hash(compat),
                params_json: p.canonical_json(compat),
                params: p,
                target_hash: target_hash.clone(),
                target_json: target_json.clone(),
                position: i as i64,
                impact_index: imp.index,
                spectrum: imp.spectrum,
                snapshot: imp.snapshot,
                max_attempts: spec.run.max_attempts,
            }
        })
        .collect();

    // The database first: if it is not ours, nothing else gets created.
    let created = first_missing(&cfg.results_dir);
    std::fs::create_dir_all(&cfg.results_dir).with_context(|| format!("cannot create {}", cfg.results_dir.display()))?;
    let store = match Store::create(&cfg.db_path).await {
        Ok(s) => s,
        Err(e) => {
            if let Some(d) = created {
                let _ = std::fs::remove_dir_all(d);
            }
            return Err(e.into());
        }
    };
    // A sweep's results are of one engine compat version: another would silently start it over.
    if let Err(e) = check_compat(&store, &spec.name, &cfg, &engine).await {
        store.close().await;
        return Err(e);
    }
    if let Some(dir) = &cfg.archive_dir {
        if let Err(e) = check_archive(&store, &spec.name, dir).await {
            store.close().await;
            if let Some(d) = created {
                let _ = std::fs::remove_dir_all(d);
            }
            return Err(e);
        }
    }
    for d in [cfg.runs_dir(), cfg.targets_dir()] {
        std::fs::create_dir_all(&d).with_context(|| format!("cannot create {}", d.display()))?;
    }
    let spec_sha = sha256_hex(spec.source_text.as_bytes());
    let sweep_id = store
        .upsert_sweep(
            &spec.name,
            &spec.source_path.display().to_string(),
            &spec_sha,
            &spec.source_text,
            compat,
            &engine.engine_version,
        )
        .await?;
    store.register_jobs(sweep_id, &jobs).await?;
    if cfg.retry_failed {
        let n = store.reset_failed(sweep_id).await?;
        if n > 0 {
            eprintln!("sweep: {n} failed jobs get a fresh retry budget");
        }
    }

    let status = store.status(sweep_id).await?;
    let steps_left = store.steps_left(sweep_id).await?;
    let sweep_exe = std::env::current_exe().context("cannot locate the sweep executable")?;
    let mut heartbeat = tokio::time::interval(Duration::from_secs(5));
    heartbeat.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let backend = match &cfg.slurm {
        Some(settings) => AnyBackend::Slurm(Box::new(SlurmBackend::new(sweep_exe, settings.clone(), cfg.slurm_dir()))),
        None => AnyBackend::Local(LocalBackend::new(sweep_exe, cfg.workers)),
    };
    let how = match &cfg.slurm {
        Some(s) => format!(
            "SLURM arrays{}{}, {} CPU{} per job",
            s.partition.as_deref().map(|p| format!(" on {p}")).unwrap_or_default(),
            s.max_running.map(|k| format!(" (≤ {k} running)")).unwrap_or_default(),
            cfg.threads_per_job,
            if cfg.threads_per_job == 1 { "" } else { "s" }
        ),
        None => format!(
            "{} worker{} × {} thread{}",
            cfg.workers,
            if cfg.workers == 1 { "" } else { "s" },
            cfg.threads_per_job,
            if cfg.threads_per_job == 1 { "" } else { "s" }
        ),
    };
    let mut r = Runner {
        backend,
        progress: Progress::new(status.total as u64, status.done as u64, status.failed as u64, steps_left),
        cfg,
        store,
        engine,
        owner: Owner::this_process(),
        sweep_id,
        signals: Signals::new()?,
        heartbeat,
        stopping: false,
        flights: HashMap::new(),
        outside_interrupts: HashMap::new(),
        time_limit_stops: HashMap::new(),
        target_attempts: HashMap::new(),
    };
    r.progress.note(&format!(
        "{}: {} jobs ({} done, {} failed) · {how} · database {}",
        r.cfg.spec.name,
        status.total,
        status.done,
        status.failed,
        r.cfg.db_path.display()
    ));
    r.recover().await?;
    r.build_targets().await?;
    r.refresh_forecast().await?;
    if !r.stopping {
        r.run_jobs().await?;
    }
    r.progress.finish();
    r.finish().await
}

impl Runner {
    fn run_dir(&self, hash: &str) -> RunDir {
        RunDir::new(self.cfg.runs_dir().join(hash))
    }

    fn target_path(&self, hash: &str) -> PathBuf {
        self.cfg.targets_dir().join(format!("{hash}.dump"))
    }

    /// Shows what the backend has to say (submissions, squeue trouble).
    fn backend_notes(&mut self) {
        if let AnyBackend::Slurm(b) = &mut self.backend {
            for n in b.take_notes() {
                self.progress.note(&n);
            }
        }
    }

    /// Submits what was launched (a job array for SLURM).
    async fn flush(&mut self) -> anyhow::Result<()> {
        let r = self.backend.flush().await;
        self.backend_notes();
        r
    }

    /// Waits for the next task to end while keeping the claims alive and handling signals.
    async fn wait_event(&mut self) -> anyhow::Result<Option<Event>> {
        loop {
            if self.backend.in_flight() == 0 {
                return Ok(None);
            }
            tokio::select! {
                ev = self.backend.next_event() => {
                    self.backend_notes();
                    return Ok(ev);
                }
                _ = self.signals.recv() => {
                    if self.stopping {
                        self.progress.note("second interrupt: killing the workers");
                        self.backend.kill_all();
                    } else {
                        self.stopping = true;
                        self.progress.note(&format!(
                            "interrupted: asking {} tasks to checkpoint and stop (interrupt again to kill them)",
                            self.backend.in_flight()
                        ));
                        self.backend.interrupt_all();
                    }
                }
                _ = self.heartbeat.tick() => {
                    self.backend_notes();
                    self.store.heartbeat(&self.owner).await?;
                    self.progress.set_running(self.backend.in_flight());
                }
            }
        }
    }

    /// Whether the orchestrator holding a claim is still alive.
    fn owner_alive(&self, rj: &RunningJob) -> bool {
        let same_host = rj.owner_host.as_deref() == Some(self.owner.host.as_str());
        if same_host {
            rj.owner_pid
                .and_then(|p| u32::try_from(p).ok())
                .is_some_and(|p| p != self.owner.pid && procs::alive(p, Some("sweep")))
        } else {
            rj.heartbeat_ms.is_some_and(|t| now_ms() - t < FOREIGN_LEASE_MS)
        }
    }

    /// Settles jobs left `running` by an orchestrator that is gone.
    async fn recover(&mut self) -> anyhow::Result<()> {
        let running = self.store.running_jobs().await?;
        let mut recovered = 0;
        let mut reattached = 0;
        for rj in running {
            if self.owner_alive(&rj) {
                self.progress.note(&format!(
                    "job {} is being run by another orchestrator ({}); leaving it",
                    &rj.hash[..12],
                    rj.owner.as_deref().unwrap_or("?")
                ));
                continue;
            }
            recovered += 1;
            let params = rj.params()?;
            let dir = self.run_dir(&rj.hash);
            if self.reattach(&rj, &params, &dir).await? {
                reattached += 1;
                continue;
            }
            self.backend.stop_stale(&dir).await;
            match dir.exit_record(rj.attempt as u32) {
                Some(rec) => {
                    let end = End { record: &rec, wall: Duration::ZERO, recovering: true, lost: false };
                    self.settle_job(&rj.hash, &params, rj.attempt, rj.failures, rj.max_attempts, end).await?;
                }
                None => {
                    if !self.try_adopt(&rj.hash, &params, rj.attempt).await? {
                        let why = "lost: its orchestrator and worker ended without an exit record";
                        self.store.finish_attempt(&rj.hash, rj.attempt, None, Outcome::Lost, Some(why)).await?;
                        self.store.requeue_job(&rj.hash, false, Some(why)).await?;
                    }
                }
            }
        }
        if recovered > 0 {
            self.progress.note(&format!("recovered {recovered} jobs left running by an earlier sweep run"));
        }
        if reattached > 0 {
            self.progress.note(&format!("re-attached to {reattached} of them, still queued or running in SLURM"));
        }
        Ok(())
    }

    /// With the SLURM backend: follows a job's array task submitted by an orchestrator that is
    /// gone, instead of stopping it, if the run directory records one for the running attempt
    /// and it has not ended. The backend's polling then decides (exit record, or lost).
    async fn reattach(&mut self, rj: &RunningJob, params: &JobParams, dir: &RunDir) -> anyhow::Result<bool> {
        let AnyBackend::Slurm(b) = &mut self.backend else { return Ok(false) };
        if dir.exit_record(rj.attempt as u32).is_some() {
            return Ok(false);
        }
        let Some(sub) = slurm::read_ref(dir).filter(|r| i64::from(r.attempt) == rj.attempt) else { return Ok(false) };
        if !self.store.take_over_claim(&rj.hash, rj.owner.as_deref(), &self.owner).await? {
            return Ok(false);
        }
        b.adopt(Task { key: rj.hash.clone(), dir: dir.clone(), attempt: rj.attempt as u32 }, sub);
        self.flights.insert(
            rj.hash.clone(),
            Flight {
                attempt: rj.attempt,
                failures: rj.failures,
                max_attempts: rj.max_attempts,
                label: label(params),
                params: Some(params.clone()),
                target_json: None,
                started: Instant::now(),
            },
        );
        Ok(true)
    }

    /// `--archive`: the sweep's archive written into its folder, after each finished job and at the end (only
    /// the new job's part and the index are written; the other parts stay byte for byte). A
    /// failed write is said and the run goes on: the database holds the result.
    async fn write_archive(&mut self) {
        let Some(dir) = self.cfg.archive_dir.clone() else { return };
        let written = match self.store.export(self.sweep_id).await {
            Ok(archive) => files::write_folder(&dir, &archive).map_err(|e| e.to_string()),
            Err(e) => Err(e.to_string()),
        };
        if let Err(e) = written {
            self.progress.note(&format!("archive {} not written ({e}); the database holds the results", dir.display()));
        }
    }

    /// Ingests a complete `result.json` already in the run directory, without running.
    async fn try_adopt(&mut self, hash: &str, params: &JobParams, attempt: i64) -> anyhow::Result<bool> {
        let dir = self.run_dir(hash);
        let Ok(text) = std::fs::read_to_string(dir.result()) else { return Ok(false) };
        let Ok((obs, _)) = parse_result(&text, params) else { return Ok(false) };
        self.store.begin_attempt(hash, attempt, &self.owner, self.backend.name(), false).await?;
        self.store.complete_job(hash, attempt, Outcome::Adopted, None, &obs, &text).await?;
        self.write_archive().await;
        self.refresh_forecast().await?;
        self.progress.job_done(&label(params), params.steps, Duration::ZERO, true);
        Ok(true)
    }

    /// Builds the targets the unfinished jobs need, each once, into the cache.
    async fn build_targets(&mut self) -> anyhow::Result<()> {
        let needed = self.store.needed_targets(self.sweep_id).await?;
        let mut queue: VecDeque<(String, String)> =
            needed.into_iter().filter(|(h, _)| !self.target_path(h).is_file()).collect();
        // Locally the builds share this machine's cores; on SLURM each gets the CPUs of a job.
        let threads = if self.cfg.slurm.is_some() {
            self.cfg.threads_per_job as usize
        } else {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            (cores / queue.len().clamp(1, self.cfg.workers)).max(self.cfg.threads_per_job as usize)
        };
        loop {
            while !self.stopping && self.backend.in_flight() < self.backend.capacity() {
                let Some((hash, json)) = queue.pop_front() else { break };
                self.start_target(&hash, &json, threads).await?;
            }
            self.flush().await?;
            // Jobs re-attached by `recover` may be in flight too; they are settled as they come,
            // but only target builds are waited for here.
            let building = self.flights.values().any(|f| f.params.is_none());
            if !building && (queue.is_empty() || self.stopping) {
                break;
            }
            let Some(ev) = self.wait_event().await? else { break };
            if self.flights.get(&ev.key).is_some_and(|f| f.params.is_some()) {
                self.settle_event(ev).await?;
                continue;
            }
            if let Some(retry) = self.settle_target(ev).await? {
                queue.push_back(retry);
            }
        }
        Ok(())
    }

    async fn start_target(&mut self, hash: &str, json: &str, threads: usize) -> anyhow::Result<()> {
        let (_, params) = parse_target_json(json).context("stored target parameters")?;
        let dir = RunDir::new(self.cfg.targets_dir().join(format!("{hash}.build")));
        std::fs::create_dir_all(&dir.dir)?;
        // A build left running by a killed orchestrator would write the same partial file.
        self.backend.stop_stale(&dir).await;
        let partial = self.cfg.targets_dir().join(format!("{hash}.partial.dump"));
        let _ = std::fs::remove_file(&partial);
        let attempt = {
            let a = self.target_attempts.entry(hash.to_string()).or_insert(0);
            *a += 1;
            *a
        };
        let task = TaskFile {
            kind: TaskKind::Target,
            key: hash.to_string(),
            attempt: attempt as u32,
            argv: self.engine.target_argv(&params, &partial),
            env: BTreeMap::from([("RAYON_NUM_THREADS".to_string(), threads.to_string())]),
            resume: false,
            created_ms: now_ms(),
        };
        dir.clear_attempt_files()?;
        rundir::write_json_atomic(&dir.task(), &task)?;
        self.progress.note(&format!(
            "building target {} (side {} m, height {} m, filling {}, seed {})",
            &hash[..12],
            params.side_m,
            params.height_m,
            params.filling,
            params.seed
        ));
        self.backend.launch(Task { key: hash.to_string(), dir, attempt: attempt as u32 }).await?;
        self.flights.insert(
            hash.to_string(),
            Flight {
                attempt,
                failures: attempt - 1,
                max_attempts: i64::from(self.cfg.spec.run.max_attempts),
                params: None,
                target_json: Some(json.to_string()),
                label: format!("target {}", &hash[..12]),
                started: Instant::now(),
            },
        );
        Ok(())
    }

    /// Handles the end of a target build; returns the target if it should be built again.
    async fn settle_target(&mut self, ev: Event) -> anyhow::Result<Option<(String, String)>> {
        let Some(flight) = self.flights.remove(&ev.key) else { return Ok(None) };
        let hash = ev.key;
        let dir = RunDir::new(self.cfg.targets_dir().join(format!("{hash}.build")));
        let partial = self.cfg.targets_dir().join(format!("{hash}.partial.dump"));
        let why = match ev.record.class() {
            ExitClass::Success if partial.is_file() => {
                let stdout = std::fs::read_to_string(dir.dir.join(rundir::STDOUT_FILE)).unwrap_or_default();
                let info = stdout
                    .lines()
                    .rev()
                    .find_map(|l| serde_json::from_str::<serde_json::Value>(l.trim()).ok().filter(|v| v.is_object()))
                    .unwrap_or(serde_json::Value::Null);
                // A target built before (on another machine, by an archive's jobs, or before its
                // cache file was deleted) must come out the same, or the jobs still to run would
                // hit another bed than the finished ones: the build is deterministic, so a
                // difference is another engine build or a bug, never noise.
                let recorded = self.store.target_info(&hash).await?;
                if let Some(diff) = recorded.as_deref().and_then(|old| target_difference(old, &info)) {
                    let aside = self.cfg.targets_dir().join(format!("{hash}.mismatch.dump"));
                    std::fs::rename(&partial, &aside)?;
                    let msg = format!(
                        "{} rebuilt differently from the target its earlier jobs used ({diff}; the new build is kept as {})",
                        flight.label,
                        aside.display()
                    );
                    self.fail_target(&hash, &msg).await?;
                    return Ok(None);
                }
                std::fs::rename(&partial, self.target_path(&hash))?;
                self.store.target_built(&hash, &info.to_string()).await?;
                let grains = info.get("grains").map(|g| g.to_string()).unwrap_or_else(|| "?".into());
                self.progress.note(&format!(
                    "target {} ready: {grains} grains, in {}",
                    &hash[..12],
                    human(flight.started.elapsed())
                ));
                return Ok(None);
            }
            ExitClass::Success => "exit 0 but no target file was written".to_string(),
            ExitClass::Interrupted if self.stopping => return Ok(None),
            _ => {
                let mut w = ev.record.describe();
                if let Some(l) = last_line(&dir.dir.join(rundir::STDERR_FILE)) {
                    w = format!("{w}: {l}");
                }
                w
            }
        };
        let fatal = ev.record.class() == ExitClass::BadInput || flight.attempt >= flight.max_attempts;
        if fatal || self.stopping {
            if fatal {
                self.fail_target(&hash, &format!("{} failed ({why})", flight.label)).await?;
            }
            Ok(None)
        } else {
            self.progress.note(&format!("{} failed ({why}); retrying", flight.label));
            Ok(flight.target_json.map(|json| (hash, json)))
        }
    }

    /// Fails the pending jobs on a target that cannot be used, with `msg`.
    async fn fail_target(&mut self, hash: &str, msg: &str) -> anyhow::Result<()> {
        let n = self.store.fail_target_jobs(self.sweep_id, hash, msg).await?;
        self.progress.add_failed(n);
        self.progress.set_steps_left(self.store.steps_left(self.sweep_id).await?);
        self.refresh_forecast().await?;
        self.progress.note(&format!("FAILED {msg}; {n} jobs cannot run"));
        Ok(())
    }

    /// Claims and runs jobs until none is pending and none is in flight.
    async fn run_jobs(&mut self) -> anyhow::Result<()> {
        loop {
            while !self.stopping && self.backend.in_flight() < self.backend.capacity() {
                let Some(job) = self.store.claim_next(self.sweep_id, &self.owner).await? else { break };
                let params = job.params()?;
                if self.try_adopt(&job.hash, &params, job.attempt).await? {
                    continue;
                }
                let target = self.target_path(&job.target_hash);
                if !target.is_file() {
                    let why = format!("target {} is not built", &job.target_hash[..12]);
                    self.store.begin_attempt(&job.hash, job.attempt, &self.owner, self.backend.name(), false).await?;
                    self.store.finish_attempt(&job.hash, job.attempt, None, Outcome::Fatal, Some(&why)).await?;
                    self.store.fail_job(&job.hash, false, &why).await?;
                    self.refresh_forecast().await?;
                    self.progress.job_failed(&label(&params), params.steps, &why);
                    continue;
                }
                if let Err(e) = self.start_job(&job.hash, params, job.attempt, job.failures, job.max_attempts, &target).await {
                    self.store.requeue_job(&job.hash, false, Some(&format!("{e:#}"))).await?;
                    return Err(e);
                }
            }
            self.flush().await?;
            self.progress.set_running(self.backend.in_flight());
            let Some(ev) = self.wait_event().await? else { break };
            self.progress.set_running(self.backend.in_flight());
            self.settle_event(ev).await?;
            self.progress.set_running(self.backend.in_flight());
        }
        Ok(())
    }

    /// The ETA of the local backend from what the finished jobs cost ([`Forecast`]): each
    /// pending job's estimate, each running one's less the time since its launch, spread over the
    /// workers but never below the longest job left. On SLURM the parallelism is the cluster's,
    /// unknown here: the display keeps its rate per planned step.
    async fn refresh_forecast(&mut self) -> anyhow::Result<()> {
        if self.cfg.slurm.is_some() {
            return Ok(());
        }
        let costs = self.store.job_costs(self.sweep_id).await?;
        let left = Forecast::of(&costs).map(|f| {
            let each: Vec<f64> = f
                .per_job
                .iter()
                .map(|(hash, s)| self.flights.get(hash).map_or(*s, |fl| (s - fl.started.elapsed().as_secs_f64()).max(0.0)))
                .collect();
            let longest = each.iter().copied().fold(0.0, f64::max);
            (each.iter().sum::<f64>() / self.cfg.workers.max(1) as f64).max(longest)
        });
        self.progress.set_forecast(left);
        Ok(())
    }

    /// Settles the end of a job's task.
    async fn settle_event(&mut self, ev: Event) -> anyhow::Result<()> {
        let Some(flight) = self.flights.remove(&ev.key) else { return Ok(()) };
        let params = flight.params.clone().expect("job flights carry parameters");
        let wall = flight.started.elapsed();
        let end = End { record: &ev.record, wall, recovering: false, lost: ev.lost };
        self.settle_job(&ev.key, &params, flight.attempt, flight.failures, flight.max_attempts, end).await
    }

    #[allow(clippy::too_many_arguments)]
    async fn start_job(
        &mut self,
        hash: &str,
        params: JobParams,
        attempt: i64,
        failures: i64,
        max_attempts: i64,
        target: &Path,
    ) -> anyhow::Result<()> {
        let dir = self.run_dir(hash);
        std::fs::create_dir_all(&dir.dir).with_context(|| format!("cannot create {}", dir.dir.display()))?;
        let resume = rundir::has_checkpoint(&dir.dir);
        let threads = self.cfg.threads_per_job;
        let task = TaskFile {
            kind: TaskKind::Run,
            key: hash.to_string(),
            attempt: attempt as u32,
            argv: self.engine.run_argv(&params, &self.cfg.spec.run, threads, target, &dir.dir, resume),
            env: BTreeMap::from([("RAYON_NUM_THREADS".to_string(), threads.to_string())]),
            resume,
            created_ms: now_ms(),
        };
        // task.json first: a late task of the previous attempt (a batch scheduler may start one)
        // then finds the new attempt number and does nothing, even before exit.json is removed.
        rundir::write_json_atomic(&dir.task(), &task)?;
        dir.clear_attempt_files()?;
        self.store.begin_attempt(hash, attempt, &self.owner, self.backend.name(), resume).await?;
        self.backend.launch(Task { key: hash.to_string(), dir, attempt: attempt as u32 }).await?;
        self.flights.insert(
            hash.to_string(),
            Flight {
                attempt,
                failures,
                max_attempts,
                label: label(&params),
                params: Some(params),
                target_json: None,
                started: Instant::now(),
            },
        );
        Ok(())
    }

    /// Decides what an ended attempt means for its job and records it.
    async fn settle_job(
        &mut self,
        hash: &str,
        params: &JobParams,
        attempt: i64,
        failures: i64,
        max_attempts: i64,
        end: End<'_>,
    ) -> anyhow::Result<()> {
        let End { record: rec, wall, recovering, lost } = end;
        let dir = self.run_dir(hash);
        let name = label(params);
        let engine_said = || last_line(&dir.dir.join(rundir::STDERR_FILE));
        let mut class = rec.class();
        let mut why = rec.describe();
        if class == ExitClass::Success {
            let ingested = std::fs::read_to_string(dir.result())
                .map_err(|e| format!("exit 0 but no readable result.json ({e})"))
                .and_then(|text| parse_result(&text, params).map(|(o, _)| (o, text)).map_err(|e| format!("exit 0 but {e}")));
            match ingested {
                Ok((obs, text)) => {
                    self.store.complete_job(hash, attempt, Outcome::Done, rec.exit_code, &obs, &text).await?;
                    self.write_archive().await;
                    self.refresh_forecast().await?;
                    self.progress.job_done(&name, params.steps, wall, false);
                    return Ok(());
                }
                Err(e) => {
                    class = ExitClass::Retryable;
                    why = e;
                }
            }
        } else if let Some(l) = engine_said().filter(|_| !lost) {
            // (A lost task's engine log, if any, is from an earlier attempt.)
            why = format!("{why}: {l}");
        }
        if class == ExitClass::Interrupted {
            // The time-limit warning of SLURM is part of normal operation for jobs longer than
            // the limit: counted apart, with a much larger allowance.
            let (counts, cap) = if rec.note.as_deref() == Some(USR1_NOTE) {
                (&mut self.time_limit_stops, MAX_TIME_LIMIT_STOPS)
            } else {
                (&mut self.outside_interrupts, MAX_OUTSIDE_INTERRUPTS)
            };
            let n = counts.entry(hash.to_string()).or_insert(0);
            if !(self.stopping || recovering) {
                *n += 1;
            }
            if *n <= cap {
                self.store.finish_attempt(hash, attempt, rec.exit_code, Outcome::Interrupted, Some(&why)).await?;
                self.store.requeue_job(hash, false, None).await?;
                if !(self.stopping || recovering) {
                    self.progress.note(&format!("{name}: attempt {attempt} interrupted ({why}); it continues from its checkpoint"));
                }
                return Ok(());
            }
            class = ExitClass::Retryable;
            why = format!("interrupted {n} times by outside signals");
        }
        let exhausted = failures + 1 >= max_attempts;
        if class == ExitClass::BadInput || exhausted {
            let msg = if class == ExitClass::BadInput {
                format!("engine rejected its input ({why})")
            } else {
                format!("gave up after {} failed attempts ({why})", failures + 1)
            };
            self.store.finish_attempt(hash, attempt, rec.exit_code, Outcome::Fatal, Some(&why)).await?;
            self.store.fail_job(hash, true, &msg).await?;
            self.refresh_forecast().await?;
            self.progress.job_failed(&name, params.steps, &msg);
        } else {
            let outcome = if lost { Outcome::Lost } else { Outcome::Retryable };
            self.store.finish_attempt(hash, attempt, rec.exit_code, outcome, Some(&why)).await?;
            self.store.requeue_job(hash, true, Some(&why)).await?;
            self.progress.note(&format!(
                "{name}: attempt {attempt} failed ({why}); retrying ({} of {max_attempts} failures used)",
                failures + 1
            ));
        }
        Ok(())
    }

    /// Summary, fits and plots; the exit status.
    async fn finish(mut self) -> anyhow::Result<u8> {
        // The jobs that failed or were interrupted since the last finished one.
        self.write_archive().await;
        let status = self.store.status(self.sweep_id).await?;
        let name = &self.cfg.spec.name;
        if self.stopping {
            eprintln!(
                "sweep: interrupted with {} of {} jobs done; run `sweep run {}` again to resume",
                status.done,
                status.total,
                self.cfg.spec.source_path.display()
            );
            self.store.close().await;
            return Ok(EXIT_INTERRUPTED);
        }
        eprintln!(
            "sweep: {name}: {} of {} jobs done, {} failed, {} pending, {} running elsewhere ({} attempts)",
            status.done, status.total, status.failed, status.pending, status.running, status.attempts
        );
        if status.done > 0 && self.cfg.fit {
            let (fits, spectra) = commands::fit_and_store(&self.store, self.sweep_id, None, None).await?;
            commands::emit(&commands::fit_table(&fits, &spectra, true));
            if let Some(dir) = &self.cfg.plots_dir {
                let files = commands::plot_into(&self.store, self.sweep_id, dir).await?;
                commands::emit(&format!("plots: {} ({} files)\n", dir.display(), files.len()));
            }
        }
        self.store.close().await;
        Ok(if status.failed > 0 { 1 } else { 0 })
    }
}

#[cfg(test)]
mod tests {
    use super::target_difference;
    use serde_json::json;

    /// Fields both descriptions have decide; a field only one has (an engine that reports more)
    /// does not; an unreadable record has nothing to compare.
    #[test]
    fn a_target_differs_in_the_fields_both_descriptions_have() {
        let old = r#"{"grains": 68746, "mean_coordination": 2.757}"#;
        assert_eq!(target_difference(old, &json!({"grains": 68746, "mean_coordination": 2.757, "isolated_fraction": 0.003})), None);
        assert_eq!(target_difference(old, &json!({"grains": 68746})), None);
        assert_eq!(target_difference(old, &json!({"grains": 68745, "mean_coordination": 2.757})).as_deref(), Some("grains 68746 → 68745"));
        assert_eq!(target_difference("null", &json!({"grains": 1})), None);
        let long = format!(r#"{{"profile": [{}]}}"#, vec!["0.3"; 40].join(","));
        let d = target_difference(&long, &json!({"profile": [0.31]})).unwrap();
        assert!(d.starts_with("profile [0.3,0.3") && d.contains("… → [0.31]"), "{d}");
    }
}
