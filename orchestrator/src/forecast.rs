//! What the unfinished jobs of a sweep will cost, from what its finished jobs cost.
//!
//! Why not planned steps times this invocation's rate (the progress display's first ETA): in fast
//! mode a job's length depends on its cell — an impact at 150 m/s settles and stops after
//! 9–15 µs, one at 10 m/s runs on to 19–20 µs — and a job resumed from a checkpoint finishes in
//! a fraction of its planned time, so on the paper grid that estimate swung between 14 and 64 h
//! within one session. Here each unfinished job is costed as the finished job nearest to it: the
//! same planned length first, then the same speed (which sets when the impact settles), then the
//! same projectile size, by distance in the logarithms of the three.

use crate::store::JobRow;
use serde_json::Value;

/// The cost of the unfinished jobs of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct Forecast {
    /// Σ over the unfinished (pending or running) jobs of their estimated run time on one
    /// worker (s). A running job is counted whole: its progress since its last checkpoint is
    /// not in the database.
    pub worker_s_left: f64,
    /// Unfinished jobs.
    pub unfinished: usize,
    /// Finished jobs whose cost the estimate rests on.
    pub basis: usize,
    /// Each unfinished job's hash and estimated run time (s), in the order of the rows.
    pub per_job: Vec<(String, f64)>,
}

/// The run time of a finished job on one worker (s): the engine's wall time of its last launch,
/// scaled to all its steps when it was resumed from a checkpoint (`run.wall_s`, `run.steps`,
/// `run.resumed_from_step` of result.json). `None` without those records.
pub fn worker_seconds(row: &JobRow) -> Option<f64> {
    let result: Value = serde_json::from_str(row.result_json.as_deref()?).ok()?;
    let run = result.get("run")?;
    let wall_s = run.get("wall_s")?.as_f64().filter(|w| w.is_finite() && *w > 0.0)?;
    let steps = run.get("steps")?.as_f64().filter(|s| *s > 0.0)?;
    let resumed = run.get("resumed_from_step").and_then(Value::as_f64).unwrap_or(0.0);
    (steps > resumed).then(|| wall_s * steps / (steps - resumed))
}

/// Distance between two jobs' cells: planned steps weigh most, then speed, then N_p (see the
/// module doc), each as the difference of logarithms.
fn distance(a: &JobRow, b: &JobRow) -> f64 {
    let ln = |x: f64| x.max(1e-300).ln();
    4.0 * (ln(a.steps as f64) - ln(b.steps as f64)).abs() + 2.0 * (ln(a.v_m_s) - ln(b.v_m_s)).abs() + (ln(a.np as f64) - ln(b.np as f64)).abs()
}

impl Forecast {
    /// The forecast over a sweep's rows (`Store::rows`); `None` while no finished job records
    /// its run time. Each unfinished job takes the cost of the nearest finished one (the first
    /// in queue order on a tie), scaled by their planned steps.
    pub fn of(rows: &[JobRow]) -> Option<Forecast> {
        let basis: Vec<(&JobRow, f64)> = rows.iter().filter(|r| r.state == "done").filter_map(|r| Some((r, worker_seconds(r)?))).collect();
        if basis.is_empty() {
            return None;
        }
        let unfinished: Vec<&JobRow> = rows.iter().filter(|r| r.state == "pending" || r.state == "running").collect();
        let per_job: Vec<(String, f64)> = unfinished
            .iter()
            .map(|job| {
                let (near, cost) = basis.iter().min_by(|x, y| distance(job, x.0).total_cmp(&distance(job, y.0))).expect("a finished job");
                (job.hash.clone(), cost * job.steps as f64 / (near.steps as f64).max(1.0))
            })
            .collect();
        Some(Forecast { worker_s_left: per_job.iter().map(|(_, s)| s).sum(), unfinished: unfinished.len(), basis: basis.len(), per_job })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(np: i64, v: f64, steps: i64, state: &str, run: Option<Value>) -> JobRow {
        JobRow {
            np,
            v_m_s: v,
            steps,
            state: state.into(),
            result_json: run.map(|r| serde_json::json!({ "run": r }).to_string()),
            ..JobRow::default()
        }
    }

    #[test]
    fn a_resumed_job_costs_its_last_launch_scaled_to_all_its_steps() {
        let whole = job(50, 10.0, 400_000, "done", Some(serde_json::json!({"wall_s": 100.0, "steps": 380_000})));
        assert_eq!(worker_seconds(&whole), Some(100.0));
        let resumed = job(50, 10.0, 400_000, "done", Some(serde_json::json!({"wall_s": 50.0, "steps": 400_000, "resumed_from_step": 300_000})));
        assert_eq!(worker_seconds(&resumed), Some(200.0));
        let adopted = job(50, 10.0, 400_000, "done", Some(serde_json::json!({"wall_s": 50.0, "steps": 400_000, "resumed_from_step": 400_000})));
        assert_eq!(worker_seconds(&adopted), None, "no steps run: no rate");
        assert_eq!(worker_seconds(&job(50, 10.0, 400_000, "done", None)), None);
    }

    #[test]
    fn each_unfinished_job_costs_as_the_nearest_finished_one() {
        let run = |wall: f64, steps: i64| Some(serde_json::json!({"wall_s": wall, "steps": steps}));
        let rows = vec![
            job(50, 10.0, 400_000, "done", run(3000.0, 400_000)),
            job(50, 150.0, 400_000, "done", run(1000.0, 200_000)),
            job(50, 150.0, 40_000, "done", run(50.0, 40_000)),
            job(500, 10.0, 400_000, "pending", None),  // the speed decides: 3000
            job(5, 200.0, 400_000, "running", None),   // nearest in speed: 1000
            job(50, 150.0, 20_000, "pending", None),   // the short run, half its steps: 25
            job(50, 25.0, 400_000, "failed", None),    // not counted
        ];
        let f = Forecast::of(&rows).expect("finished jobs with run times");
        assert_eq!((f.unfinished, f.basis), (3, 3));
        assert!((f.worker_s_left - 4025.0).abs() < 1e-9, "{}", f.worker_s_left);
        let each: Vec<f64> = f.per_job.iter().map(|(_, s)| *s).collect();
        assert_eq!(each, vec![3000.0, 1000.0, 25.0]);
        assert_eq!(Forecast::of(&rows[3..]), None, "nothing finished: no forecast");
    }
}
