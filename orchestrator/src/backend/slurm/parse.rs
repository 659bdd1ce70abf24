//! Pure functions over SLURM's command output (`sbatch --parsable`, `squeue -o`, `scontrol show
//! config`) and the `--array` specification, tested on real captures from
//! `scripts/slurm/fixtures/` (Slurm 22.05). No process is started here.

use std::collections::BTreeSet;

/// The `squeue` format the backend asks for: one line per array task with `-r`, `-t all` adds
/// the tasks that ended within `MinJobAge`. `%i` job id as printed (`12_3`, `12_[4-9%2]`, `12`),
/// `%F` array job id, `%K` task index (`N/A` for a record standing for not-listed tasks),
/// `%A` the task's own job id, `%T` state, `%r` reason.
pub const SQUEUE_FORMAT: &str = "%i|%F|%K|%A|%T|%r";

/// A job state as `squeue %T` prints it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    /// Waiting for resources, a throttle (`JobArrayTaskLimit`), a begin time, a hold.
    Pending,
    /// Running, or in a transition while it still holds its node (`COMPLETING`, `CONFIGURING`,
    /// `SUSPENDED`, `SIGNALING`, `STAGE_OUT`, `STOPPED`, `RESIZING`).
    Running,
    /// Put back into the queue by SLURM (`REQUEUED`, `REQUEUE_HOLD`, `REQUEUE_FED`,
    /// `SPECIAL_EXIT`): it will run again.
    Requeued,
    /// Ended with exit status 0 of the batch script.
    Completed,
    /// Ended otherwise: `FAILED`, `CANCELLED`, `TIMEOUT`, `NODE_FAIL`, `PREEMPTED`,
    /// `OUT_OF_MEMORY`, `BOOT_FAIL`, `DEADLINE`, `REVOKED`.
    Ended,
    /// A state this code does not know (treated as alive: never a reason to call a task lost).
    Unknown,
}

impl JobState {
    /// Reads a `%T` state name.
    pub fn parse(s: &str) -> JobState {
        match s.trim() {
            "PENDING" | "RESV_DEL_HOLD" => JobState::Pending,
            "RUNNING" | "COMPLETING" | "CONFIGURING" | "SUSPENDED" | "SIGNALING" | "STAGE_OUT" | "STOPPED"
            | "RESIZING" => JobState::Running,
            "REQUEUED" | "REQUEUE_HOLD" | "REQUEUE_FED" | "SPECIAL_EXIT" => JobState::Requeued,
            "COMPLETED" => JobState::Completed,
            "FAILED" | "CANCELLED" | "TIMEOUT" | "NODE_FAIL" | "PREEMPTED" | "OUT_OF_MEMORY" | "BOOT_FAIL"
            | "DEADLINE" | "REVOKED" => JobState::Ended,
            _ => JobState::Unknown,
        }
    }

    /// Whether SLURM may still run (or is running) the task: a worker may yet write its files.
    pub fn is_alive(self) -> bool {
        matches!(self, JobState::Pending | JobState::Running | JobState::Requeued | JobState::Unknown)
    }

    /// Waiting in the queue rather than holding a node.
    pub fn is_queued(self) -> bool {
        matches!(self, JobState::Pending | JobState::Requeued)
    }
}

/// Which tasks of an array a `squeue` line stands for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Tasks {
    /// One array task.
    One(u32),
    /// Several tasks folded into one line (`12_[2-4%2]`, without `-r`).
    Set(Vec<u32>),
    /// No task index: a job that is not an array, or the record SLURM keeps for an array's
    /// tasks that are not listed one by one (`%K` = `N/A`, e.g. after `scancel --state=PENDING`).
    Unlisted,
}

/// One line of `squeue -h -o FORMAT`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SqueueRow {
    /// The array job id (the job id for a job that is not an array).
    pub array_job_id: u64,
    /// The tasks the line stands for.
    pub tasks: Tasks,
    /// The task's own job id (`%A`), if the format has it.
    pub job_id: Option<u64>,
    /// The state.
    pub state: JobState,
    /// The state as printed (`FAILED`).
    pub state_name: String,
    /// The reason (`JobArrayTaskLimit`, `NonZeroExitCode`, `None`), if the format has it.
    pub reason: String,
}

