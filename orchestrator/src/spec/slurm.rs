//! `[slurm]`: the SLURM backend's settings in a study file, and the checks that `sweep run`'s
//! command-line overrides of them share.

use super::validate::positive;
use serde::Deserialize;
use std::path::PathBuf;

/// `[slurm]`: settings of the SLURM backend. Every key is optional; command-line options of
/// `sweep run` override the first five. None of them is part of a job's identity.
///
/// ```toml
/// [slurm]
/// partition = "compute"          # sbatch --partition
/// account = "proj42"             # sbatch --account
/// time_limit_s = 7200            # sbatch --time (whole minutes)
/// max_running = 16               # the %K of --array=0-(M-1)%K
/// sbatch_args = ["--qos=normal", "--mem-per-cpu=2G"]
/// signal_before_s = 300          # --signal=B:USR1@300: checkpoint 5 min before the limit
/// max_array_size = 1000          # tasks per array (≤ the cluster's MaxArraySize)
/// shared_dir = "/scratch/me/impact"   # runs/, cache/, slurm/ on the shared filesystem
/// poll_s = 10                    # how often the run directories are looked at
/// lost_after_s = 60              # a task gone from squeue without an exit record is lost after this
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct SlurmSpec {
    /// Partition (or comma-separated partitions); the cluster's default if unset.
    pub partition: Option<String>,
    /// Account to charge; the user's default if unset.
    pub account: Option<String>,
    /// Time limit of each array task (s), a whole number of minutes; the partition's if unset.
    pub time_limit_s: Option<u64>,
    /// Array tasks running at once (`%K`); unlimited (the cluster decides) if unset.
    pub max_running: Option<u32>,
    /// Further `sbatch` arguments, verbatim.
    pub sbatch_args: Vec<String>,
    /// Seconds before the time limit at which the worker gets SIGUSR1 (checkpoint, exit 75,
    /// resubmitted with `--resume`); 0 sends no signal. `None`: [`DEFAULT_SIGNAL_BEFORE_S`], or
    /// half the time limit if that is shorter.
    pub signal_before_s: Option<u64>,
    /// Largest array submitted at once, and the most tasks kept in the queue; `None`: 1000,
    /// or less if the cluster's `MaxArraySize` is smaller.
    pub max_array_size: Option<u32>,
    /// Absolute directory on the cluster's shared filesystem for `runs/`, `cache/` and `slurm/`;
    /// default: next to the database.
    pub shared_dir: Option<PathBuf>,
    /// Interval between looks at the run directories (s); `squeue` is asked at most twice per
    /// `lost_after_s`.
    pub poll_s: f64,
    /// How long a task may be missing from `squeue` without an exit record before it counts as
    /// lost (s); covers the attribute caching of network filesystems.
    pub lost_after_s: f64,
}

impl Default for SlurmSpec {
    fn default() -> Self {
        SlurmSpec {
            partition: None,
            account: None,
            time_limit_s: None,
            max_running: None,
            sbatch_args: Vec::new(),
            signal_before_s: None,
            max_array_size: None,
            shared_dir: None,
            poll_s: 10.0,
            lost_after_s: 60.0,
        }
    }
}

/// Default warning time of `--signal=B:USR1@T` (s): the signal arrives only to within ±30 s,
/// and the engine needs a few seconds for its checkpoint.
pub const DEFAULT_SIGNAL_BEFORE_S: u64 = 300;

/// Largest `T` of `sbatch --signal=…@T` (a 16-bit field in SLURM).
pub const MAX_SIGNAL_BEFORE_S: u64 = 65_535;

/// sbatch options that sweep sets itself, with the key to use instead (refused in `sbatch_args`).
const SBATCH_OWN_OPTIONS: &[(&str, &str)] = &[
    ("--array", "each submission's array is sweep's"),
    ("-a", "each submission's array is sweep's"),
    ("--output", "sweep writes the task logs under slurm/"),
    ("-o", "sweep writes the task logs under slurm/"),
    ("--error", "sweep writes the task logs under slurm/"),
    ("-e", "sweep writes the task logs under slurm/"),
    ("--open-mode", "sweep appends to the task logs"),
    ("--chdir", "sweep runs each task in its submission directory"),
    ("-D", "sweep runs each task in its submission directory"),
    ("--parsable", "sweep reads the job id itself"),
    ("--quiet", "it hides the job id that sweep reads"),
    ("-Q", "it hides the job id that sweep reads"),
    ("--wait", "sweep follows the tasks itself"),
    ("-W", "sweep follows the tasks itself"),
    ("--test-only", "sweep submits for real"),
    ("--wrap", "sweep writes the batch script"),
    ("--partition", "use slurm.partition or --partition"),
    ("-p", "use slurm.partition or --partition"),
    ("--account", "use slurm.account or --account"),
    ("-A", "use slurm.account or --account"),
    ("--time", "use slurm.time_limit_s or --time-limit-s"),
    ("-t", "use slurm.time_limit_s or --time-limit-s"),
    ("--signal", "use slurm.signal_before_s"),
    ("--cpus-per-task", "it is run.threads_per_job"),
    ("-c", "it is run.threads_per_job"),
    ("--requeue", "sweep resubmits interrupted and lost tasks itself"),
    ("--no-requeue", "sweep resubmits interrupted and lost tasks itself"),
];

