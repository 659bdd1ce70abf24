//! A sweep's archive: the study, its targets, every job of its grid and each finished job's whole
//! `result.json`, as JSON Lines (`sweep export`; `sweep report` writes it as the folder `archive/`
//! of [`files`], one compressed part per finished job).
//!
//! Why: the database, the run directories and the checkpoints live on one machine's disk. A
//! study's finished work must outlive that machine (a scratch file system that is purged, a
//! cluster account that ends, a laptop that is replaced), and the database itself is neither
//! diffable nor small. The archive is both: text, one record a line, jobs in grid order, so a
//! grid that grows changes it by changed lines only (≈ 75 kB of text per finished job on the
//! paper grid, ≈ 24 kB gzipped). `sweep import` rebuilds a database from it in which the study is as it was: its
//! finished jobs done with the same stored results (every key and number; the text compact),
//! failed jobs failed, the others pending, so that `sweep report` regenerates the same report and
//! `sweep run` goes on with the jobs that are left.
//!
//! What it does not carry: run directories and checkpoints (a job that was half-way starts
//! again), the attempts table (each job keeps its counts), fits (recomputed by `sweep fit`/`report`) and the two-grain collisions (rerun by `report`).
//!
//! Every record is checked when read: the job identities are recomputed from their canonical
//! parameters, every result is parsed as at ingestion, and the first bad line is named (with the
//! part it is in).

pub mod files;

use crate::identity::{parse_job_json, parse_target_json, sha256_hex};
use crate::ingest::parse_result;
use serde::{Deserialize, Serialize};
use std::collections::{HashMap, HashSet};

/// Version of the record layout below. Readers refuse other versions.
pub const FORMAT: u32 = 1;

/// One line of an archive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "record", rename_all = "snake_case")]
pub enum Record {
    /// The first line: the study as stored.
    Sweep(SweepRecord),
    /// A target of the study's jobs.
    Target(TargetRecord),
    /// A job of the grid, with its result if it is done.
    Job(JobRecord),
    /// In the index of an archive folder only ([`files`]): the place of a finished job's record,
    /// which is in a part file of its own.
    Part(PartRecord),
}

impl Record {
    /// The record as one line of an archive (compact JSON and a newline).
    pub fn line(&self) -> String {
        serde_json::to_string(self).expect("plain data serializes") + "\n"
    }
}

/// Where a job record is kept in an archive folder: a gzipped JSON Lines file, relative to the
/// folder, and the SHA-256 of its text (checked when read, so that a part swapped, truncated or
/// edited is named rather than imported).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartRecord {
    /// The part's path relative to the archive folder (`jobs/<hash>.jsonl.gz`).
    pub file: String,
    /// SHA-256 of its decompressed text.
    pub sha256: String,
}

/// The study (`sweeps` row).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, sqlx::FromRow)]
pub struct SweepRecord {
    /// [`FORMAT`] of the file (filled in by the writer).
    #[sqlx(skip)]
    #[serde(default)]
    pub format: u32,
    /// Study name.
    pub name: String,
    /// The spec file it was last run from.
    pub spec_path: String,
    /// SHA-256 of the spec text.
    pub spec_sha256: String,
    /// The spec text itself.
    pub spec_toml: String,
    /// Engine compat version of its jobs.
    pub compat_version: i64,
    /// Engine version of the last run.
    pub engine_version: String,
}

/// A target (`targets` row): its canonical parameters and what `impact target --json` printed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, sqlx::FromRow)]
pub struct TargetRecord {
    /// Identity: SHA-256 of `params_json`.
    pub hash: String,
    /// Canonical parameters (with the compat version).
    pub params_json: String,
    /// `impact target --json` of the build, if it was built.
    pub info_json: Option<String>,
}

