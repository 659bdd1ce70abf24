//! Registration, claims and outcomes of jobs.

use super::{Store, StoreError};
use crate::identity::{JobParams, parse_job_json};
use crate::ingest::Observables;
use crate::now_ms;

/// `sql` with a result bound as insert_result.sql and replace_result.sql take it: ?1 the job, ?2
/// the time (ms), ?3–?22 the observables in the order of the `results` columns, ?23 result.json.
pub(super) fn result_query<'q>(sql: &'q str, job: &'q str, now: i64, obs: &'q Observables, result_json: &'q str) -> Query<'q> {
    sqlx::query(sql)
        .bind(job)
        .bind(now)
        .bind(obs.impact_energy_j)
        .bind(obs.volume_m3)
        .bind(obs.depth_m)
        .bind(obs.radius_m)
        .bind(obs.aspect_ratio)
        .bind(obs.ellipsoid_volume_m3)
        .bind(obs.ejecta_yield)
        .bind(obs.from_projectile)
        .bind(obs.from_target)
        .bind(obs.spectrum_u_j)
        .bind(obs.mean_origin_depth_m)
        .bind(obs.energy_fraction)
        .bind(obs.target_grains)
        .bind(obs.target_filling_factor)
        .bind(obs.target_mean_coordination)
        .bind(obs.surface_z_m)
        .bind(obs.steps)
        .bind(obs.wall_s)
        .bind(obs.particle_steps_per_s)
        .bind(obs.engine_version.as_deref())
        .bind(result_json)
}

type Query<'q> = sqlx::query::Query<'q, sqlx::Sqlite, sqlx::sqlite::SqliteArguments<'q>>;

/// `upsert_job.sql` for one job (registration and import share it).
pub(super) fn upsert_job_query<'q>(hash: &'q str, params_json: &'q str, target_hash: &'q str, p: &JobParams, max_attempts: i64, now: i64) -> Query<'q> {
    sqlx::query(include_str!("../../queries/upsert_job.sql"))
        .bind(hash)
        .bind(params_json)
        .bind(target_hash)
        .bind(i64::from(p.np))
        .bind(p.v_m_s)
        .bind(p.shift_x_m)
        .bind(p.shift_y_m)
        .bind(p.seed as i64)
        .bind(p.steps as i64)
        .bind(p.dt_s)
        .bind(max_attempts)
        .bind(now)
}

/// `link_job.sql`: the job's place in a sweep.
pub(super) fn link_job_query(sweep_id: i64, hash: &str, position: i64, impact_index: i64, spectrum: bool, snapshot: bool) -> Query<'_> {
    sqlx::query(include_str!("../../queries/link_job.sql"))
        .bind(sweep_id)
        .bind(hash)
        .bind(position)
        .bind(impact_index)
        .bind(spectrum)
        .bind(snapshot)
}

/// The orchestrator instance that holds claims: host, pid and start time (a restarted
/// orchestrator with a reused pid is still another owner).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Owner {
    /// `host/pid/start_ms`.
    pub id: String,
    /// Process id of the orchestrator.
    pub pid: u32,
    /// Host name.
    pub host: String,
}

impl Owner {
    /// The running process as an owner.
    pub fn this_process() -> Owner {
        let host = crate::procs::hostname();
        let pid = std::process::id();
        Owner { id: format!("{host}/{pid}/{}", now_ms()), pid, host }
    }
}

/// A study as stored.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct SweepInfo {
    /// Row id.
    pub id: i64,
    /// Study name.
    pub name: String,
    /// Spec file it was last run from.
    pub spec_path: String,
    /// Engine compat version of the last run.
    pub compat_version: i64,
    /// Engine version of the last run.
    pub engine_version: String,
    /// Last registration (ms).
    pub updated_ms: i64,
}

