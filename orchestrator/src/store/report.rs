//! Read side of the store (status, rows, attempts) and the fits tables.

use super::{Store, StoreError};
use crate::now_ms;
use serde::Serialize;
use std::collections::BTreeMap;

/// Job counts of a sweep by state, and attempts by outcome.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StatusCounts {
    /// Jobs in the sweep.
    pub total: i64,
    /// Finished and ingested.
    pub done: i64,
    /// Claimed by an orchestrator.
    pub running: i64,
    /// Waiting (new, retried or interrupted).
    pub pending: i64,
    /// Given up (bad input or retry budget exhausted).
    pub failed: i64,
    /// Retryable failures charged to the jobs' budgets, summed.
    pub failures: i64,
    /// Attempts (launches and adoptions), summed.
    pub attempts: i64,
    /// Attempts by outcome.
    pub attempts_by_outcome: BTreeMap<String, i64>,
}

/// One job of a sweep with its result, if any (`sweep results`).
#[derive(Debug, Clone, Default, PartialEq, sqlx::FromRow)]
#[allow(missing_docs)]
pub struct JobRow {
    pub hash: String,
    pub params_json: String,
    pub np: i64,
    pub v_m_s: f64,
    pub shift_x_m: f64,
    pub shift_y_m: f64,
    pub seed: i64,
    pub steps: i64,
    pub dt_s: f64,
    pub state: String,
    pub attempt: i64,
    pub failures: i64,
    pub last_error: Option<String>,
    pub position: i64,
    pub impact_index: i64,
    pub spectrum: bool,
    pub snapshot: bool,
    pub impact_energy_j: Option<f64>,
    pub volume_m3: Option<f64>,
    pub depth_m: Option<f64>,
    pub radius_m: Option<f64>,
    pub aspect_ratio: Option<f64>,
    pub ellipsoid_volume_m3: Option<f64>,
    pub ejecta_yield: Option<f64>,
    pub from_projectile: Option<f64>,
    pub from_target: Option<f64>,
    pub spectrum_u_j: Option<f64>,
    pub mean_origin_depth_m: Option<f64>,
    pub energy_fraction: Option<f64>,
    pub target_grains: Option<f64>,
    pub target_filling_factor: Option<f64>,
    pub target_mean_coordination: Option<f64>,
    pub surface_z_m: Option<f64>,
    pub wall_s: Option<f64>,
    pub particle_steps_per_s: Option<f64>,
    pub engine_version: Option<String>,
    pub ingestions: Option<i64>,
    pub result_json: Option<String>,
    /// The crater reaches the volume slab's lower face ([`crate::frame`]); set by [`Store::rows`].
    #[sqlx(skip)]
    pub box_limited: bool,
}

impl JobRow {
    /// The monomer radius in grain radii of a `[[monomers]]` run (its `--monomer-radius`), or
    /// `None` for an aggregate projectile.
    pub fn monomer_radius_factor(&self) -> Option<f64> {
        let (_, params) = crate::identity::parse_job_json(&self.params_json).ok()?;
        crate::spec::monomer_radius_of(&params.extra_args)
    }

    /// Whether the row is an impact of the study's grid: not a snapshot run (an impact's state at
    /// an earlier time) nor a monomer run (another projectile).
    pub fn is_grid_impact(&self) -> bool {
        !self.snapshot && self.monomer_radius_factor().is_none()
    }

    /// Whether the run left a crater that the measurement resolves ([`crate::fit::crater_resolved`])
    /// and that is not box-limited ([`crate::frame`]): only then do its V, d, r and d/r describe a
    /// crater.
    pub fn crater_resolved(&self) -> bool {
        !self.box_limited && matches!((self.depth_m, self.radius_m), (Some(d), Some(r)) if crate::fit::crater_resolved(d, r))
    }
}

/// One attempt of a job.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow, Serialize)]
#[allow(missing_docs)]
pub struct AttemptRow {
    pub job_hash: String,
    pub number: i64,
    pub resumed: bool,
    pub exit_code: Option<i64>,
    pub outcome: String,
    pub error: Option<String>,
}

/// One fitted power law y = prefactor · x^exponent (a joint fit is two rows sharing a prefactor).
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct FitRow {
    /// volume, depth, radius, aspect_ratio, yield.
    pub quantity: String,
    /// energy, v or np.
    pub against: String,
    /// all, np<100, np>=100, np=N, v=V, joint, joint np<100, joint np>=100, and the same laws
    /// over the faster impacts (v>=25 np<100, joint v>=25, …: [`crate::fit::speed_floored`]).
    pub regime: String,
    /// single or joint.
    pub form: String,
    /// Fitted exponent.
    pub exponent: f64,
    /// Lower end of the 95 % bootstrap interval.
    pub ci_lo: Option<f64>,
    /// Upper end of the 95 % bootstrap interval.
    pub ci_hi: Option<f64>,
    /// Prefactor (SI units of the quantity per unit of the variables).
    pub prefactor: f64,
    /// Runs used.
    pub points: i64,
    /// (N_p, v) cells used.
    pub cells: i64,
    /// Runs left out because the quantity was not positive.
    pub excluded: i64,
    /// Coefficient of determination of the log-log fit.
    pub r2: Option<f64>,
}

