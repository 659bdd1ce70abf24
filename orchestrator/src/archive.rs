//! A sweep's archive: the study, its targets, every job of its grid and each finished job's whole
//! `result.json`, as JSON Lines (`sweep export`, and `archive.jsonl` of `sweep report`).
//!
//! Why: the database, the run directories and the checkpoints live on one machine's disk. A
//! study's finished work must outlive that machine (a scratch file system that is purged, a
//! cluster account that ends, a laptop that is replaced), and the database itself is neither
//! diffable nor small. The archive is both: text, one record a line, jobs in grid order, so a
//! grid that grows changes it by changed lines only; tens of kB per finished job (≈ 80 kB on the
//! paper grid). `sweep import` rebuilds a database from it in which the study is as it was: its
//! finished jobs done with the same stored results (every key and number; the text compact),
//! failed jobs failed, the others pending, so that `sweep report` regenerates the same report and
//! `sweep run` goes on with the jobs that are left.
//!
//! What it does not carry: run directories and checkpoints (a job that was half-way starts
//! again), the attempts table (each job keeps its counts), fits (recomputed by `sweep fit`/`report`) and the two-grain collisions (rerun by `report`).
//!
//! Every record is checked when read: the job identities are recomputed from their canonical
//! parameters, every result is parsed as at ingestion, and the first bad line is named.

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

/// Why an archive cannot be read: the 1-based line and what is wrong with it.
#[derive(Debug, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct ArchiveError {
    /// Line number (1-based; 0 for the file as a whole).
    pub line: usize,
    /// What is wrong, on one line.
    pub message: String,
}

fn bad(line: usize, message: impl Into<String>) -> ArchiveError {
    ArchiveError { line, message: message.into() }
}

impl Archive {
    /// The archive as text: the sweep, the targets by hash, the jobs in grid order, one JSON
    /// object a line.
    pub fn to_jsonl(&self) -> String {
        let mut sweep = self.sweep.clone();
        sweep.format = FORMAT;
        let mut targets = self.targets.clone();
        targets.sort_by(|a, b| a.hash.cmp(&b.hash));
        let mut jobs: Vec<&JobRecord> = self.jobs.iter().collect();
        jobs.sort_by_key(|j| j.position);
        let mut out = String::new();
        let records = std::iter::once(Record::Sweep(sweep))
            .chain(targets.into_iter().map(Record::Target))
            .chain(jobs.into_iter().cloned().map(Record::Job));
        for r in records {
            out += &serde_json::to_string(&r).expect("plain data serializes");
            out.push('\n');
        }
        out
    }

    /// Reads and checks an archive: the sweep first, in [`FORMAT`]; every identity recomputed;
    /// every job of the sweep's compat version, on a listed target, at its own position; every
    /// result parsed as at ingestion.
    pub fn from_jsonl(text: &str) -> Result<Archive, ArchiveError> {
        let mut sweep: Option<SweepRecord> = None;
        let mut targets: HashMap<String, TargetRecord> = HashMap::new();
        let mut jobs = Vec::new();
        let mut positions = HashSet::new();
        let mut hashes = HashSet::new();
        for (i, line) in text.lines().enumerate() {
            let n = i + 1;
            if line.trim().is_empty() {
                continue;
            }
            let record: Record = serde_json::from_str(line).map_err(|e| bad(n, format!("not an archive record: {e}")))?;
            let Some(s) = &sweep else {
                let Record::Sweep(s) = record else { return Err(bad(n, "the first record is not the sweep")) };
                if s.format != FORMAT {
                    return Err(bad(n, format!("archive format {} (this sweep reads format {FORMAT})", s.format)));
                }
                if sha256_hex(s.spec_toml.as_bytes()) != s.spec_sha256 {
                    return Err(bad(n, "spec_sha256 is not the SHA-256 of spec_toml"));
                }
                sweep = Some(s);
                continue;
            };
            let compat = u32::try_from(s.compat_version).map_err(|_| bad(n, "negative compat version"))?;
            match record {
                Record::Sweep(_) => return Err(bad(n, "a second sweep record")),
                Record::Target(t) => {
                    let (c, _) = parse_target_json(&t.params_json).map_err(|e| bad(n, format!("target parameters: {e}")))?;
                    if sha256_hex(t.params_json.as_bytes()) != t.hash {
                        return Err(bad(n, format!("target {}: the hash is not that of its parameters", short(&t.hash))));
                    }
                    if c != compat {
                        return Err(bad(n, format!("target {} is of compat version {c}, the sweep of {compat}", short(&t.hash))));
                    }
                    targets.insert(t.hash.clone(), t);
                }
                Record::Job(j) => {
                    let (c, params) = parse_job_json(&j.params_json).map_err(|e| bad(n, format!("job parameters: {e}")))?;
                    let who = short(&j.hash);
                    if sha256_hex(j.params_json.as_bytes()) != j.hash {
                        return Err(bad(n, format!("job {who}: the hash is not that of its parameters")));
                    }
                    if c != compat {
                        return Err(bad(n, format!("job {who} is of compat version {c}, the sweep of {compat}")));
                    }
                    if !targets.contains_key(&j.target_hash) {
                        return Err(bad(n, format!("job {who}: its target {} is not listed before it", short(&j.target_hash))));
                    }
                    if !positions.insert(j.position) || !hashes.insert(j.hash.clone()) {
                        return Err(bad(n, format!("job {who}: a second job at position {} or with this hash", j.position)));
                    }
                    if let Some(r) = &j.result {
                        parse_result(&r.result_json(), &params).map_err(|e| bad(n, format!("job {who}: {e}")))?;
                    }
                    jobs.push(j);
                }
            }
        }
        let sweep = sweep.ok_or_else(|| bad(0, "empty: no sweep record"))?;
        let mut targets: Vec<TargetRecord> = targets.into_values().collect();
        targets.sort_by(|a, b| a.hash.cmp(&b.hash));
        jobs.sort_by_key(|j| j.position);
        Ok(Archive { sweep, targets, jobs })
    }

    /// The finished jobs (those with a result).
    pub fn finished(&self) -> impl Iterator<Item = &JobRecord> {
        self.jobs.iter().filter(|j| j.result.is_some())
    }
}

fn short(hash: &str) -> &str {
    hash.get(..12).unwrap_or(hash)
}