/// Parses an array index set as in `--array` or a folded `squeue` id: `0-4%2`, `2,4%2`,
/// `0,5-9`, `7`. The throttle (`%K`) is dropped. `None` for anything else.
pub fn parse_index_set(s: &str) -> Option<Vec<u32>> {
    let body = s.split('%').next()?.trim();
    if body.is_empty() {
        return None;
    }
    let mut out = BTreeSet::new();
    for part in body.split(',') {
        // A range may carry a step: 0-15:4.
        let (range, step) = match part.split_once(':') {
            Some((r, st)) => (r, st.parse::<u32>().ok().filter(|s| *s > 0)?),
            None => (part, 1),
        };
        match range.split_once('-') {
            Some((a, b)) => {
                let (a, b) = (a.trim().parse::<u32>().ok()?, b.trim().parse::<u32>().ok()?);
                if b < a || b - a > 10_000_000 {
                    return None;
                }
                out.extend((a..=b).step_by(step as usize));
            }
            None => {
                out.insert(range.trim().parse::<u32>().ok()?);
            }
        }
    }
    Some(out.into_iter().collect())
}

/// Parses a job id as `squeue %i` prints it: `12_3`, `12_[2-4%2]`, `12`.
pub fn parse_job_id(s: &str) -> Option<(u64, Tasks)> {
    let s = s.trim();
    match s.split_once('_') {
        None => Some((s.parse().ok()?, Tasks::Unlisted)),
        Some((job, rest)) => {
            let job = job.parse().ok()?;
            if let Some(inner) = rest.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
                Some((job, Tasks::Set(parse_index_set(inner)?)))
            } else {
                Some((job, Tasks::One(rest.parse().ok()?)))
            }
        }
    }
}

/// Parses `squeue -h -o FORMAT` output (columns separated by `|`). The columns understood are
/// `%i`, `%F`, `%K`, `%A`, `%T`, `%r`; others are skipped. `%T` and one of `%i`/`%F` must be
/// present. Lines that do not fit the format are an error naming the line (so a changed output
/// is noticed rather than misread).
pub fn parse_squeue(text: &str, format: &str) -> Result<Vec<SqueueRow>, String> {
    let cols: Vec<&str> = format.split('|').map(str::trim).collect();
    let at = |c: &str| cols.iter().position(|x| *x == c);
    let (ci, cf, ck, ca, ct, cr) = (at("%i"), at("%F"), at("%K"), at("%A"), at("%T"), at("%r"));
    let ct = ct.ok_or_else(|| format!("squeue format {format:?} has no %T"))?;
    if ci.is_none() && cf.is_none() {
        return Err(format!("squeue format {format:?} has neither %i nor %F"));
    }
    let mut rows = Vec::new();
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty()) {
        let bad = || format!("unexpected squeue line {line:?} for format {format:?}");
        let f: Vec<&str> = line.split('|').collect();
        if f.len() != cols.len() {
            return Err(bad());
        }
        let from_id = match ci {
            Some(i) => Some(parse_job_id(f[i]).ok_or_else(bad)?),
            None => None,
        };
        let array_job_id = match cf {
            Some(i) => f[i].trim().parse::<u64>().map_err(|_| bad())?,
            None => from_id.as_ref().map(|(j, _)| *j).ok_or_else(bad)?,
        };
        let tasks = match ck {
            Some(i) => match f[i].trim() {
                "N/A" => Tasks::Unlisted,
                k => match k.parse::<u32>() {
                    Ok(n) => Tasks::One(n),
                    Err(_) => Tasks::Set(parse_index_set(k).ok_or_else(bad)?),
                },
            },
            None => from_id.map(|(_, t)| t).unwrap_or(Tasks::Unlisted),
        };
        let job_id = match ca {
            Some(i) => Some(f[i].trim().parse::<u64>().map_err(|_| bad())?),
            None => None,
        };
        let state_name = f[ct].trim().to_string();
        if state_name.is_empty() || !state_name.chars().all(|c| c.is_ascii_uppercase() || c == '_') {
            return Err(bad());
        }
        rows.push(SqueueRow {
            array_job_id,
            tasks,
            job_id,
            state: JobState::parse(&state_name),
            state_name,
            reason: cr.map(|i| f[i].trim().to_string()).unwrap_or_default(),
        });
    }
    Ok(rows)
}

