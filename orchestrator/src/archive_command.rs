//! `sweep export` and `sweep import`: a sweep to and from its archive ([`orchestrator::archive`]).
//! Import reads and checks the whole archive before it touches a database, and writes it in one
//! transaction; a database it created is removed again if that fails.

use crate::cli::{ExportArgs, ImportArgs};
use crate::commands::{emit, open};
use crate::config::absolute;
use crate::runner::first_missing;
use orchestrator::InputError;
use orchestrator::archive::files;
use orchestrator::rundir::write_atomic;
use orchestrator::store::Store;
use std::path::{Path, PathBuf};

/// `sweep export`.
pub async fn export(args: ExportArgs) -> anyhow::Result<u8> {
    let to_stdout = args.out.as_os_str() == "-";
    if !to_stdout && args.out.is_dir() {
        return Err(InputError::Option(format!("--out {}: is a directory", args.out.display())).into());
    }
    let (store, sweep) = open(&args.db).await?;
    let archive = store.export(sweep.id).await;
    store.close().await;
    let text = archive?.to_jsonl();
    if to_stdout {
        emit(&text);
    } else if args.out.extension().is_some_and(|e| e == "gz") {
        write_archive(&args.out, &files::gzip(&text))?;
    } else {
        write_archive(&args.out, text.as_bytes())?;
    }
    Ok(0)
}

/// Writes `bytes` to `path` atomically (its folder created if missing).
pub fn write_archive(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    }
    write_atomic(path, bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// `sweep import`.
pub async fn import(args: ImportArgs) -> anyhow::Result<u8> {
    let archive = files::read(&args.archive).map_err(|e| InputError::Option(format!("{}: {e}", args.archive.display())))?;
    let db = args.db.unwrap_or_else(|| PathBuf::from("results").join(format!("{}.sqlite", archive.sweep.name)));
    if db.is_dir() {
        return Err(InputError::Option(format!("--db {}: is a directory", db.display())).into());
    }
    let db = absolute(&db)?;
    let existed = db.exists();
    let created_dir = db.parent().and_then(first_missing);
    if let Some(dir) = db.parent() {
        std::fs::create_dir_all(dir).map_err(|e| anyhow::anyhow!("cannot create {}: {e}", dir.display()))?;
    }
    let result = async {
        let store = Store::create(&db).await?;
        let counts = store.import(&archive).await;
        store.close().await;
        anyhow::Ok(counts?)
    }
    .await;
    let counts = match result {
        Ok(c) => c,
        Err(e) => {
            if !existed {
                for suffix in ["", "-wal", "-shm"] {
                    let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
                }
                if let Some(d) = created_dir {
                    let _ = std::fs::remove_dir_all(d);
                }
            }
            return Err(e);
        }
    };
    let kept = if counts.kept > 0 { format!(", {} already there (kept)", counts.kept) } else { String::new() };
    let failed = archive.jobs.iter().filter(|j| j.failed.is_some()).count();
    emit(&format!(
        "sweep: imported {}: {} jobs, {} finished results added{kept}, {failed} failed, {} pending · database {}\n",
        archive.sweep.name,
        counts.jobs,
        counts.added,
        counts.jobs - archive.finished().count() - failed,
        db.display()
    ));
    Ok(0)
}
