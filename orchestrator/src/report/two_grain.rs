//! Two-grain head-on collisions for the report (physics.md §6, §7): coefficients of restitution
//! at the speeds of the §7 table and the sticking velocity by bisection, for both adhesion
//! presets, run with the engine's `impact collide --v V --adhesion P --dt DT --json`
//! (interfaces.md) and stored in the database (`two_grain_collisions`, `two_grain_sticking`).

use crate::store::{CollisionRow, StickingRow};
use serde_json::Value;
use std::path::PathBuf;
use std::time::Duration;

/// The adhesion presets of `impact collide --adhesion` (physics.md §6): Eq. 2 as printed,
/// f_adh = 8πγR_red, and the DMT pull-off 4πγR_red that reproduces the paper's δ_equ = 3.0 Å.
pub const PRESETS: [&str; 2] = ["eq2", "dmt-reduced"];

/// Approach speeds of the COR table (m/s): the columns of physics.md §7.
pub const COR_SPEEDS_M_S: [f64; 9] = [0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0];

/// The bisection stops when the bracket [stuck, bounces] is at most this wide (m/s).
pub const STICK_TOLERANCE_M_S: f64 = 1e-4;

/// Initial bracket of the bisection (m/s); widened if it does not bracket.
const BRACKET_M_S: (f64, f64) = (0.05, 2.0);

/// Experimental sticking velocity of ~1 µm SiO₂ spheres, Poppe et al. 2000, as quoted in
/// physics.md §7 (from memory there; ≈ 1.2 m/s).
pub const EXPERIMENT_V_STICK_M_S: f64 = 1.2;

/// Model predictions of physics.md §7 (head-on, Δt = 1–2 ps, no clamp, A = 0.5 ns): COR at
/// [`COR_SPEEDS_M_S`] and the sticking velocity, per preset.
pub fn predictions(adhesion: &str) -> Option<([f64; 9], f64)> {
    match adhesion {
        "eq2" => Some(([0.331, 0.549, 0.587, 0.569, 0.536, 0.495, 0.434, 0.384, 0.333], 0.413)),
        "dmt-reduced" => Some(([0.577, 0.622, 0.616, 0.580, 0.541, 0.498, 0.435, 0.385, 0.334], 0.212)),
        _ => None,
    }
}

/// physics.md §7 regression tolerance of the COR predictions (absolute).
pub const COR_TOLERANCE: f64 = 0.005;
/// Allowance for the first-order time-step error of the COR at the study's Δt (README: at 50 ps
/// within 0.005 of the converged value), added to [`COR_TOLERANCE`].
pub const COR_DT_ALLOWANCE: f64 = 0.005;
/// physics.md §7 regression tolerance of the sticking velocity (relative).
pub const STICK_TOLERANCE_REL: f64 = 0.02;

/// The engine that runs the collisions.
#[derive(Debug, Clone)]
pub struct Engine {
    /// Binary.
    pub bin: PathBuf,
    /// `engine_version` of `impact version --json`.
    pub engine_version: String,
    /// `compat_version` of `impact version --json`.
    pub compat_version: i64,
}

/// A collision that could not be run or read.
#[derive(Debug, thiserror::Error)]
#[error("{argv}: {why}")]
pub struct CollideError {
    /// The command line.
    pub argv: String,
    /// What went wrong.
    pub why: String,
}

/// Shortest round-trip text of a number (as on the engine command lines).
fn num(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-3..1e7).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}

