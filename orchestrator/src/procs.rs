//! Worker processes: liveness and signals, through `/proc` and `nix` (no `unsafe`).
//!
//! A pid alone can be reused after its process exits, so liveness checks can require that the
//! process's command line contains a marker (the run directory's path), which a reused pid would
//! not have.

use nix::sys::signal::{Signal, kill, killpg};
use nix::unistd::Pid;
use std::time::Duration;

pub use nix::sys::signal::Signal as Sig;

/// Whether `pid` is a live process (not a zombie) whose command line contains `marker`, if given.
pub fn alive(pid: u32, marker: Option<&str>) -> bool {
    if pid == 0 {
        return false;
    }
    let Ok(stat) = std::fs::read_to_string(format!("/proc/{pid}/stat")) else { return false };
    // The state letter follows the parenthesised command name, which may itself contain ')'.
    let state = stat.rsplit_once(')').and_then(|(_, rest)| rest.trim_start().chars().next());
    if matches!(state, Some('Z') | Some('X') | None) {
        return false;
    }
    match marker {
        None => true,
        Some(m) => std::fs::read(format!("/proc/{pid}/cmdline"))
            .map(|c| {
                let text = String::from_utf8_lossy(&c).replace('\0', " ");
                text.contains(m)
            })
            .unwrap_or(false),
    }
}

/// Sends `sig` to one process; false if it does not exist.
pub fn signal(pid: u32, sig: Signal) -> bool {
    i32::try_from(pid).is_ok_and(|p| p > 0 && kill(Pid::from_raw(p), sig).is_ok())
}

/// Sends `sig` to a process group (workers lead their own group); false if there is none.
pub fn signal_group(pgid: u32, sig: Signal) -> bool {
    i32::try_from(pgid).is_ok_and(|p| p > 1 && killpg(Pid::from_raw(p), sig).is_ok())
}

/// Waits until `pid` (with `marker`) is gone, polling; true if it went within `timeout`.
pub async fn wait_gone(pid: u32, marker: Option<&str>, timeout: Duration) -> bool {
    let start = std::time::Instant::now();
    while alive(pid, marker) {
        if start.elapsed() >= timeout {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    true
}

/// SIGTERM, wait up to `grace`, then SIGKILL: ends a process that may be writing a checkpoint.
pub async fn terminate(pid: u32, marker: Option<&str>, grace: Duration) {
    if !alive(pid, marker) {
        return;
    }
    signal(pid, Signal::SIGTERM);
    if !wait_gone(pid, marker, grace).await {
        signal(pid, Signal::SIGKILL);
        wait_gone(pid, marker, Duration::from_secs(5)).await;
    }
}

/// This machine's host name (for claims and heartbeats).
pub fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "localhost".to_string())
}