/// A job of a grid, ready to be registered.
#[derive(Debug, Clone, PartialEq)]
pub struct NewJob {
    /// Identity.
    pub hash: String,
    /// Parameters.
    pub params: JobParams,
    /// Canonical JSON of the parameters (with the compat version).
    pub params_json: String,
    /// Identity of its target.
    pub target_hash: String,
    /// Canonical JSON of the target.
    pub target_json: String,
    /// Position in the grid.
    pub position: i64,
    /// Impact index within its cell.
    pub impact_index: u32,
    /// Energy-spectrum cell.
    pub spectrum: bool,
    /// A snapshot run (`[[snapshots]]`), not an impact of the grid.
    pub snapshot: bool,
    /// Retry budget.
    pub max_attempts: u32,
}

/// A job just claimed by this orchestrator.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct ClaimedJob {
    /// Identity.
    pub hash: String,
    /// Canonical JSON of the parameters.
    pub params_json: String,
    /// Identity of its target.
    pub target_hash: String,
    /// Number of this attempt.
    pub attempt: i64,
    /// Retryable failures so far.
    pub failures: i64,
    /// Retry budget.
    pub max_attempts: i64,
}

impl ClaimedJob {
    /// The job's parameters.
    pub fn params(&self) -> Result<JobParams, StoreError> {
        parse_job_json(&self.params_json).map(|(_, p)| p).map_err(|e| StoreError::Corrupt(e.to_string()))
    }
}

/// A job in state `running`, with its claim (for recovery).
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct RunningJob {
    /// Identity.
    pub hash: String,
    /// Canonical JSON of the parameters.
    pub params_json: String,
    /// Number of the running attempt.
    pub attempt: i64,
    /// Retryable failures so far.
    pub failures: i64,
    /// Retry budget.
    pub max_attempts: i64,
    /// Claim holder.
    pub owner: Option<String>,
    /// Claim holder's pid.
    pub owner_pid: Option<i64>,
    /// Claim holder's host.
    pub owner_host: Option<String>,
    /// Last heartbeat of the claim holder (ms).
    pub heartbeat_ms: Option<i64>,
}

impl RunningJob {
    /// The job's parameters.
    pub fn params(&self) -> Result<JobParams, StoreError> {
        parse_job_json(&self.params_json).map(|(_, p)| p).map_err(|e| StoreError::Corrupt(e.to_string()))
    }
}

/// How an attempt ended, as stored in `attempts.outcome`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// The engine finished and the result was ingested.
    Done,
    /// A complete result was found in the run directory and ingested without running.
    Adopted,
    /// Failed; retried within the budget.
    Retryable,
    /// Failed in a way a retry cannot fix (bad input, budget exhausted).
    Fatal,
    /// Stopped by a signal after a checkpoint; resumes.
    Interrupted,
    /// Its orchestrator or worker vanished without an exit record.
    Lost,
}

impl Outcome {
    /// The stored name.
    pub fn as_str(self) -> &'static str {
        match self {
            Outcome::Done => "done",
            Outcome::Adopted => "adopted",
            Outcome::Retryable => "retryable",
            Outcome::Fatal => "fatal",
            Outcome::Interrupted => "interrupted",
            Outcome::Lost => "lost",
        }
    }
}

impl Store {
    /// Registers (or updates) a study; returns its id.
    pub async fn upsert_sweep(
        &self,
        name: &str,
        spec_path: &str,
        spec_sha256: &str,
        spec_toml: &str,
        compat_version: u32,
        engine_version: &str,
    ) -> Result<i64, StoreError> {
        let id: i64 = sqlx::query_scalar(include_str!("../../queries/upsert_sweep.sql"))
            .bind(name)
            .bind(spec_path)
            .bind(spec_sha256)
            .bind(spec_toml)
            .bind(i64::from(compat_version))
            .bind(engine_version)
            .bind(now_ms())
            .fetch_one(&self.pool)
            .await?;
        Ok(id)
    }

