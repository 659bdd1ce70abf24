//! An archive on disk, in one of three forms, all read by [`read`] (`sweep import`):
//!
//! - a JSON Lines file (`sweep export --out study.jsonl`, and `archive.jsonl` of reports before
//!   the folder form);
//! - the same, gzipped (`sweep export --out study.jsonl.gz`; recognised by its magic bytes);
//! - a folder (`archive/` of `sweep report`, written by [`write_folder`]): `index.jsonl` holds the
//!   sweep, its targets and its unfinished jobs in grid order, and in place of each finished job a
//!   part record naming `jobs/<job hash>.jsonl.gz`, its record gzipped, with the SHA-256 of its
//!   text.
//!
//! Why the folder: a report is committed with the study. As one text file the paper grid's
//! archive is ≈ 9 MB at 128 jobs, as one gzip ≈ 3 MB that is rewritten whole by every report; as
//! a folder, each finished job is a file of ≈ 24 kB written once (a part whose content is
//! unchanged is not rewritten, and gzip here is deterministic: no time stamp, a fixed OS byte), so
//! a report that adds jobs adds files and changes the index by the lines of those jobs.
//!
//! A crash while writing loses nothing: parts are written (atomically) before the index that
//! names them, and parts that no index names any more are removed only after it.

use super::{Archive, ArchiveError, PartRecord, Record};
use crate::identity::sha256_hex;
use crate::rundir::write_atomic;
use std::io::{self, Read, Write};
use std::path::{Path, PathBuf};

/// The index file of an archive folder.
pub const INDEX: &str = "index.jsonl";
/// The folder of its parts, inside the archive folder.
pub const PARTS: &str = "jobs";

/// `text` gzipped at the best level, deterministically (no name, modification time 0, OS byte
/// 255 "unknown"): the same text gives the same bytes on every machine.
pub fn gzip(text: &str) -> Vec<u8> {
    let mut enc = flate2::GzBuilder::new().mtime(0).operating_system(255).write(Vec::new(), flate2::Compression::best());
    enc.write_all(text.as_bytes()).expect("writing to memory");
    enc.finish().expect("writing to memory")
}

/// Whether `bytes` start with gzip's magic number.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

/// The text of gzipped `bytes` (all members).
pub fn gunzip(bytes: &[u8]) -> io::Result<String> {
    let mut text = String::new();
    flate2::read::MultiGzDecoder::new(bytes).read_to_string(&mut text)?;
    Ok(text)
}

/// The part file of the job with this hash, relative to the archive folder.
pub fn part_name(job_hash: &str) -> String {
    format!("{PARTS}/{job_hash}.jsonl.gz")
}

/// Whether `file` is a part name as [`part_name`] makes them (so that an index cannot point
/// outside its folder).
fn is_part_name(file: &str) -> bool {
    file.strip_prefix(&format!("{PARTS}/"))
        .and_then(|f| f.strip_suffix(".jsonl.gz"))
        .is_some_and(|h| !h.is_empty() && h.bytes().all(|b| b.is_ascii_hexdigit() && !b.is_ascii_uppercase()))
}

fn whole(message: String) -> ArchiveError {
    ArchiveError { part: None, line: 0, message }
}

/// Reads and checks an archive in any of the three forms: a folder (its `index.jsonl`), or a
/// file, plain or gzipped; part records resolve against the folder the index is in.
pub fn read(path: &Path) -> Result<Archive, ArchiveError> {
    let (index, folder) = if path.is_dir() {
        (path.join(INDEX), path.to_path_buf())
    } else {
        (path.to_path_buf(), path.parent().map_or_else(|| PathBuf::from("."), Path::to_path_buf))
    };
    let bytes = std::fs::read(&index).map_err(|e| whole(format!("cannot read {}: {e}", index.display())))?;
    let text = if is_gzip(&bytes) {
        gunzip(&bytes).map_err(|e| whole(format!("not a readable gzip file: {e}")))?
    } else {
        String::from_utf8(bytes).map_err(|_| whole("neither UTF-8 text nor gzip".into()))?
    };
    Archive::from_index(&text, |p| read_part(&folder, p))
}

/// The text of one part, checked against its record.
fn read_part(folder: &Path, part: &PartRecord) -> Result<String, String> {
    if !is_part_name(&part.file) {
        return Err(format!("not a part name (expected {})", part_name("<job hash>")));
    }
    let bytes = std::fs::read(folder.join(&part.file)).map_err(|e| format!("cannot read it: {e}"))?;
    let text = gunzip(&bytes).map_err(|e| format!("not a readable gzip file: {e}"))?;
    if sha256_hex(text.as_bytes()) != part.sha256 {
        return Err("its content is not the one the index names (SHA-256 differs)".into());
    }
    Ok(text)
}

/// Writes `archive` as the folder `dir` (created if missing): the parts of the finished jobs
/// whose content changed, then the index, then the removal of parts no job names any more.
/// Returns the index's path.
pub fn write_folder(dir: &Path, archive: &Archive) -> io::Result<PathBuf> {
    let parts_dir = dir.join(PARTS);
    std::fs::create_dir_all(&parts_dir)?;
    let mut index = String::new();
    let mut kept = std::collections::HashSet::new();
    for record in archive.records() {
        let Record::Job(job) = &record else {
            index += &record.line();
            continue;
        };
        if job.result.is_none() {
            index += &record.line();
            continue;
        }
        let text = record.line();
        let file = part_name(&job.hash);
        let bytes = gzip(&text);
        let path = dir.join(&file);
        if std::fs::read(&path).ok().as_deref() != Some(&bytes[..]) {
            write_atomic(&path, &bytes)?;
        }
        index += &Record::Part(PartRecord { file: file.clone(), sha256: sha256_hex(text.as_bytes()) }).line();
        kept.insert(file);
    }
    let index_path = dir.join(INDEX);
    write_atomic(&index_path, index.as_bytes())?;
    for entry in std::fs::read_dir(&parts_dir)? {
        let name = entry?.file_name().to_string_lossy().into_owned();
        let file = format!("{PARTS}/{name}");
        let stale_part = is_part_name(&file) && !kept.contains(&file);
        let stale_temp = name.starts_with('.') && name.contains(".tmp-");
        if stale_part || stale_temp {
            std::fs::remove_file(parts_dir.join(&name))?;
        }
    }
    Ok(index_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gzip_is_deterministic_and_round_trips() {
        let text = "{\"a\":1}\n".repeat(100);
        let (a, b) = (gzip(&text), gzip(&text));
        assert_eq!(a, b, "the same text gives the same bytes");
        assert!(is_gzip(&a) && a.len() < text.len() / 5, "{} bytes for {}", a.len(), text.len());
        assert_eq!(&a[4..8], &[0, 0, 0, 0], "modification time 0");
        assert_eq!(a[9], 255, "OS byte unknown");
        assert_eq!(gunzip(&a).unwrap(), text);
    }

    #[test]
    fn part_names_stay_inside_the_folder() {
        assert!(is_part_name(&part_name("0123abcdef")));
        for bad in ["jobs/../x.jsonl.gz", "/etc/passwd", "jobs/ABC.jsonl.gz", "jobs/.jsonl.gz", "other/ab.jsonl.gz", "jobs/ab.jsonl"] {
            assert!(!is_part_name(bad), "{bad}");
        }
    }
}
