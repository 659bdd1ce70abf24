//! The SQLite job store: pool set-up (WAL, `synchronous=NORMAL`, busy timeout), migrations, and
//! typed queries whose SQL lives in `queries/*.sql`. A file is checked to be ours (or empty)
//! without writing to it before any of that: a foreign file is never modified.
//!
//! Only the orchestrator opens the database; workers report through run directories
//! ([`crate::rundir`]). Claims are single `UPDATE … RETURNING` statements, so concurrent claimers
//! (several orchestrators on one database) never get the same job.

mod archive;
mod jobs;
mod report;
mod two_grain;

pub use archive::ImportCounts;
pub use jobs::{ClaimedJob, NewJob, Outcome, Owner, RunningJob, SweepInfo};
pub use report::{AttemptRow, FitRow, JobRow, SpectrumFitRow, StatusCounts};
pub use two_grain::{CollisionRow, StickingRow, TargetRow};

use crate::error::InputError;
use sqlx::Connection;
use sqlx::sqlite::{SqliteConnectOptions, SqliteConnection, SqliteJournalMode, SqlitePool, SqlitePoolOptions, SqliteSynchronous};
use std::io::Read;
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
    /// Whether the `-wal` file existed before this store connected (another process has the
    /// database open, or it was not closed cleanly).
    wal_before: bool,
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

/// What a database path holds, found without writing to it.
#[derive(Debug, PartialEq)]
enum Found {
    /// No file.
    Missing,
    /// Nothing in it: a 0-byte file, or a SQLite database without any schema.
    Empty,
    /// A sweep database, with the names of its sweeps.
    Ours(Vec<String>),
}

/// The first bytes of every SQLite 3 database file (the header's magic string).
const SQLITE_MAGIC: &[u8; 16] = b"SQLite format 3\0";

/// Looks at `path` without changing it in any way, and refuses what is neither missing, empty
/// nor ours. Only then may a connection set WAL mode or migrate: both would write to a foreign
/// file (WAL mode rewrites its header and leaves `-wal`/`-shm` files next to it).
///
/// The schema is read through an `immutable` connection (no locks, no side files), which sees
/// everything when there is no `-wal` file; if there is one (the database is open elsewhere, or
/// was not closed), a read-only connection reads it too — its side files are there already.
async fn inspect(path: &Path) -> Result<Found, StoreError> {
    let bad = |why: String| StoreError::from(InputError::Database(format!("{}: {why}", path.display())));
    let meta = match std::fs::metadata(path) {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Found::Missing),
        Err(e) => return Err(bad(format!("cannot read: {e}"))),
        Ok(m) => m,
    };
    if !meta.is_file() {
        return Err(bad("not a file".into()));
    }
    if meta.len() == 0 {
        return Ok(Found::Empty);
    }
    let mut head = [0u8; 16];
    let mut file = std::fs::File::open(path).map_err(|e| bad(format!("cannot read: {e}")))?;
    if file.read_exact(&mut head).is_err() || &head != SQLITE_MAGIC {
        return Err(bad("not a database (no SQLite header); left untouched".into()));
    }
    let wal = side_file(path, "-wal").exists();
    let options = SqliteConnectOptions::new().filename(path).read_only(true).immutable(!wal);
    let mut conn = SqliteConnection::connect_with(&options)
        .await
        .map_err(|e| bad(format!("cannot open as SQLite: {e}")))?;
    let names: Result<Vec<String>, _> = sqlx::query_scalar("SELECT name FROM sqlite_master").fetch_all(&mut conn).await;
    let names = match names {
        Ok(n) => n,
        Err(e) => {
            let _ = conn.close().await;
            return Err(bad(format!("not a readable SQLite database ({e}); left untouched")));
        }
    };
    let ours = names.iter().any(|t| t == "_sqlx_migrations") && names.iter().any(|t| t == "sweeps");
    let sweeps: Result<Vec<String>, _> = if ours {
        sqlx::query_scalar("SELECT name FROM sweeps").fetch_all(&mut conn).await
    } else {
        Ok(Vec::new())
    };
    let _ = conn.close().await;
    if names.is_empty() {
        Ok(Found::Empty)
    } else if ours {
        Ok(Found::Ours(sweeps.map_err(|e| bad(format!("cannot read its sweeps ({e}); left untouched")))?))
    } else {
        Err(bad("not a sweep database (a SQLite database of something else); left untouched".into()))
    }
}