    /// Registers the jobs of a sweep in one transaction: targets and jobs are inserted unless
    /// they exist (existing jobs keep their state and results), and the sweep's membership is
    /// replaced by exactly `jobs`.
    pub async fn register_jobs(&self, sweep_id: i64, jobs: &[NewJob]) -> Result<(), StoreError> {
        let now = now_ms();
        let mut tx = self.pool.begin().await?;
        sqlx::query(include_str!("../../queries/clear_sweep_jobs.sql")).bind(sweep_id).execute(&mut *tx).await?;
        for j in jobs {
            sqlx::query(include_str!("../../queries/upsert_target.sql"))
                .bind(&j.target_hash)
                .bind(&j.target_json)
                .execute(&mut *tx)
                .await?;
            upsert_job_query(&j.hash, &j.params_json, &j.target_hash, &j.params, i64::from(j.max_attempts), now).execute(&mut *tx).await?;
            link_job_query(sweep_id, &j.hash, j.position, i64::from(j.impact_index), j.spectrum, j.snapshot).execute(&mut *tx).await?;
        }
        tx.commit().await?;
        Ok(())
    }

    /// The study called `name`.
    pub async fn sweep_by_name(&self, name: &str) -> Result<Option<SweepInfo>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/sweep_by_name.sql")).bind(name).fetch_optional(&self.pool).await?)
    }

    /// Every study, most recently run first.
    pub async fn sweeps(&self) -> Result<Vec<SweepInfo>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/list_sweeps.sql")).fetch_all(&self.pool).await?)
    }

    /// Claims the next pending job of the sweep (atomic), incrementing its attempt number: the
    /// first in queue order among those an interruption or a lost orchestrator stopped, else the
    /// first in queue order.
    pub async fn claim_next(&self, sweep_id: i64, owner: &Owner) -> Result<Option<ClaimedJob>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/claim_next.sql"))
            .bind(sweep_id)
            .bind(&owner.id)
            .bind(i64::from(owner.pid))
            .bind(&owner.host)
            .bind(now_ms())
            .fetch_optional(&self.pool)
            .await?)
    }

    /// Records the launch of an attempt.
    pub async fn begin_attempt(
        &self,
        job: &str,
        number: i64,
        owner: &Owner,
        backend: &str,
        resumed: bool,
    ) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/begin_attempt.sql"))
            .bind(job)
            .bind(number)
            .bind(&owner.id)
            .bind(backend)
            .bind(resumed)
            .bind(now_ms())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Records how an attempt ended (without changing the job).
    pub async fn finish_attempt(
        &self,
        job: &str,
        number: i64,
        exit_code: Option<i32>,
        outcome: Outcome,
        error: Option<&str>,
    ) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/finish_attempt.sql"))
            .bind(job)
            .bind(number)
            .bind(now_ms())
            .bind(exit_code)
            .bind(outcome.as_str())
            .bind(error)
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Ingests a result and marks the job done, in one transaction (with the attempt's outcome).
    /// Ingesting a job's result again leaves the stored values as they are and counts it.
    pub async fn complete_job(
        &self,
        job: &str,
        attempt: i64,
        outcome: Outcome,
        exit_code: Option<i32>,
        obs: &Observables,
        result_json: &str,
    ) -> Result<(), StoreError> {
        let now = now_ms();
        let mut tx = self.pool.begin().await?;
        result_query(include_str!("../../queries/insert_result.sql"), job, now, obs, result_json).execute(&mut *tx).await?;
        sqlx::query(include_str!("../../queries/job_done.sql")).bind(job).bind(now).execute(&mut *tx).await?;
        sqlx::query(include_str!("../../queries/finish_attempt.sql"))
            .bind(job)
            .bind(attempt)
            .bind(now)
            .bind(exit_code)
            .bind(outcome.as_str())
            .bind(None::<String>)
            .execute(&mut *tx)
            .await?;
        tx.commit().await?;
        Ok(())
    }

    /// Replaces the stored result of a done job by a reanalysis of the same run (`sweep
    /// reanalyze`); false when the job has no stored result.
    pub async fn replace_result(&self, job: &str, obs: &Observables, result_json: &str) -> Result<bool, StoreError> {
        let done = result_query(include_str!("../../queries/replace_result.sql"), job, now_ms(), obs, result_json).execute(&self.pool).await?;
        Ok(done.rows_affected() == 1)
    }

    /// Puts a job back to pending; `count_failure` charges it to the retry budget.
    pub async fn requeue_job(&self, job: &str, count_failure: bool, error: Option<&str>) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/job_requeue.sql"))
            .bind(job)
            .bind(i64::from(count_failure))
            .bind(error)
            .bind(now_ms())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Marks a job failed; `count_failure` charges this attempt to its failures.
    pub async fn fail_job(&self, job: &str, count_failure: bool, error: &str) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/job_fail.sql"))
            .bind(job)
            .bind(i64::from(count_failure))
            .bind(error)
            .bind(now_ms())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Refreshes the heartbeat of every job claimed by `owner`.
    pub async fn heartbeat(&self, owner: &Owner) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/heartbeat.sql")).bind(&owner.id).bind(now_ms()).execute(&self.pool).await?;
        Ok(())
    }

    /// Takes over the claim of a running job held by `old_owner` (an orchestrator that is gone);
    /// false if the job is no longer running under that owner.
    pub async fn take_over_claim(&self, job: &str, old_owner: Option<&str>, owner: &Owner) -> Result<bool, StoreError> {
        let r = sqlx::query(include_str!("../../queries/take_over_claim.sql"))
            .bind(job)
            .bind(&owner.id)
            .bind(i64::from(owner.pid))
            .bind(&owner.host)
            .bind(now_ms())
            .bind(old_owner)
            .execute(&self.pool)
            .await?;
        Ok(r.rows_affected() == 1)
    }

    /// Every job in state `running` (any sweep, any owner).
    pub async fn running_jobs(&self) -> Result<Vec<RunningJob>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/running_jobs.sql")).fetch_all(&self.pool).await?)
    }

    /// Gives the failed jobs of a sweep a fresh retry budget; returns how many.
    pub async fn reset_failed(&self, sweep_id: i64) -> Result<u64, StoreError> {
        let r = sqlx::query(include_str!("../../queries/reset_failed.sql")).bind(sweep_id).bind(now_ms()).execute(&self.pool).await?;
        Ok(r.rows_affected())
    }

    /// (hash, canonical JSON) of the targets the sweep's unfinished jobs need.
    pub async fn needed_targets(&self, sweep_id: i64) -> Result<Vec<(String, String)>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/needed_targets.sql")).bind(sweep_id).fetch_all(&self.pool).await?)
    }

    /// What the engine printed when the target was last built, if it was recorded.
    pub async fn target_info(&self, hash: &str) -> Result<Option<String>, StoreError> {
        let row: Option<(Option<String>,)> =
            sqlx::query_as(include_str!("../../queries/target_info.sql")).bind(hash).fetch_optional(&self.pool).await?;
        Ok(row.and_then(|r| r.0))
    }

    /// Stores what the engine printed about a built target.
    pub async fn target_built(&self, hash: &str, info_json: &str) -> Result<(), StoreError> {
        sqlx::query(include_str!("../../queries/target_built.sql"))
            .bind(hash)
            .bind(info_json)
            .bind(now_ms())
            .execute(&self.pool)
            .await?;
        Ok(())
    }

    /// Fails the sweep's pending jobs on a target that cannot be built; returns how many.
    pub async fn fail_target_jobs(&self, sweep_id: i64, target: &str, error: &str) -> Result<u64, StoreError> {
        let r = sqlx::query(include_str!("../../queries/fail_target_jobs.sql"))
            .bind(sweep_id)
            .bind(target)
            .bind(error)
            .bind(now_ms())
            .execute(&self.pool)
            .await?;
        Ok(r.rows_affected())
    }
}
