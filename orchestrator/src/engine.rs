//! The `impact` engine as the orchestrator sees it: its versions and its command lines.

use orchestrator::InputError;
use orchestrator::identity::{JobParams, TargetParams};
use orchestrator::spec::RunSpec;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A usable engine binary.
#[derive(Debug, Clone)]
pub struct Engine {
    /// Path of the binary.
    pub bin: PathBuf,
    /// `engine_version` of `impact version --json`.
    pub engine_version: String,
    /// `compat_version`: part of every identity.
    pub compat_version: u32,
}

/// Asks `bin version --json`; bad input if it does not answer with the two versions.
pub async fn probe(bin: &Path) -> Result<Engine, InputError> {
    let fail = |why: String| InputError::Engine(format!("{} version --json: {why}", bin.display()));
    let out = tokio::time::timeout(
        Duration::from_secs(60),
        tokio::process::Command::new(bin).args(["version", "--json"]).kill_on_drop(true).output(),
    )
    .await
    .map_err(|_| fail("no answer within 60 s".into()))?
    .map_err(|e| fail(e.to_string()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(fail(format!("{} {}", out.status, err.lines().last().unwrap_or(""))));
    }
    let v: serde_json::Value =
        serde_json::from_slice(&out.stdout).map_err(|e| fail(format!("not JSON ({e})")))?;
    let compat = v
        .get("compat_version")
        .and_then(serde_json::Value::as_u64)
        .and_then(|c| u32::try_from(c).ok())
        .ok_or_else(|| fail("no integer compat_version".into()))?;
    let version = v.get("engine_version").and_then(serde_json::Value::as_str).unwrap_or("unknown").to_string();
    Ok(Engine { bin: bin.to_path_buf(), engine_version: version, compat_version: compat })
}

/// A number on a command line: plain for ordinary magnitudes, exponent form for SI lengths and
/// times (both print the shortest text that parses back to the same f64).
pub fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-3..1e7).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}

impl Engine {
    /// `impact target …` writing `out`.
    pub fn target_argv(&self, t: &TargetParams, out: &Path) -> Vec<String> {
        let mut argv = vec![
            self.bin.display().to_string(),
            "target".into(),
            "--side".into(),
            num(t.side_m),
            "--height".into(),
            num(t.height_m),
            "--filling".into(),
            num(t.filling),
            "--seed".into(),
            t.seed.to_string(),
            "--out".into(),
            out.display().to_string(),
            "--json".into(),
        ];
        argv.extend(t.extra_args.iter().cloned());
        argv
    }

    /// `impact run …` for one job in `dir`.
    pub fn run_argv(
        &self,
        job: &JobParams,
        run: &RunSpec,
        threads: u32,
        target: &Path,
        dir: &Path,
        resume: bool,
    ) -> Vec<String> {
        let mut argv = vec![
            self.bin.display().to_string(),
            "run".into(),
            "--target".into(),
            target.display().to_string(),
            "--np".into(),
            job.np.to_string(),
            "--v".into(),
            num(job.v_m_s),
            "--shift-x".into(),
            num(job.shift_x_m),
            "--shift-y".into(),
            num(job.shift_y_m),
            "--seed".into(),
            job.seed.to_string(),
            "--steps".into(),
            job.steps.to_string(),
            "--dt".into(),
            num(job.dt_s),
            "--out".into(),
            dir.display().to_string(),
            "--checkpoint-every".into(),
            run.checkpoint_every.to_string(),
        ];
        if let Some(flag) = &run.threads_flag {
            argv.push(flag.clone());
            argv.push(threads.to_string());
        }
        if resume {
            argv.push("--resume".into());
        }
        argv.extend(job.extra_args.iter().cloned());
        argv
    }
}
