//! What the unfinished jobs of a sweep will cost, from what its finished jobs cost.
//!
//! Why not planned steps times this invocation's rate (the progress display's first ETA): in fast
//! mode a job's length depends on its cell — an impact at 150 m/s settles and stops after
//! 9–15 µs, one at 10 m/s runs on to 19–20 µs — and a job resumed from a checkpoint finishes in
//! a fraction of its planned time, so on the paper grid that estimate swung between 14 and 64 h
//! within one session. Here each unfinished job is costed as the finished job nearest to it: the
//! same planned length first, then the same speed (which sets when the impact settles), then the
//! same projectile size, by distance in the logarithms of the three.

/// One job of a sweep as the forecast sees it (`queries/job_costs.sql`).
#[derive(Debug, Clone, Default, PartialEq, sqlx::FromRow)]
pub struct JobCost {
    /// Job hash.
    pub hash: String,
    /// Projectile grains.
    pub np: i64,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Planned steps.
    pub steps: i64,
    /// "pending", "running", "done" or "failed".
    pub state: String,
    /// Steps the finished run simulated (fast mode stops early; `run.steps` of result.json).
    pub run_steps: Option<f64>,
    /// Target grains of the finished run.
    pub target_grains: Option<f64>,
    /// The engine's rate over its last launch (grain-steps per second; `run.particle_steps_per_s`).
    pub particle_steps_per_s: Option<f64>,
}

impl JobCost {
    /// The run time of a finished job on one worker (s): all its simulated steps at the rate of
    /// its last launch, `run_steps × (target grains + N_p) / rate` — the engine's rate counts every
    /// grain, and a job resumed from a checkpoint is costed whole. `None` without those records.
    pub fn worker_s(&self) -> Option<f64> {
        let rate = self.particle_steps_per_s.filter(|r| r.is_finite() && *r > 0.0)?;
        let steps = self.run_steps.filter(|s| *s > 0.0)?;
        Some(steps * (self.target_grains? + self.np as f64) / rate)
    }

    /// Distance between two jobs' cells: planned steps weigh most, then speed, then N_p (see the
    /// module doc), each as the difference of logarithms.
    fn distance(&self, other: &JobCost) -> f64 {
        let ln = |x: f64| x.max(1e-300).ln();
        4.0 * (ln(self.steps as f64) - ln(other.steps as f64)).abs()
            + 2.0 * (ln(self.v_m_s) - ln(other.v_m_s)).abs()
            + (ln(self.np as f64) - ln(other.np as f64)).abs()
    }
}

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

impl Forecast {
    /// The forecast over a sweep's jobs (`Store::job_costs`); `None` while no finished job
    /// records its cost. Each unfinished job takes the cost of the nearest finished one (the
    /// first in queue order on a tie), scaled by their planned steps.
    pub fn of(jobs: &[JobCost]) -> Option<Forecast> {
        let basis: Vec<(&JobCost, f64)> = jobs.iter().filter(|j| j.state == "done").filter_map(|j| Some((j, j.worker_s()?))).collect();
        if basis.is_empty() {
            return None;
        }
        let unfinished: Vec<&JobCost> = jobs.iter().filter(|j| j.state == "pending" || j.state == "running").collect();
        let per_job: Vec<(String, f64)> = unfinished
            .iter()
            .map(|job| {
                let (near, cost) = basis.iter().min_by(|x, y| job.distance(x.0).total_cmp(&job.distance(y.0))).expect("a finished job");
                (job.hash.clone(), cost * job.steps as f64 / (near.steps as f64).max(1.0))
            })
            .collect();
        Some(Forecast { worker_s_left: per_job.iter().map(|(_, s)| s).sum(), unfinished: unfinished.len(), basis: basis.len(), per_job })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A job; a finished one costs `cost_s` at 1e6 grain-steps/s on 999 target grains.
    fn job(np: i64, v: f64, steps: i64, state: &str, run: Option<(f64, f64)>) -> JobCost {
        let (run_steps, cost_s) = run.unzip();
        JobCost {
            hash: format!("{np}-{v}-{steps}"),
            np,
            v_m_s: v,
            steps,
            state: state.into(),
            run_steps,
            target_grains: run.map(|_| 999.0),
            particle_steps_per_s: run_steps.zip(cost_s).map(|(s, c)| s * (999.0 + np as f64) / c),
        }
    }

    #[test]
    fn a_finished_job_costs_all_its_steps_at_its_rate() {
        let j = JobCost { np: 1, run_steps: Some(380_000.0), target_grains: Some(68_746.0), particle_steps_per_s: Some(1e7), ..JobCost::default() };
        assert!((j.worker_s().unwrap() - 380_000.0 * 68_747.0 / 1e7).abs() < 1e-9);
        assert_eq!(JobCost { particle_steps_per_s: None, ..j.clone() }.worker_s(), None, "no rate recorded");
        assert_eq!(JobCost { run_steps: Some(0.0), ..j }.worker_s(), None, "no steps run");
    }

    #[test]
    fn each_unfinished_job_costs_as_the_nearest_finished_one() {
        let rows = vec![
            job(50, 10.0, 400_000, "done", Some((400_000.0, 3000.0))),
            job(50, 150.0, 400_000, "done", Some((200_000.0, 1000.0))),
            job(50, 150.0, 40_000, "done", Some((40_000.0, 50.0))),
            job(500, 10.0, 400_000, "pending", None), // the speed decides: 3000
            job(5, 200.0, 400_000, "running", None),  // nearest in speed: 1000
            job(50, 150.0, 20_000, "pending", None),  // the short run, half its steps: 25
            job(50, 25.0, 400_000, "failed", None),   // not counted
        ];
        let f = Forecast::of(&rows).expect("finished jobs with costs");
        assert_eq!((f.unfinished, f.basis), (3, 3));
        let each: Vec<f64> = f.per_job.iter().map(|(_, s)| *s).collect();
        for (got, want) in each.iter().zip([3000.0, 1000.0, 25.0]) {
            assert!((got - want).abs() < 1e-9, "{each:?}");
        }
        assert!((f.worker_s_left - 4025.0).abs() < 1e-9, "{}", f.worker_s_left);
        assert_eq!(f.per_job[0].0, "500-10-400000");
        assert_eq!(Forecast::of(&rows[3..]), None, "nothing finished: no forecast");
    }
}
