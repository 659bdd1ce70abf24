//! `sweep worker DIR`: runs the engine command of `DIR/task.json` and reports through files.
//!
//! This is the one worker path of every backend. It never opens the database. While the engine
//! runs it rewrites `worker.json` (pids, heartbeat) every two seconds; when the engine ends it
//! writes `exit.json` (status, signal, times) atomically and exits with the engine's status.
//! SIGTERM and SIGINT are forwarded to the engine as SIGTERM and SIGUSR1 as SIGUSR1 (the engine
//! then checkpoints and exits 75). With `--watch-stdin`, end of input — the orchestrator died —
//! is treated like SIGTERM. An engine that does not stop within the grace time is killed.
//! With `--attempt N` (batch backends) it runs only if `task.json` is still attempt N, that
//! attempt has no exit record, and no other worker has claimed it (`.attempt-N.claim`, created
//! exclusively): a task that the scheduler starts late, twice, or after the orchestrator has
//! moved on to a new attempt exits 0 without touching anything.

use crate::cli::WorkerArgs;
use orchestrator::now_ms;
use orchestrator::procs::{self, Sig};
use orchestrator::rundir::{self, ExitRecord, Heartbeat, RunDir, TaskFile};
use std::io::{Read, Write};
use std::os::unix::process::ExitStatusExt;
use std::process::Stdio;
use std::time::Duration;
use tokio::signal::unix::{SignalKind, signal};

/// Time the engine gets to write its checkpoint after being asked to stop.
const GRACE: Duration = Duration::from_secs(120);

/// Runs the worker; returns the process exit status.
pub fn main(args: WorkerArgs) -> i32 {
    let rt = match tokio::runtime::Builder::new_current_thread().enable_all().build() {
        Ok(rt) => rt,
        Err(e) => {
            eprintln!("sweep worker: {e}");
            return 1;
        }
    };
    rt.block_on(run(args))
}

/// Why attempt `n` must not run here, if it must not; otherwise claims it for this worker.
fn superseded(rd: &RunDir, task: &TaskFile, n: u32) -> Option<String> {
    if task.attempt != n {
        return Some(format!("attempt {n} was superseded by attempt {}", task.attempt));
    }
    if rd.exit_record(n).is_some() {
        return Some(format!("attempt {n} has already ended"));
    }
    let claim = rd.dir.join(format!(".attempt-{n}.claim"));
    let who = format!(
        "{} pid {} slurm {}_{}\n",
        procs::hostname(),
        std::process::id(),
        std::env::var("SLURM_ARRAY_JOB_ID").unwrap_or_default(),
        std::env::var("SLURM_ARRAY_TASK_ID").unwrap_or_default()
    );
    // O_EXCL creation is atomic, also on NFS (v3 and later): one worker per attempt.
    match std::fs::OpenOptions::new().write(true).create_new(true).open(&claim) {
        Ok(mut f) => {
            let _ = f.write_all(who.as_bytes());
            None
        }
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            let by = std::fs::read_to_string(&claim).unwrap_or_default();
            Some(format!("attempt {n} was already started by another worker ({})", by.trim()))
        }
        Err(e) => Some(format!("cannot claim attempt {n} ({}: {e})", claim.display())),
    }
}

fn open_append(path: &std::path::Path) -> std::io::Result<std::fs::File> {
    std::fs::OpenOptions::new().create(true).append(true).open(path)
}