/// Whether squeue's error output means that it knows none of the job ids asked for (it says so,
/// with status 1, only when a single unknown id was given; several unknown ids print nothing).
pub fn squeue_says_unknown(stderr: &str) -> bool {
    stderr.contains("Invalid job id specified")
}

/// The job id printed by `sbatch --parsable`: `12` or `12;cluster`.
pub fn parse_sbatch_parsable(stdout: &str) -> Result<u64, String> {
    let line = stdout.lines().map(str::trim).find(|l| !l.is_empty()).ok_or("sbatch printed no job id")?;
    let id = line.split(';').next().unwrap_or(line).trim();
    id.parse::<u64>().map_err(|_| format!("sbatch printed {line:?}, not a job id"))
}

/// The message of a failed sbatch, on one line: its `error:` lines, else its last line.
pub fn sbatch_error(stderr: &str) -> String {
    let errors: Vec<&str> = stderr.lines().map(str::trim).filter(|l| l.contains("error:")).collect();
    let text = if errors.is_empty() {
        // e.g. "sbatch: unrecognized option '--frob'" followed by a pointer to --help.
        let lines: Vec<&str> = stderr.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with("Try ")).collect();
        if lines.is_empty() { "no message".to_string() } else { lines.join("; ") }
    } else {
        errors.join("; ")
    };
    text.chars().take(400).collect()
}

/// Whether an sbatch failure is worth another try (the controller was busy or unreachable),
/// as opposed to a submission it refused.
pub fn sbatch_error_is_transient(message: &str) -> bool {
    let m = message.to_ascii_lowercase();
    ["timed out", "temporarily unavailable", "unable to contact", "socket", "slurm_persist_conn", "try again"]
        .iter()
        .any(|k| m.contains(k))
}

/// `MaxArraySize` from `scontrol show config`: array task indices must be below it.
pub fn parse_max_array_size(config: &str) -> Option<u32> {
    config.lines().find_map(|l| {
        let (k, v) = l.split_once('=')?;
        (k.trim() == "MaxArraySize").then(|| v.trim().parse().ok()).flatten()
    })
}

/// The `--array` value for a dense array of `count` tasks: `0-(count-1)`, with `%K` if capped.
pub fn array_spec(count: usize, max_running: Option<u32>) -> String {
    let last = count.saturating_sub(1);
    let range = if last == 0 { "0".to_string() } else { format!("0-{last}") };
    match max_running {
        Some(k) => format!("{range}%{k}"),
        None => range,
    }
}