/// Checks a partition name (or a comma-separated list); `key` names the option in the message.
pub fn check_slurm_partition(key: &str, value: &str) -> Result<String, String> {
    let ok = !value.is_empty()
        && value.split(',').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c)));
    if ok { Ok(value.to_string()) } else { Err(format!("{key} = {value:?}: must be a SLURM partition name (letters, digits, '_', '-', '.'; several separated by ',')")) }
}

/// Checks an account name.
pub fn check_slurm_account(key: &str, value: &str) -> Result<String, String> {
    let ok = !value.is_empty() && value.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if ok { Ok(value.to_string()) } else { Err(format!("{key} = {value:?}: must be a SLURM account name (letters, digits, '_', '-', '.')")) }
}

/// Checks a time limit in seconds: SLURM counts whole minutes.
pub fn check_slurm_time_limit(key: &str, value: u64) -> Result<u64, String> {
    if value == 0 {
        Err(format!("{key} = 0: must be ≥ 60 s (SLURM's 0 would mean no limit; leave it out instead)"))
    } else if value % 60 != 0 {
        Err(format!("{key} = {value}: SLURM time limits are whole minutes; give a multiple of 60 s"))
    } else {
        Ok(value)
    }
}

/// Checks the concurrency cap `%K`.
pub fn check_slurm_max_running(key: &str, value: u32) -> Result<u32, String> {
    if value == 0 { Err(format!("{key} = 0: must be ≥ 1 array task at a time")) } else { Ok(value) }
}

/// Checks extra sbatch arguments: non-empty, and none of the options sweep sets itself.
pub fn check_sbatch_args(key: &str, args: &[String]) -> Result<Vec<String>, String> {
    for (i, a) in args.iter().enumerate() {
        if a.trim().is_empty() {
            return Err(format!("{key}[{i}] = {a:?}: an empty argument"));
        }
        let name = a.split('=').next().unwrap_or(a);
        // Short options may carry their value glued on (-p debug, -pdebug).
        let own = SBATCH_OWN_OPTIONS.iter().find(|(o, _)| {
            name == *o || (o.len() == 2 && !a.starts_with("--") && a.starts_with(o) && a.len() > 2)
        });
        if let Some((o, why)) = own {
            return Err(format!("{key}[{i}] = {a:?}: sweep sets {o} itself ({why})"));
        }
    }
    Ok(args.to_vec())
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSlurm {
    partition: Option<String>,
    account: Option<String>,
    time_limit_s: Option<u64>,
    max_running: Option<u32>,
    #[serde(default)]
    sbatch_args: Vec<String>,
    signal_before_s: Option<u64>,
    max_array_size: Option<u32>,
    shared_dir: Option<PathBuf>,
    poll_s: Option<f64>,
    lost_after_s: Option<f64>,
}

pub(super) fn validate_slurm(r: RawSlurm) -> Result<SlurmSpec, String> {
    let d = SlurmSpec::default();
    let partition = r.partition.map(|p| check_slurm_partition("slurm.partition", &p)).transpose()?;
    let account = r.account.map(|a| check_slurm_account("slurm.account", &a)).transpose()?;
    let time_limit_s = r.time_limit_s.map(|t| check_slurm_time_limit("slurm.time_limit_s", t)).transpose()?;
    let max_running = r.max_running.map(|k| check_slurm_max_running("slurm.max_running", k)).transpose()?;
    let sbatch_args = check_sbatch_args("slurm.sbatch_args", &r.sbatch_args)?;
    let signal_before_s = r.signal_before_s;
    if let Some(s) = signal_before_s {
        if s > MAX_SIGNAL_BEFORE_S {
            return Err(format!("slurm.signal_before_s = {s}: SLURM allows at most {MAX_SIGNAL_BEFORE_S} s"));
        }
        if let Some(t) = time_limit_s.filter(|t| s >= *t) {
            return Err(format!("slurm.signal_before_s = {s}: must be shorter than slurm.time_limit_s = {t}"));
        }
    }
    if r.max_array_size == Some(0) {
        return Err("slurm.max_array_size = 0: must be ≥ 1 task".into());
    }
    if let Some(dir) = &r.shared_dir {
        if !dir.is_absolute() {
            return Err(format!(
                "slurm.shared_dir = {:?}: must be an absolute path (every node of the cluster uses it)",
                dir.display().to_string()
            ));
        }
    }
    let poll_s = positive("slurm.poll_s", r.poll_s.unwrap_or(d.poll_s), "s")?;
    if poll_s > 3600.0 {
        return Err(format!("slurm.poll_s = {poll_s}: at most 3600 s (an hour between looks)"));
    }
    let lost_after_s = r.lost_after_s.unwrap_or(d.lost_after_s);
    if !(lost_after_s.is_finite() && (0.0..=86_400.0).contains(&lost_after_s)) {
        return Err(format!("slurm.lost_after_s = {lost_after_s}: must be a number of seconds in [0, 86400]"));
    }
    Ok(SlurmSpec {
        partition,
        account,
        time_limit_s,
        max_running,
        sbatch_args,
        signal_before_s,
        max_array_size: r.max_array_size,
        shared_dir: r.shared_dir,
        poll_s,
        lost_after_s,
    })
}
