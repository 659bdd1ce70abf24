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
    /// Planned steps of the jobs not yet finished or failed.
    steps_left: u64,
    /// Planned steps of the jobs finished by this invocation (the rate ETA uses only these).
    steps_here: u64,
    /// Wall time left as forecast from the finished jobs' cost, and when it was forecast
    /// ([`Progress::set_forecast`]); the ETA then counts down from it.
    forecast: Option<(f64, Instant)>,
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
    /// Starts the display with the counts found in the database and the planned steps of the
    /// jobs left.
    pub fn new(total: u64, done: u64, failed: u64, steps_left: u64) -> Progress {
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
            steps_left,
            steps_here: 0,
            forecast: None,
        };
        p.refresh();
        p
    }

    fn eta(&self) -> String {
        let left = self.total.saturating_sub(self.done + self.failed);
        if left == 0 {
            return "0s".into();
        }
        let forecast = self.forecast.map(|(s, at)| (s - at.elapsed().as_secs_f64()).max(0.0));
        match forecast.or_else(|| eta_s(self.started.elapsed().as_secs_f64(), self.steps_here, self.steps_left)) {
            Some(s) => human(Duration::from_secs_f64(s)),
            None => "--".into(),
        }
    }

    /// The wall time left as forecast now (s; `orchestrator::forecast`), which the ETA prefers
    /// to this invocation's rate per planned step; `None` keeps the rate.
    pub fn set_forecast(&mut self, left_s: Option<f64>) {
        self.forecast = left_s.filter(|s| s.is_finite()).map(|s| (s, Instant::now()));
        self.refresh();
    }

    /// The planned steps left, recounted (after jobs failed together).
    pub fn set_steps_left(&mut self, steps: u64) {
        self.steps_left = steps;
        self.refresh();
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

    /// A job of `steps` planned steps finished.
    pub fn job_done(&mut self, label: &str, steps: u64, wall: Duration, adopted: bool) {
        self.done += 1;
        self.steps_left = self.steps_left.saturating_sub(steps);
        if !adopted {
            self.steps_here += steps;
        }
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

    /// A job of `steps` planned steps failed for good.
    pub fn job_failed(&mut self, label: &str, steps: u64, why: &str) {
        self.failed += 1;
        self.steps_left = self.steps_left.saturating_sub(steps);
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

/// Seconds left without a forecast: the wall time this invocation took per planned step of the jobs it finished,
/// times the planned steps left (`None` before its first job). By steps, not by jobs: a study's
/// first jobs may be snapshot runs of 1e4 steps before impacts of 4e5, and a count of jobs then
/// promised a fraction of the real time. Parallel workers are in the measured rate already.
fn eta_s(elapsed_s: f64, steps_here: u64, steps_left: u64) -> Option<f64> {
    (steps_here > 0).then(|| elapsed_s / steps_here as f64 * steps_left as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_eta_scales_with_the_planned_steps_left() {
        assert_eq!(eta_s(60.0, 0, 400_000), None);
        // A 1e4-step snapshot in 60 s, then 4e5 + 1e4 steps left: 2460 s (by jobs it would have
        // said 2 × 60 s).
        assert_eq!(eta_s(60.0, 10_000, 410_000), Some(2460.0));
        assert_eq!(eta_s(60.0, 10_000, 0), Some(0.0));
    }

    #[test]
    fn finished_and_failed_jobs_leave_the_steps_left() {
        let mut p = Progress::new(3, 0, 0, 900);
        p.job_done("a", 100, Duration::ZERO, true);
        assert_eq!((p.steps_left, p.steps_here), (800, 0), "an adopted job is not timed here");
        p.job_done("b", 300, Duration::ZERO, false);
        assert_eq!((p.steps_left, p.steps_here), (500, 300));
        p.job_failed("c", 500, "bad input");
        assert_eq!((p.steps_left, p.done, p.failed), (0, 2, 1));
        assert_eq!(p.eta(), "0s");
    }

    #[test]
    fn a_forecast_overrides_the_rate_and_counts_down() {
        let mut p = Progress::new(3, 0, 0, 900);
        assert_eq!(p.eta(), "--", "no job finished, no forecast");
        p.set_forecast(Some(7199.5));
        assert_eq!(p.eta(), "1h59m", "the forecast, not the rate (none yet)");
        // Forecast 40 s ago at 100 s: 60 s less a moment.
        p.forecast = Some((100.0, Instant::now() - Duration::from_secs(40)));
        assert_eq!(p.eta(), "59s", "it counts down");
        p.set_forecast(None);
        assert_eq!(p.eta(), "--");
    }
}