/// `path` with `suffix` appended (SQLite's `-wal` and `-shm` files).
fn side_file(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    s.into()
}

/// The error for a database without the sweep `name` (or, with `None`, without any sweep).
pub fn no_sweep(path: &Path, name: Option<&str>) -> InputError {
    InputError::Database(match name {
        Some(n) => format!("--sweep {n}: no such sweep in {}", path.display()),
        None => format!("{}: holds no sweep yet", path.display()),
    })
}

impl Store {
    /// Opens the sweep database at `path`, creating it where there is no file or an empty one
    /// (a 0-byte file or a SQLite database without any schema: nothing there can be damaged),
    /// and runs the migrations. Anything else is refused untouched. The parent directory must
    /// exist.
    pub async fn create(path: &Path) -> Result<Store, StoreError> {
        inspect(path).await?;
        Store::connect(path, true).await
    }

    /// Opens an existing sweep database; bad input, with the file left untouched, if it is
    /// missing or not a sweep database (an empty file is not one).
    pub async fn open(path: &Path) -> Result<Store, StoreError> {
        Store::open_sweep(path, None).await
    }

    /// [`Store::open`], refusing first — without writing anything, so without SQLite's side
    /// files — a database that does not hold the sweep `name` (or, with `None`, any sweep).
    pub async fn open_sweep(path: &Path, name: Option<&str>) -> Result<Store, StoreError> {
        match inspect(path).await? {
            Found::Ours(sweeps) => {
                let present = match name {
                    Some(n) => sweeps.iter().any(|s| s == n),
                    None => !sweeps.is_empty(),
                };
                if !present {
                    return Err(no_sweep(path, name).into());
                }
                Store::connect(path, false).await
            }
            Found::Missing => Err(InputError::Database(format!("no sweep database at {}", path.display())).into()),
            Found::Empty => Err(InputError::Database(format!("{}: empty, not a sweep database; left untouched", path.display())).into()),
        }
    }

    /// The pool in WAL mode, migrated: only for a path that [`inspect`] let through.
    async fn connect(path: &Path, create: bool) -> Result<Store, StoreError> {
        let wal_before = side_file(path, "-wal").exists();
        let pool = SqlitePoolOptions::new()
            .max_connections(4)
            .connect_with(options(path, create))
            .await
            .map_err(|e| InputError::Database(format!("{}: cannot open as SQLite: {e}", path.display())))?;
        let store = Store { pool, path: path.to_path_buf(), wal_before };
        if let Err(e) = sqlx::migrate!("./migrations").run(&store.pool).await {
            store.close().await;
            return Err(e.into());
        }
        Ok(store)
    }

    /// The pool (for tests and ad-hoc queries).
    pub fn pool(&self) -> &SqlitePool {
        &self.pool
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Closes the pool; the last connection to close checkpoints the WAL and removes SQLite's
    /// `-wal` and `-shm` files.
    ///
    /// sqlx's `Pool::close` can return with a connection still open (sqlx issue #3217): one on its
    /// way back to the pool (a spawned task) lands in the idle queue after the last drain, and is
    /// closed only when the pool is dropped, by its worker thread, perhaps after the process has
    /// exited, which leaves the side files behind. So close again until none is left (at most 5 s).
    ///
    /// Even then the last connection's own close (which checkpoints the WAL and deletes the side
    /// files) may still be under way on its worker thread when the process exits: measured, the
    /// side files stayed after 15–20 % of the `--sweep nosuch` commands on a loaded machine (those
    /// are now refused before connecting, [`Store::open_sweep`]). So when there were no side
    /// files before this store connected, wait (at most 0.5 s) until they are gone again; when
    /// there were, another process has the database open and they stay. Not every case is
    /// caught: after 1–3 of 40 successful `sweep status` runs on a loaded machine the side files
    /// stayed (a connection sqlx never closed); SQLite recovers them on the next open.
    pub async fn close(&self) {
        for _ in 0..500 {
            self.pool.close().await;
            if self.pool.size() == 0 {
                break;
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        if !self.wal_before {
            let wal = side_file(&self.path, "-wal");
            for _ in 0..50 {
                if !wal.exists() {
                    return;
                }
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
        }
    }
}