/// One `impact collide`; the stored row and the engine's JSON answer.
pub async fn collide(
    engine: &Engine,
    adhesion: &str,
    v_m_s: f64,
    dt_s: f64,
) -> Result<(CollisionRow, String), CollideError> {
    let args = [
        "collide".to_string(),
        "--v".into(),
        num(v_m_s),
        "--adhesion".into(),
        adhesion.into(),
        "--dt".into(),
        num(dt_s),
        "--json".into(),
    ];
    let argv = format!("{} {}", engine.bin.display(), args.join(" "));
    let fail = |why: String| CollideError { argv: argv.clone(), why };
    let out = tokio::time::timeout(
        Duration::from_secs(120),
        tokio::process::Command::new(&engine.bin).args(&args).kill_on_drop(true).output(),
    )
    .await
    .map_err(|_| fail("no answer within 120 s".into()))?
    .map_err(|e| fail(e.to_string()))?;
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(fail(format!("{}: {}", out.status, err.lines().last().unwrap_or("").trim())));
    }
    let text = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let v: Value = serde_json::from_str(&text).map_err(|e| fail(format!("not JSON ({e})")))?;
    let f = |k: &str| v.get(k).and_then(Value::as_f64).filter(|x| x.is_finite());
    let stuck = v.get("stuck").and_then(Value::as_bool).ok_or_else(|| fail("no boolean `stuck`".into()))?;
    let cor = f("cor").ok_or_else(|| fail("no number `cor`".into()))?;
    let row = CollisionRow {
        engine_version: engine.engine_version.clone(),
        compat_version: engine.compat_version,
        adhesion: adhesion.into(),
        dt_s,
        v_m_s,
        v_out_m_s: f("v_out_m_s").unwrap_or(cor * v_m_s),
        cor,
        stuck,
        contact_time_s: f("contact_time_s"),
    };
    Ok((row, text))
}

/// The COR table and the sticking velocity of every preset at `dt_s`.
pub async fn measure(
    engine: &Engine,
    dt_s: f64,
) -> Result<(Vec<(CollisionRow, String)>, Vec<StickingRow>), CollideError> {
    let mut all = Vec::new();
    let mut sticking = Vec::new();
    for adhesion in PRESETS {
        for v in COR_SPEEDS_M_S {
            all.push(collide(engine, adhesion, v, dt_s).await?);
        }
        sticking.push(bisect(engine, adhesion, dt_s, &mut all).await?);
    }
    Ok((all, sticking))
}

/// Bisects the sticking velocity: a speed that sticks and one that bounces, halving the bracket
/// until it is at most [`STICK_TOLERANCE_M_S`] wide. Every collision is appended to `log`.
async fn bisect(
    engine: &Engine,
    adhesion: &str,
    dt_s: f64,
    log: &mut Vec<(CollisionRow, String)>,
) -> Result<StickingRow, CollideError> {
    let mut runs = 0i64;
    let run = async |v: f64, log: &mut Vec<(CollisionRow, String)>| -> Result<bool, CollideError> {
        let (row, text) = collide(engine, adhesion, v, dt_s).await?;
        let stuck = row.stuck;
        log.push((row, text));
        Ok(stuck)
    };
    let (mut lo, mut hi) = BRACKET_M_S;
    let mut tries = 0;
    while !run(lo, log).await? {
        runs += 1;
        tries += 1;
        lo /= 4.0;
        if tries > 6 {
            return Err(CollideError {
                argv: engine.bin.display().to_string(),
                why: format!("{adhesion}: bounces even at {lo:e} m/s; no sticking velocity"),
            });
        }
    }
    runs += 1;
    tries = 0;
    while run(hi, log).await? {
        runs += 1;
        tries += 1;
        lo = lo.max(hi);
        hi *= 4.0;
        if tries > 4 {
            return Err(CollideError {
                argv: engine.bin.display().to_string(),
                why: format!("{adhesion}: sticks even at {hi} m/s; no sticking velocity"),
            });
        }
    }
    runs += 1;
    while hi - lo > STICK_TOLERANCE_M_S {
        let mid = 0.5 * (lo + hi);
        runs += 1;
        if run(mid, log).await? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(StickingRow {
        engine_version: engine.engine_version.clone(),
        compat_version: engine.compat_version,
        adhesion: adhesion.into(),
        dt_s,
        v_stick_m_s: 0.5 * (lo + hi),
        stuck_m_s: lo,
        bounces_m_s: hi,
        tolerance_m_s: STICK_TOLERANCE_M_S,
        collisions: runs,
    })
}
