//! A sweep to and from its archive ([`crate::archive`]): `sweep export` reads, `sweep import`
//! writes in one transaction (a kill or a bad row leaves the database as it was).

use super::jobs::{link_job_query, upsert_job_query};
use super::{Store, StoreError};
use crate::archive::{Archive, JobRecord, ResultRecord, SweepRecord, TargetRecord};
use crate::error::InputError;
use crate::identity::parse_job_json;
use crate::ingest::parse_result;

#[derive(sqlx::FromRow)]
struct ExportRow {
    hash: String,
    params_json: String,
    target_hash: String,
    max_attempts: i64,
    position: i64,
    impact_index: i64,
    spectrum: bool,
    snapshot: bool,
    state: String,
    attempt: i64,
    failures: i64,
    last_error: Option<String>,
    ingested_ms: Option<i64>,
    ingestions: Option<i64>,
    result_json: Option<String>,
}

/// What an import did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ImportCounts {
    /// Jobs of the sweep (its whole grid).
    pub jobs: usize,
    /// Finished jobs whose results were added.
    pub added: usize,
    /// Finished jobs whose results the database already had (kept as they were).
    pub kept: usize,
}

impl Store {
    /// The sweep as an archive: its record, targets, and every job with its result when done.
    pub async fn export(&self, sweep_id: i64) -> Result<Archive, StoreError> {
        let sweep: SweepRecord = sqlx::query_as(include_str!("../../queries/export_sweep.sql")).bind(sweep_id).fetch_one(self.pool()).await?;
        let targets: Vec<TargetRecord> =
            sqlx::query_as(include_str!("../../queries/sweep_targets.sql")).bind(sweep_id).fetch_all(self.pool()).await?;
        let rows: Vec<ExportRow> = sqlx::query_as(include_str!("../../queries/export_jobs.sql")).bind(sweep_id).fetch_all(self.pool()).await?;
        let mut jobs = Vec::with_capacity(rows.len());
        for r in rows {
            let result = match (r.state.as_str(), r.ingested_ms, r.ingestions, r.result_json) {
                ("done", Some(ingested_ms), Some(ingestions), Some(text)) => {
                    let result = serde_json::from_str(&text).map_err(|e| StoreError::Corrupt(format!("result of job {}: {e}", r.hash)))?;
                    Some(ResultRecord { ingested_ms, ingestions, result })
                }
                _ => None,
            };
            let settled = result.is_some() || r.state == "failed";
            let job = JobRecord {
                hash: r.hash,
                params_json: r.params_json,
                target_hash: r.target_hash,
                position: r.position,
                impact_index: r.impact_index,
                spectrum: r.spectrum,
                snapshot: r.snapshot,
                max_attempts: r.max_attempts,
                attempts: if settled { r.attempt } else { 0 },
                failures: if settled { r.failures } else { 0 },
                failed: if r.state == "failed" { Some(r.last_error.unwrap_or_default()) } else { None },
                result,
            };
            jobs.push(job);
        }
        Ok(Archive { sweep, targets, jobs })
    }

    /// Imports an archive: the sweep registered (or updated) with exactly the archive's jobs,
    /// finished jobs done with their stored results, failed ones failed (if the database had
    /// them pending or not at all), the others as they are (new ones pending).
    /// A result the database already has is kept. Refused when the database's sweep of that name
    /// is of another compat version.
    pub async fn import(&self, archive: &Archive) -> Result<ImportCounts, StoreError> {
        let s = &archive.sweep;
        if let Some(existing) = self.sweep_by_name(&s.name).await? {
            if existing.compat_version != s.compat_version {
                return Err(InputError::Database(format!(
                    "{}: sweep {} there is of engine compat version {}, the archive of {}: import into another --db",
                    self.path().display(),
                    s.name,
                    existing.compat_version,
                    s.compat_version
                ))
                .into());
            }
        }
        let now = crate::now_ms();
        let mut counts = ImportCounts { jobs: archive.jobs.len(), ..ImportCounts::default() };
        let mut tx = self.pool().begin().await?;
        let sweep_id: i64 = sqlx::query_scalar(include_str!("../../queries/upsert_sweep.sql"))
            .bind(&s.name)
            .bind(&s.spec_path)
            .bind(&s.spec_sha256)
            .bind(&s.spec_toml)
            .bind(s.compat_version)
            .bind(&s.engine_version)
            .bind(now)
            .fetch_one(&mut *tx)
            .await?;
        sqlx::query(include_str!("../../queries/clear_sweep_jobs.sql")).bind(sweep_id).execute(&mut *tx).await?;
        for t in &archive.targets {
            sqlx::query(include_str!("../../queries/import_target.sql"))
                .bind(&t.hash)
                .bind(&t.params_json)
                .bind(&t.info_json)
                .bind(now)
                .execute(&mut *tx)
                .await?;
        }
        for j in &archive.jobs {
            let (_, p) = parse_job_json(&j.params_json).map_err(|e| StoreError::Corrupt(format!("job {}: {e}", j.hash)))?;
            upsert_job_query(&j.hash, &j.params_json, &j.target_hash, &p, j.max_attempts, now).execute(&mut *tx).await?;
            link_job_query(sweep_id, &j.hash, j.position, j.impact_index, j.spectrum, j.snapshot).execute(&mut *tx).await?;
            if let Some(error) = &j.failed {
                sqlx::query(include_str!("../../queries/import_failed_job.sql"))
                    .bind(&j.hash)
                    .bind(j.attempts)
                    .bind(j.failures)
                    .bind(error)
                    .bind(now)
                    .execute(&mut *tx)
                    .await?;
            }
            let Some(r) = &j.result else { continue };
            let text = r.result_json();
            let (obs, _) = parse_result(&text, &p).map_err(|e| StoreError::Corrupt(format!("job {}: {e}", j.hash)))?;
            let inserted = super::jobs::result_query(include_str!("../../queries/import_result.sql"), &j.hash, r.ingested_ms, &obs, &text)
                .bind(r.ingestions)
                .execute(&mut *tx)
                .await?
                .rows_affected();
            if inserted == 1 {
                sqlx::query(include_str!("../../queries/import_done_job.sql"))
                    .bind(&j.hash)
                    .bind(j.attempts)
                    .bind(j.failures)
                    .bind(now)
                    .execute(&mut *tx)
                    .await?;
                counts.added += 1;
            } else {
                counts.kept += 1;
            }
        }
        tx.commit().await?;
        Ok(counts)
    }
}