/// A job of the grid and its membership of the sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JobRecord {
    /// Identity: SHA-256 of `params_json`.
    pub hash: String,
    /// Canonical parameters (with the compat version).
    pub params_json: String,
    /// Identity of its target.
    pub target_hash: String,
    /// Position in the grid.
    pub position: i64,
    /// Impact index within its cell.
    pub impact_index: i64,
    /// Energy-spectrum cell.
    pub spectrum: bool,
    /// A snapshot run.
    pub snapshot: bool,
    /// Retry budget.
    pub max_attempts: i64,
    /// Launches it took (finished and failed jobs; 0 for the others, which start afresh).
    #[serde(default)]
    pub attempts: i64,
    /// Retryable failures on the way (finished and failed jobs; 0 for the others).
    #[serde(default)]
    pub failures: i64,
    /// The error of a job that failed for good (it stays failed: `sweep run --retry-failed`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
    /// The stored result of a finished job.
    pub result: Option<ResultRecord>,
}

/// The stored result of a finished job (`results` row; the columns are derived from it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultRecord {
    /// When it was first ingested (ms since the Unix epoch).
    pub ingested_ms: i64,
    /// How often it was ingested.
    pub ingestions: i64,
    /// The whole `result.json`, as a JSON value: every key and number as stored (serde_json's
    /// `float_roundtrip` reads each float back to the same bits), without the engine's
    /// indentation, which doubled the size.
    pub result: serde_json::Value,
}

impl ResultRecord {
    /// The result as text to store (compact JSON).
    pub fn result_json(&self) -> String {
        serde_json::to_string(&self.result).expect("a JSON value serializes")
    }
}

/// A whole archive, checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Archive {
    /// The study.
    pub sweep: SweepRecord,
    /// Its targets, by hash.
    pub targets: Vec<TargetRecord>,
    /// Its jobs in grid order.
    pub jobs: Vec<JobRecord>,
}

/// Why an archive cannot be read: the part file (of an archive folder), the 1-based line and what
/// is wrong with it.
#[derive(Debug)]
pub struct ArchiveError {
    /// The part file the line is in (`None`: the file or index itself).
    pub part: Option<String>,
    /// Line number (1-based; 0 for the file as a whole).
    pub line: usize,
    /// What is wrong, on one line.
    pub message: String,
}

impl std::fmt::Display for ArchiveError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match (&self.part, self.line) {
            (Some(p), n) => write!(f, "{p} line {n}: {}", self.message),
            (None, 0) => write!(f, "{}", self.message),
            (None, n) => write!(f, "line {n}: {}", self.message),
        }
    }
}

impl std::error::Error for ArchiveError {}

fn bad(line: usize, message: impl Into<String>) -> ArchiveError {
    ArchiveError { part: None, line, message: message.into() }
}

impl Archive {
    /// The archive as text: the sweep, the targets by hash, the jobs in grid order, one JSON
    /// object a line.
    pub fn to_jsonl(&self) -> String {
        self.records().iter().map(Record::line).collect()
    }

    /// The records of [`Archive::to_jsonl`], in its order (the sweep stamped with [`FORMAT`]).
    pub fn records(&self) -> Vec<Record> {
        let mut sweep = self.sweep.clone();
        sweep.format = FORMAT;
        let mut targets = self.targets.clone();
        targets.sort_by(|a, b| a.hash.cmp(&b.hash));
        let mut jobs: Vec<&JobRecord> = self.jobs.iter().collect();
        jobs.sort_by_key(|j| j.position);
        std::iter::once(Record::Sweep(sweep))
            .chain(targets.into_iter().map(Record::Target))
            .chain(jobs.into_iter().cloned().map(Record::Job))
            .collect()
    }

    /// Reads and checks a single-file archive: the sweep first, in [`FORMAT`]; every identity
    /// recomputed; every job of the sweep's compat version, on a listed target, at its own
    /// position; every result parsed as at ingestion. Part records belong to archive folders
    /// ([`files::read`]) and are refused here.
    pub fn from_jsonl(text: &str) -> Result<Archive, ArchiveError> {
        Archive::from_index(text, |_| Err("a part record, which only an archive folder's index holds".into()))
    }