async fn run(args: WorkerArgs) -> i32 {
    let rd = RunDir::new(&args.dir);
    let task: TaskFile = match rundir::read_json(&rd.task()) {
        Ok(Some(t)) => t,
        Ok(None) => {
            eprintln!("sweep worker: no readable {}", rd.task().display());
            return 2;
        }
        Err(e) => {
            eprintln!("sweep worker: {}: {e}", rd.task().display());
            return 2;
        }
    };
    if let Some(n) = args.attempt {
        if let Some(why) = superseded(&rd, &task, n) {
            eprintln!("sweep worker: {}: {why}; nothing to do", rd.dir.display());
            return 0;
        }
    }
    let started_ms = now_ms();
    let finish = |code: Option<i32>, sig: Option<i32>, note: Option<String>| {
        let rec = ExitRecord {
            attempt: task.attempt,
            exit_code: code,
            signal: sig,
            resumed: task.resume,
            started_ms,
            ended_ms: now_ms(),
            note,
        };
        if let Err(e) = rundir::write_json_atomic(&rd.exit(), &rec) {
            eprintln!("sweep worker: cannot write {}: {e}", rd.exit().display());
        }
        code.unwrap_or(1)
    };

    let (stdout, stderr) = match (open_append(&rd.dir.join(rundir::STDOUT_FILE)), open_append(&rd.dir.join(rundir::STDERR_FILE))) {
        (Ok(o), Ok(mut e)) => {
            let _ = writeln!(e, "== sweep worker: attempt {}{} ==", task.attempt, if task.resume { " (resume)" } else { "" });
            (o, e)
        }
        (Err(e), _) | (_, Err(e)) => return finish(Some(1), None, Some(format!("cannot open engine logs: {e}"))),
    };
    let Some((program, rest)) = task.argv.split_first() else {
        return finish(Some(2), None, Some("task.json has an empty argv".into()));
    };
    let mut child = match tokio::process::Command::new(program)
        .args(rest)
        .envs(&task.env)
        .current_dir(&rd.dir)
        .stdin(Stdio::null())
        .stdout(Stdio::from(stdout))
        .stderr(Stdio::from(stderr))
        .spawn()
    {
        Ok(c) => c,
        Err(e) => return finish(Some(1), None, Some(format!("cannot start {program}: {e}"))),
    };
    let engine_pid = child.id().unwrap_or(0);
    let host = procs::hostname();
    let beat = |at: i64| Heartbeat {
        attempt: task.attempt,
        worker_pid: std::process::id(),
        engine_pid: Some(engine_pid),
        host: host.clone(),
        started_ms,
        heartbeat_ms: at,
    };
    let _ = rundir::write_json_atomic(&rd.heartbeat(), &beat(now_ms()));

    let (mut term, mut int, mut usr1) = match (
        signal(SignalKind::terminate()),
        signal(SignalKind::interrupt()),
        signal(SignalKind::user_defined1()),
    ) {
        (Ok(a), Ok(b), Ok(c)) => (a, b, c),
        _ => {
            procs::signal(engine_pid, Sig::SIGTERM);
            let _ = child.wait().await;
            return finish(Some(1), None, Some("cannot install signal handlers".into()));
        }
    };
    // End of standard input = the orchestrator is gone. A plain thread, because a blocking read
    // in tokio's pool would keep the runtime from shutting down.
    let (eof_tx, mut eof_rx) = tokio::sync::mpsc::channel::<()>(1);
    if args.watch_stdin {
        std::thread::spawn(move || {
            let mut buf = [0u8; 256];
            let mut stdin = std::io::stdin();
            loop {
                match stdin.read(&mut buf) {
                    Ok(0) | Err(_) => break,
                    Ok(_) => continue,
                }
            }
            let _ = eof_tx.blocking_send(());
        });
    } else {
        drop(eof_tx);
    }
    let mut watching = args.watch_stdin;
    let mut note: Option<String> = None;
    let mut deadline: Option<tokio::time::Instant> = None;
    let mut tick = tokio::time::interval(Duration::from_secs(2));
    let status = loop {
        let stop = |why: &str, sig: Sig, note: &mut Option<String>, deadline: &mut Option<tokio::time::Instant>| {
            procs::signal(engine_pid, sig);
            note.get_or_insert_with(|| why.to_string());
            deadline.get_or_insert_with(|| tokio::time::Instant::now() + GRACE);
        };
        tokio::select! {
            st = child.wait() => break st,
            _ = term.recv() => stop("stopped by SIGTERM", Sig::SIGTERM, &mut note, &mut deadline),
            _ = int.recv() => stop("stopped by SIGINT", Sig::SIGTERM, &mut note, &mut deadline),
            _ = usr1.recv() => stop("stopped by SIGUSR1", Sig::SIGUSR1, &mut note, &mut deadline),
            got = eof_rx.recv(), if watching => {
                watching = false;
                if got.is_some() {
                    stop("orchestrator gone", Sig::SIGTERM, &mut note, &mut deadline);
                }
            }
            _ = tick.tick() => {
                let _ = rundir::write_json_atomic(&rd.heartbeat(), &beat(now_ms()));
                if deadline.is_some_and(|d| tokio::time::Instant::now() >= d) {
                    procs::signal(engine_pid, Sig::SIGKILL);
                }
            }
        }
    };
    let code = match status {
        Ok(s) => finish(s.code(), s.signal(), note),
        Err(e) => finish(Some(1), None, Some(format!("lost the engine: {e}"))),
    };
    // Exit now: the stdin thread may still be blocked in read.
    std::process::exit(code)
}