/// Fitted U of the ejecta energy spectrum of one cell (Eq. 13).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpectrumFitRow {
    /// Projectile size.
    pub np: i64,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Maximum-likelihood U (J).
    pub u_j: f64,
    /// 95 % bootstrap interval of U (J).
    pub u_ci95_j: [Option<f64>; 2],
    /// Ejected grains pooled.
    pub ejecta: i64,
    /// Impacts pooled.
    pub impacts: i64,
}

impl Store {
    /// Counts of a sweep.
    pub async fn status(&self, sweep_id: i64) -> Result<StatusCounts, StoreError> {
        let mut s = StatusCounts::default();
        let rows: Vec<(String, i64, Option<i64>)> =
            sqlx::query_as(include_str!("../../queries/status_counts.sql")).bind(sweep_id).fetch_all(&self.pool).await?;
        for (state, n, failures) in rows {
            s.total += n;
            s.failures += failures.unwrap_or(0);
            match state.as_str() {
                "done" => s.done = n,
                "running" => s.running = n,
                "pending" => s.pending = n,
                "failed" => s.failed = n,
                other => return Err(StoreError::Corrupt(format!("job state {other:?}"))),
            }
        }
        let rows: Vec<(String, i64)> =
            sqlx::query_as(include_str!("../../queries/attempt_counts.sql")).bind(sweep_id).fetch_all(&self.pool).await?;
        for (outcome, n) in rows {
            s.attempts += n;
            s.attempts_by_outcome.insert(outcome, n);
        }
        Ok(s)
    }

    /// Planned steps of the sweep's jobs that are pending or running (`queries/steps_left.sql`).
    pub async fn steps_left(&self, sweep_id: i64) -> Result<u64, StoreError> {
        let (n,): (i64,) = sqlx::query_as(include_str!("../../queries/steps_left.sql")).bind(sweep_id).fetch_one(&self.pool).await?;
        Ok(n.max(0) as u64)
    }

    /// (path, text) of the study file a sweep was last run from.
    pub async fn sweep_spec(&self, sweep_id: i64) -> Result<(String, String), StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/sweep_spec.sql")).bind(sweep_id).fetch_one(&self.pool).await?)
    }

    /// The hashes of every finished job in the database, linked to a sweep or not.
    pub async fn finished_job_hashes(&self) -> Result<Vec<String>, StoreError> {
        Ok(sqlx::query_scalar(include_str!("../../queries/finished_job_hashes.sql")).fetch_all(&self.pool).await?)
    }

    /// Every job of a sweep with its result, in grid order.
    pub async fn rows(&self, sweep_id: i64) -> Result<Vec<JobRow>, StoreError> {
        let mut rows: Vec<JobRow> = sqlx::query_as(include_str!("../../queries/sweep_rows.sql")).bind(sweep_id).fetch_all(&self.pool).await?;
        rows.iter_mut().for_each(crate::frame::apply);
        Ok(rows)
    }

    /// Each job's planned and measured cost (`queries/job_costs.sql`; [`crate::forecast`]).
    pub async fn job_costs(&self, sweep_id: i64) -> Result<Vec<crate::forecast::JobCost>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/job_costs.sql")).bind(sweep_id).fetch_all(&self.pool).await?)
    }

    /// Every attempt of the sweep's jobs.
    pub async fn attempts(&self, sweep_id: i64) -> Result<Vec<AttemptRow>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/job_attempts.sql")).bind(sweep_id).fetch_all(&self.pool).await?)
    }

    /// Replaces the stored fits of a sweep.
    pub async fn store_fits(
        &self,
        sweep_id: i64,
        fits: &[FitRow],
        spectra: &[SpectrumFitRow],
        bootstrap: u32,
        seed: u64,
    ) -> Result<(), StoreError> {
        let now = now_ms();
        let mut tx = self.pool.begin().await?;
        sqlx::query(include_str!("../../queries/delete_fits.sql")).bind(sweep_id).execute(&mut *tx).await?;
        sqlx::query(include_str!("../../queries/delete_spectrum_fits.sql")).bind(sweep_id).execute(&mut *tx).await?;
        for f in fits {
            sqlx::query(include_str!("../../queries/insert_fit.sql"))
                .bind(sweep_id)
                .bind(&f.quantity)
                .bind(&f.against)
                .bind(&f.regime)
                .bind(&f.form)
                .bind(f.exponent)
                .bind(f.ci_lo)
                .bind(f.ci_hi)
                .bind(f.prefactor)
                .bind(f.points)
                .bind(f.cells)
                .bind(f.excluded)
                .bind(f.r2)
                .bind(i64::from(bootstrap))
                .bind(seed as i64)
                .bind(now)
                .execute(&mut *tx)
                .await?;
        }
        for s in spectra {
            sqlx::query(include_str!("../../queries/insert_spectrum_fit.sql"))
                .bind(sweep_id)
                .bind(s.np)
                .bind(s.v_m_s)
                .bind(s.u_j)
                .bind(s.u_ci95_j[0])
                .bind(s.u_ci95_j[1])
                .bind(s.ejecta)
                .bind(s.impacts)
                .bind(now)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// The stored fits of a sweep, in the order they were computed.
    pub async fn fits(&self, sweep_id: i64) -> Result<Vec<FitRow>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/select_fits.sql")).bind(sweep_id).fetch_all(&self.pool).await?)
    }
}