    /// As [`Archive::from_jsonl`], with each part record replaced by the records of the text that
    /// `part` returns for it (job records only); errors in a part name it.
    pub fn from_index(text: &str, mut part: impl FnMut(&PartRecord) -> Result<String, String>) -> Result<Archive, ArchiveError> {
        let mut reader = Reader::default();
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let record: Record = serde_json::from_str(line).map_err(|e| bad(n, format!("not an archive record: {e}")))?;
            let Record::Part(p) = record else {
                reader.take(record).map_err(|m| bad(n, m))?;
                continue;
            };
            if reader.sweep.is_none() {
                return Err(bad(n, "the first record is not the sweep"));
            }
            let body = part(&p).map_err(|m| bad(n, format!("part {}: {m}", p.file)))?;
            for (j, line) in body.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
                let in_part = |m: String| ArchiveError { part: Some(p.file.clone()), line: j + 1, message: m };
                let record: Record = serde_json::from_str(line).map_err(|e| in_part(format!("not an archive record: {e}")))?;
                if !matches!(record, Record::Job(_)) {
                    return Err(in_part("a part holds job records only".into()));
                }
                reader.take(record).map_err(in_part)?;
            }
        }
        reader.finish()
    }

    /// The finished jobs (those with a result).
    pub fn finished(&self) -> impl Iterator<Item = &JobRecord> {
        self.jobs.iter().filter(|j| j.result.is_some())
    }
}

/// The checks of [`Archive::from_index`], one record at a time.
#[derive(Default)]
struct Reader {
    sweep: Option<SweepRecord>,
    targets: HashMap<String, TargetRecord>,
    jobs: Vec<JobRecord>,
    positions: HashSet<i64>,
    hashes: HashSet<String>,
}

impl Reader {
    fn take(&mut self, record: Record) -> Result<(), String> {
        let Some(s) = &self.sweep else {
            let Record::Sweep(s) = record else { return Err("the first record is not the sweep".into()) };
            if s.format != FORMAT {
                return Err(format!("archive format {} (this sweep reads format {FORMAT})", s.format));
            }
            if sha256_hex(s.spec_toml.as_bytes()) != s.spec_sha256 {
                return Err("spec_sha256 is not the SHA-256 of spec_toml".into());
            }
            self.sweep = Some(s);
            return Ok(());
        };
        let compat = u32::try_from(s.compat_version).map_err(|_| "negative compat version".to_string())?;
        match record {
            Record::Sweep(_) => return Err("a second sweep record".into()),
            Record::Part(_) => return Err("a part record here".into()),
            Record::Target(t) => {
                let (c, _) = parse_target_json(&t.params_json).map_err(|e| format!("target parameters: {e}"))?;
                if sha256_hex(t.params_json.as_bytes()) != t.hash {
                    return Err(format!("target {}: the hash is not that of its parameters", short(&t.hash)));
                }
                if c != compat {
                    return Err(format!("target {} is of compat version {c}, the sweep of {compat}", short(&t.hash)));
                }
                self.targets.insert(t.hash.clone(), t);
            }
            Record::Job(j) => {
                let (c, params) = parse_job_json(&j.params_json).map_err(|e| format!("job parameters: {e}"))?;
                let who = short(&j.hash);
                if sha256_hex(j.params_json.as_bytes()) != j.hash {
                    return Err(format!("job {who}: the hash is not that of its parameters"));
                }
                if c != compat {
                    return Err(format!("job {who} is of compat version {c}, the sweep of {compat}"));
                }
                if !self.targets.contains_key(&j.target_hash) {
                    return Err(format!("job {who}: its target {} is not listed before it", short(&j.target_hash)));
                }
                if !self.positions.insert(j.position) || !self.hashes.insert(j.hash.clone()) {
                    return Err(format!("job {who}: a second job at position {} or with this hash", j.position));
                }
                if let Some(r) = &j.result {
                    parse_result(&r.result_json(), &params).map_err(|e| format!("job {who}: {e}"))?;
                }
                self.jobs.push(j);
            }
        }
        Ok(())
    }

    fn finish(self) -> Result<Archive, ArchiveError> {
        let sweep = self.sweep.ok_or_else(|| bad(0, "empty: no sweep record"))?;
        let mut targets: Vec<TargetRecord> = self.targets.into_values().collect();
        targets.sort_by(|a, b| a.hash.cmp(&b.hash));
        let mut jobs = self.jobs;
        jobs.sort_by_key(|j| j.position);
        Ok(Archive { sweep, targets, jobs })
    }
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}
