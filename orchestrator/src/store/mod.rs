//! The SQLite job store: pool set-up (WAL, `synchronous=NORMAL`, busy timeout), migrations, and
//! typed queries whose SQL lives in `queries/*.sql`.
//!
//! Only the orchestrator opens the database; workers report through run directories
//! ([`crate::rundir`]). Claims are single `UPDATE … RETURNING` statements, so concurrent claimers
//! (several orchestrators on one database) never get the same job.

mod jobs;
mod report;

pub use jobs::{ClaimedJob, NewJob, Outcome, Owner, RunningJob, SweepInfo};
pub use report::{AttemptRow, FitRow, JobRow, SpectrumFitRow, StatusCounts};

use crate::error::InputError;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Errors of the store.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// The database path is not usable (missing, not a sweep database): bad input.
    #[error(transparent)]
    Input(#[from] InputError),
    /// A query failed.
    #[error("database: {0}")]
    Sqlx(#[from] sqlx::Error),
    /// A migration failed.
    #[error("database migration: {0}")]
    Migrate(#[from] sqlx::migrate::MigrateError),
    /// A row holds something this version cannot read.
    #[error("database row: {0}")]
    Corrupt(String),
}

/// A handle on one sweep database.
#[derive(Debug, Clone)]
pub struct Store {
    pool: SqlitePool,
    path: PathBuf,
}

fn options(path: &Path, create: bool) -> SqliteConnectOptions {
    SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(create)
        .journal_mode(SqliteJournalMode::Wal)
        .synchronous(SqliteSynchronous::Normal)
        // Another orchestrator (or `sweep status`) may hold the write lock for a moment.
        .busy_timeout(Duration::from_secs(30))
        .foreign_keys(true)
}

impl Store {
    /// Opens the database at `path`, creating it (and running the migrations) if needed.
    /// The parent directory must exist.
    pub async fn create(path: &Path) -> Result<Store, StoreError> {
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(options(path, true))
            .await
            .map_err(|e| InputError::Database(format!("{}: cannot open as SQLite: {e}", path.display())))?;
        let store = Store { pool, path: path.to_path_buf() };
        store.ensure_ours(true).await?;
        sqlx::migrate!("./migrations").run(&store.pool).await?;
        Ok(store)
    }

    /// Opens an existing sweep database; bad input if it is missing or not a sweep database.
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        if !path.is_file() {
            return Err(InputError::Database(format!("no sweep database at {}", path.display())).into());
        }
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(options(path, false))
            .await
            .map_err(|e| InputError::Database(format!("{}: cannot open as SQLite: {e}", path.display())))?;
        let store = Store { pool, path: path.to_path_buf() };
        store.ensure_ours(false).await?;
        sqlx::migrate!("./migrations").run(&store.pool).await?;
        Ok(store)
    }

    /// Refuses a SQLite file that holds other tables than ours (we would otherwise add ours to it).
    async fn ensure_ours(&self, allow_empty: bool) -> Result<(), StoreError> {
        let tables: Vec<String> =
            sqlx::query_scalar("SELECT name FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%'")
                .fetch_all(&self.pool)
                .await
                .map_err(|e| InputError::Database(format!("{}: not a SQLite database ({e})", self.path.display())))?;
        let ours = tables.iter().any(|t| t == "_sqlx_migrations") && tables.iter().any(|t| t == "sweeps");
        if ours || (allow_empty && tables.is_empty()) {
            Ok(())
        } else {
            Err(InputError::Database(format!("{}: not a sweep database", self.path.display())).into())
        }
    }

    /// The pool (for tests and ad-hoc queries).
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the pool (flushes the WAL on the last connection).
    pub async fn close(&self) {
        self.pool.close().await;
    }
}
