//! What `sweep report` reads beyond the rows and fits: the two-grain collisions and sticking
//! velocities (which it also writes), the sweep's targets and its provenance. The SQL is in
//! `queries/*.sql`; the two-grain tables are created by `migrations/20261214000000_two_grain.sql`.

use super::{Store, StoreError};
use crate::now_ms;

/// One two-grain collision (`impact collide`), as stored.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct CollisionRow {
    /// Engine version that ran it.
    pub engine_version: String,
    /// Engine compat version.
    pub compat_version: i64,
    /// Adhesion preset: `eq2` or `dmt-reduced`.
    pub adhesion: String,
    /// Time step (s).
    pub dt_s: f64,
    /// Relative approach speed (m/s).
    pub v_m_s: f64,
    /// Relative separation speed (m/s); 0 when stuck.
    pub v_out_m_s: f64,
    /// Coefficient of restitution; 0 when stuck.
    pub cor: f64,
    /// Whether the pair stayed bound.
    pub stuck: bool,
    /// Contact time (s).
    pub contact_time_s: Option<f64>,
}

/// A head-on sticking velocity found by bisection, as stored.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct StickingRow {
    /// Engine version that ran it.
    pub engine_version: String,
    /// Engine compat version.
    pub compat_version: i64,
    /// Adhesion preset.
    pub adhesion: String,
    /// Time step (s).
    pub dt_s: f64,
    /// Midpoint of the final bracket (m/s).
    pub v_stick_m_s: f64,
    /// Highest speed seen to stick (m/s).
    pub stuck_m_s: f64,
    /// Lowest speed seen to bounce (m/s).
    pub bounces_m_s: f64,
    /// Bracket width required (m/s).
    pub tolerance_m_s: f64,
    /// Collisions the bisection ran.
    pub collisions: i64,
}

/// A target of a sweep: its parameters and what `impact target --json` printed about it.
#[derive(Debug, Clone, PartialEq, sqlx::FromRow)]
pub struct TargetRow {
    /// Target identity.
    pub hash: String,
    /// Canonical parameters (JSON).
    pub params_json: String,
    /// `impact target --json` output, once built.
    pub info_json: Option<String>,
}

impl Store {
    /// The targets of a sweep's jobs, by hash.
    pub async fn sweep_targets(&self, sweep_id: i64) -> Result<Vec<TargetRow>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/sweep_targets.sql")).bind(sweep_id).fetch_all(self.pool()).await?)
    }

    /// (newest ingestion time of the sweep's results in ms, SHA-256 of its study file).
    pub async fn sweep_provenance(&self, sweep_id: i64) -> Result<(Option<i64>, Option<String>), StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/sweep_last_ingested.sql"))
            .bind(sweep_id)
            .fetch_one(self.pool())
            .await?)
    }

    /// Stored two-grain collisions and sticking velocities of one engine at one time step.
    pub async fn two_grain(
        &self,
        engine_version: &str,
        compat_version: i64,
        dt_s: f64,
    ) -> Result<(Vec<CollisionRow>, Vec<StickingRow>), StoreError> {
        let c = sqlx::query_as(include_str!("../../queries/select_two_grain_collisions.sql"))
            .bind(engine_version)
            .bind(compat_version)
            .bind(dt_s)
            .fetch_all(self.pool())
            .await?;
        let s = sqlx::query_as(include_str!("../../queries/select_two_grain_sticking.sql"))
            .bind(engine_version)
            .bind(compat_version)
            .bind(dt_s)
            .fetch_all(self.pool())
            .await?;
        Ok((c, s))
    }

    /// Engines (engine version, compat version) with stored sticking velocities at `dt_s`, most
    /// recently computed first.
    pub async fn two_grain_engines(&self, dt_s: f64) -> Result<Vec<(String, i64)>, StoreError> {
        Ok(sqlx::query_as(include_str!("../../queries/two_grain_engines.sql")).bind(dt_s).fetch_all(self.pool()).await?)
    }

    /// Stores collisions (each with the engine's JSON answer) and sticking velocities in one
    /// transaction, replacing rows with the same key.
    pub async fn store_two_grain(
        &self,
        collisions: &[(CollisionRow, String)],
        sticking: &[StickingRow],
    ) -> Result<(), StoreError> {
        let now = now_ms();
        let mut tx = self.pool().begin().await?;
        for (c, json) in collisions {
            sqlx::query(include_str!("../../queries/insert_two_grain_collision.sql"))
                .bind(&c.engine_version)
                .bind(c.compat_version)
                .bind(&c.adhesion)
                .bind(c.dt_s)
                .bind(c.v_m_s)
                .bind(c.v_out_m_s)
                .bind(c.cor)
                .bind(c.stuck)
                .bind(c.contact_time_s)
                .bind(json)
                .bind(now)
                .execute(&mut *tx)
                .await?;
        }
        for s in sticking {
            sqlx::query(include_str!("../../queries/insert_two_grain_sticking.sql"))
                .bind(&s.engine_version)
                .bind(s.compat_version)
                .bind(&s.adhesion)
                .bind(s.dt_s)
                .bind(s.v_stick_m_s)
                .bind(s.stuck_m_s)
                .bind(s.bounces_m_s)
                .bind(s.tolerance_m_s)
                .bind(s.collisions)
                .bind(now)
                .execute(&mut *tx)
                .await?;
        }
        tx.commit().await?;
        Ok(())
    }
}
