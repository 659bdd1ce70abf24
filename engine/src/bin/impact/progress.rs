//! Progress on stderr: an indicatif bar on a terminal, plain lines every few seconds otherwise
//! (so logs of batch jobs stay readable).

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Reports progress of a run measured in steps.
pub struct Progress {
    bar: Option<ProgressBar>,
    started: Instant,
    last_line: Instant,
    start_step: u64,
    label: String,
}

impl Progress {
    /// A reporter for `total` steps, starting at `start_step` (non-zero when resuming).
    pub fn new(label: &str, total: u64, start_step: u64) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = ProgressBar::new(total);
            bar.set_style(
                ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} steps  {msg}  ETA {eta}")
                    .expect("template")
                    .progress_chars("=> "),
            );
            bar.set_prefix(label.to_string());
            bar.set_position(start_step);
            bar
        });
        Self { bar, started: Instant::now(), last_line: Instant::now(), start_step, label: label.to_string() }
    }

    /// Updates with the current step and simulated time.
    pub fn update(&mut self, step: u64, total: u64, simulated_s: f64) {
        let elapsed = self.started.elapsed().as_secs_f64().max(1e-9);
        let rate = (step - self.start_step) as f64 / elapsed;
        let eta = if rate > 0.0 { (total - step) as f64 / rate } else { f64::INFINITY };
        if let Some(bar) = &self.bar {
            if step % 50 == 0 || step == total {
                bar.set_position(step);
                bar.set_message(format!("t = {:.3} µs, {:.0} steps/s", simulated_s * 1e6, rate));
            }
        } else if self.last_line.elapsed() >= Duration::from_secs(5) || step == total {
            self.last_line = Instant::now();
            eprintln!(
                "{}: step {step}/{total} ({:.1} %), t = {:.3} µs, {:.0} steps/s, ETA {:.0} s",
                self.label,
                100.0 * step as f64 / total as f64,
                simulated_s * 1e6,
                rate,
                eta
            );
        }
    }

    /// A phase message (target building).
    pub fn phase(&mut self, phase: &str, fraction: f64) {
        if let Some(bar) = &self.bar {
            bar.set_position((fraction * bar.length().unwrap_or(1) as f64) as u64);
            bar.set_message(phase.to_string());
        } else if self.last_line.elapsed() >= Duration::from_secs(5) || fraction == 0.0 {
            self.last_line = Instant::now();
            eprintln!("{}: {phase} ({:.0} %)", self.label, 100.0 * fraction);
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