/// `--time` for a limit in seconds: whole minutes (SLURM's unit).
pub fn time_spec(limit_s: u64) -> String {
    limit_s.div_ceil(60).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A capture from `scripts/slurm/fixtures/` without the `rc=N` line the capture appended.
    macro_rules! fixture {
        ($name:literal) => {
            strip_rc(include_str!(concat!("../../../../scripts/slurm/fixtures/", $name)))
        };
    }

    fn strip_rc(text: &str) -> String {
        text.lines().filter(|l| !l.starts_with("rc=")).map(|l| format!("{l}\n")).collect()
    }

    fn by_task(rows: &[SqueueRow]) -> Vec<(u64, Tasks, &str)> {
        let mut v: Vec<_> = rows.iter().map(|r| (r.array_job_id, r.tasks.clone(), r.state_name.as_str())).collect();
        v.sort_by_key(|(j, t, _)| (*j, format!("{t:?}")));
        v
    }

    #[test]
    fn sbatch_parsable_gives_the_array_job_id() {
        assert_eq!(parse_sbatch_parsable(&fixture!("sbatch_parsable_array.txt")), Ok(2));
        assert_eq!(parse_sbatch_parsable(&fixture!("sbatch_parsable_single.txt")), Ok(18));
        assert_eq!(parse_sbatch_parsable("4711;cluster2\n"), Ok(4711), "multi-cluster suffix");
        assert!(parse_sbatch_parsable("").is_err());
        assert!(parse_sbatch_parsable("Submitted batch job 3\n").is_err(), "not --parsable output");
    }

    #[test]
    fn sbatch_errors_are_one_line_and_classified() {
        let too_big = fixture!("sbatch_error_array_too_big.txt");
        let msg = sbatch_error(&too_big);
        assert_eq!(msg, "sbatch: error: Batch job submission failed: Invalid job array specification");
        assert!(!sbatch_error_is_transient(&msg), "a refused array is not retried");
        assert!(sbatch_error_is_transient("sbatch: error: Batch job submission failed: Socket timed out on send/recv operation"));
        assert!(sbatch_error_is_transient("sbatch: error: Unable to contact slurm controller (connect failure)"));
        assert_eq!(
            sbatch_error("sbatch: unrecognized option '--frob'\nTry \"sbatch --help\" for more information\n"),
            "sbatch: unrecognized option '--frob'"
        );
        assert_eq!(sbatch_error(""), "no message");
    }

    #[test]
    fn expanded_squeue_lists_every_task_with_its_state() {
        let rows = parse_squeue(&fixture!("squeue_array_expanded.txt"), "%i|%T|%r").unwrap();
        assert_eq!(rows.len(), 5);
        let pending: Vec<_> = rows.iter().filter(|r| r.state == JobState::Pending).map(|r| r.tasks.clone()).collect();
        assert_eq!(pending, vec![Tasks::One(2), Tasks::One(3), Tasks::One(4)]);
        assert!(rows.iter().all(|r| r.array_job_id == 2));
        assert!(rows.iter().filter(|r| r.state == JobState::Running).all(|r| r.reason == "None"));
        assert_eq!(rows[0].reason, "JobArrayTaskLimit");

        let rows = parse_squeue(&fixture!("squeue_array_fields.txt"), "%i|%A|%F|%K|%T|%r|%M|%l").unwrap();
        let own: Vec<_> = rows.iter().map(|r| (r.tasks.clone(), r.job_id)).collect();
        assert!(own.contains(&(Tasks::One(0), Some(3))) && own.contains(&(Tasks::One(1), Some(4))), "{own:?}");
        assert!(own.contains(&(Tasks::One(4), Some(2))), "pending tasks show the array id as their own: {own:?}");
    }

    #[test]
    fn folded_pending_ranges_expand_without_the_throttle() {
        let rows = parse_squeue(&fixture!("squeue_array_pending_range.txt"), "%i|%T|%r").unwrap();
        assert_eq!(rows[0].tasks, Tasks::Set(vec![2, 3, 4]), "2_[2-4%2]");
        let rows = parse_squeue(&fixture!("squeue_after_scancel_pending_task.txt"), "%i|%T|%r").unwrap();
        assert_eq!(rows[0].tasks, Tasks::Set(vec![2, 4]), "2_[2,4%2]: task 3 was cancelled");
        let rows = parse_squeue(&fixture!("squeue_after_scancel_range.txt"), "%i|%T|%r").unwrap();
        assert_eq!(rows[0].tasks, Tasks::Set(vec![1, 5]), "25_[1,5%1]");
        assert_eq!(rows[1].tasks, Tasks::One(0));
        // %K of a folded row is the range too.
        let rows = parse_squeue(&fixture!("squeue_array_range_fields.txt"), "%i|%A|%F|%K|%T|%r").unwrap();
        assert_eq!(rows[0].tasks, Tasks::Set((1..=9).collect()));
        assert_eq!(rows[0].array_job_id, 27);
    }

    #[test]
    fn a_cancelled_pending_task_is_simply_absent() {
        let rows = parse_squeue(&fixture!("squeue_all_states_after_scancel.txt"), "%i|%A|%T|%r|%E").unwrap();
        assert_eq!(
            by_task(&rows),
            vec![
                (2, Tasks::One(0), "CANCELLED"),
                (2, Tasks::One(1), "RUNNING"),
                (2, Tasks::One(2), "RUNNING"),
                (2, Tasks::One(4), "PENDING"),
            ]
        );
        assert!(!rows.iter().any(|r| r.tasks == Tasks::One(3)), "2_3 vanished without trace");
        let finished = parse_squeue(&fixture!("squeue_all_states_finished_array.txt"), "%i|%A|%T|%r").unwrap();
        assert!(!finished.iter().any(|r| r.tasks == Tasks::One(3)));
        assert_eq!(finished.iter().filter(|r| r.state == JobState::Completed).count(), 3);
        assert!(finished.iter().all(|r| !r.state.is_alive()));
    }

    #[test]
    fn ended_states_are_not_alive_and_pending_ones_are() {
        let failed = parse_squeue(&fixture!("squeue_all_states_failed_task.txt"), "%i|%A|%T|%r").unwrap();
        let f: Vec<_> = failed.iter().map(|r| (r.array_job_id, r.tasks.clone(), r.state, r.reason.as_str())).collect();
        assert!(f.contains(&(10, Tasks::One(1), JobState::Ended, "NonZeroExitCode")), "{f:?}");
        assert!(f.contains(&(11, Tasks::Unlisted, JobState::Ended, "JobLaunchFailure")), "{f:?}");
        assert!(f.contains(&(9, Tasks::Unlisted, JobState::Running, "None")), "{f:?}");
        let launch = parse_squeue(&fixture!("squeue_all_states_launch_failure_array.txt"), "%i|%A|%T|%r").unwrap();
        assert_eq!(launch.len(), 5);
        assert!(launch.iter().all(|r| r.state == JobState::Ended && r.reason == "JobLaunchFailure"));
        let timeout = parse_squeue(&fixture!("squeue_all_states_timeout.txt"), "%i|%A|%T|%r").unwrap();
        assert_eq!(timeout[0].state, JobState::Pending, "a requeued task waits for its BeginTime");
        assert!(timeout[0].state.is_alive() && timeout[0].state.is_queued());
        assert_eq!((timeout[1].state, timeout[1].reason.as_str()), (JobState::Ended, "TimeLimit"));
        let whole = parse_squeue(&fixture!("squeue_all_states_whole_array_cancelled.txt"), "%i|%A|%T|%r").unwrap();
        assert!(whole.iter().all(|r| r.state_name == "CANCELLED" && !r.state.is_alive()));
        let requeued = parse_squeue(&fixture!("squeue_requeued_task_pending_begintime.txt"), "%i|%A|%T|%r").unwrap();
        assert_eq!(requeued[1].tasks, Tasks::One(0));
        assert_eq!((requeued[1].state, requeued[1].reason.as_str(), requeued[1].job_id), (JobState::Pending, "BeginTime", Some(8)));
        let self_requeued =
            parse_squeue(&fixture!("squeue_self_requeued_after_usr1.txt"), "%i|%A|%T|%r|%M|%l|%S").unwrap();
        assert_eq!(self_requeued[0].tasks, Tasks::One(7));
        assert!(self_requeued[0].state.is_alive());
    }

    #[test]
    fn the_backends_own_format_reads_the_unlisted_record() {
        // Captured with SQUEUE_FORMAT after `scancel --state=PENDING 11` and
        // `scancel --signal=TERM --batch --state=RUNNING 11` (what an interrupt of sweep does):
        // the cancelled pending tasks 2 and 3 are one record without an index.
        let rows = parse_squeue(&fixture!("squeue_sweep_format_after_interrupt.txt"), SQUEUE_FORMAT).unwrap();
        assert_eq!(
            by_task(&rows),
            vec![(11, Tasks::One(0), "FAILED"), (11, Tasks::One(1), "FAILED"), (11, Tasks::Unlisted, "CANCELLED")]
        );
        assert_eq!(rows[1].job_id, Some(13));
        let running = parse_squeue(&fixture!("squeue_sweep_format_running.txt"), SQUEUE_FORMAT).unwrap();
        assert!(running.iter().any(|r| r.tasks == Tasks::One(0) && r.state == JobState::Running));
        assert!(running.iter().filter(|r| r.state == JobState::Pending).count() >= 1);
    }

    #[test]
    fn unknown_jobs_and_unreadable_lines() {
        assert!(squeue_says_unknown(&fixture!("squeue_unknown_job.txt")));
        assert!(!squeue_says_unknown("slurm_load_jobs error: Unable to contact slurm controller (connect failure)"));
        assert_eq!(parse_squeue("", SQUEUE_FORMAT), Ok(vec![]));
        // The human default format is not the asked-for one: an error, not a misreading.
        let err = parse_squeue(&fixture!("squeue_default.txt"), "%i|%T|%r").unwrap_err();
        assert!(err.contains("unexpected squeue line"), "{err}");
        assert!(parse_squeue("2_1|RUNNING", "%i|%T|%r").is_err(), "too few columns");
        assert!(parse_squeue("2_x|RUNNING|None", "%i|%T|%r").is_err(), "bad index");
        assert!(parse_squeue("2_1|running|None", "%i|%T|%r").is_err(), "not a state name");
        assert!(parse_squeue("2_1|None", "%i|%r").is_err(), "no %T in the format");
    }

    #[test]
    fn states() {
        for s in ["PENDING", "RESV_DEL_HOLD"] {
            assert_eq!(JobState::parse(s), JobState::Pending, "{s}");
        }
        for s in ["RUNNING", "COMPLETING", "CONFIGURING", "SUSPENDED", "SIGNALING", "STAGE_OUT"] {
            assert_eq!(JobState::parse(s), JobState::Running, "{s}");
        }
        for s in ["FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "PREEMPTED", "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE"] {
            assert!(!JobState::parse(s).is_alive(), "{s}");
        }
        assert!(JobState::parse("SOMETHING_NEW").is_alive(), "an unknown state is never taken for an ended task");
        assert!(!JobState::parse("RUNNING").is_queued());
    }

    #[test]
    fn index_sets_and_array_specs() {
        assert_eq!(parse_index_set("0-4%2"), Some(vec![0, 1, 2, 3, 4]));
        assert_eq!(parse_index_set("0,5-9"), Some(vec![0, 5, 6, 7, 8, 9]));
        assert_eq!(parse_index_set("0-15:4"), Some(vec![0, 4, 8, 12]));
        assert_eq!(parse_index_set("7"), Some(vec![7]));
        assert_eq!(parse_index_set("4-2"), None);
        assert_eq!(parse_index_set("a-b"), None);
        assert_eq!(parse_index_set(""), None);
        assert_eq!(array_spec(5, Some(2)), "0-4%2");
        assert_eq!(array_spec(1, None), "0");
        assert_eq!(array_spec(1000, None), "0-999");
        assert_eq!(parse_index_set(&array_spec(12, Some(3))), Some((0..12).collect()), "dense 0..M-1");
        assert_eq!(time_spec(120), "2");
        assert_eq!(time_spec(7200), "120");
    }

    #[test]
    fn max_array_size_from_the_config() {
        let config = "Configuration data as of 2026-12-13T21:00:00\nMailProg                = /bin/true\nMaxArraySize            = 10001\nMaxJobCount             = 100000\n";
        assert_eq!(parse_max_array_size(config), Some(10001));
        assert_eq!(parse_max_array_size("MaxJobCount = 5\n"), None);
    }
}
