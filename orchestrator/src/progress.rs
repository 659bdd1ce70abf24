//! The overall progress display on stderr: a bar (jobs done of total, running, failed, ETA) on a
//! terminal, plain lines otherwise (logs, CI, tests).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Progress of one `sweep run`.
pub struct Progress {
    bar: Option<ProgressBar>,
    total: u64,
    done: u64,
    failed: u64,
    running: u64,
    started: Instant,
    /// Jobs finished by this invocation (the ETA uses only these).
    finished_here: u64,
}

/// "1h02m", "3m05s", "12s".
pub fn human(d: Duration) -> String {
    let s = d.as_secs();
    if s >= 3600 {
        format!("{}h{:02}m", s / 3600, (s % 3600) / 60)
    } else if s >= 60 {
        format!("{}m{:02}s", s / 60, s % 60)
    } else if s >= 10 {
        format!("{s}s")
    } else {
        format!("{:.1}s", d.as_secs_f64())
    }
}

impl Progress {
    /// Starts the display with the counts found in the database.
    pub fn new(total: u64, done: u64, failed: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{spinner} [{elapsed_precise}] {bar:32.cyan/blue} {pos}/{len} jobs · {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            bar.set_position(done);
            bar.enable_steady_tick(Duration::from_millis(250));
            bar
        });
        let p = Progress {
            bar,
            total,
            done,
            failed,
            running: 0,
            started: Instant::now(),
            finished_here: 0,
        };
        p.refresh();
        p
    }

    fn eta(&self) -> String {
        let left = self.total.saturating_sub(self.done + self.failed);
        if left == 0 {
            return "0s".into();
        }
        if self.finished_here == 0 {
            return "--".into();
        }
        let per_job = self.started.elapsed().as_secs_f64() / self.finished_here as f64;
        human(Duration::from_secs_f64(per_job * left as f64))
    }

    fn summary(&self) -> String {
        format!("{} running · {} failed · ETA {}", self.running, self.failed, self.eta())
    }

    fn refresh(&self) {
        if let Some(bar) = &self.bar {
            bar.set_position(self.done);
            bar.set_message(self.summary());
        }
    }

    /// A line above the bar (or on stderr).
    pub fn note(&self, msg: &str) {
        match &self.bar {
            Some(bar) => bar.println(format!("sweep: {msg}")),
            None => eprintln!("sweep: {msg}"),
        }
    }

    /// Jobs currently running.
    pub fn set_running(&mut self, n: usize) {
        self.running = n as u64;
        self.refresh();
    }

    /// A job finished.
    pub fn job_done(&mut self, label: &str, wall: Duration, adopted: bool) {
        self.done += 1;
        self.finished_here += u64::from(!adopted);
        let how = if adopted { "found done".to_string() } else { format!("in {}", human(wall)) };
        let line = format!("[{}/{}] done {label} {how} · {}", self.done, self.total, self.summary());
        match &self.bar {
            Some(_) => self.refresh(),
            None => eprintln!("sweep: {line}"),
        }
    }

    /// Jobs failed together (e.g. on a target that cannot be built).
    pub fn add_failed(&mut self, n: u64) {
        self.failed += n;
        self.refresh();
    }

    /// A job failed for good.
    pub fn job_failed(&mut self, label: &str, why: &str) {
        self.failed += 1;
        self.note(&format!("FAILED {label}: {why}"));
        self.refresh();
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
