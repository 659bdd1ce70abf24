//! `sweep report`: REPORT.md and CSV exports regenerated from a study's database alone, so the
//! report is never edited by hand.
//!
//! - [`paper`]: every quantitative result of physics.md §10 beside ours, with a verdict by a
//!   stated rule ([`paper::RULES`]); rows whose cells have not run say "not yet run".
//! - [`render`]: REPORT.md (comparison table, the exemplary case, power laws, Table 1, U fits,
//!   two-grain collisions, model choices read from the database, coverage, figures) and the CSV
//!   files. Pure functions of [`Input`]: no clock, no environment — the same database gives the
//!   same bytes.
//! - [`two_grain`]: the head-on COR and the sticking velocity of both adhesion presets from the
//!   engine's `impact collide`, bisected to [`two_grain::STICK_TOLERANCE_M_S`]; [`db`] stores
//!   them (tables of `migrations/20261214000000_two_grain.sql`) so that a later report needs the
//!   database only.
//! - [`stats`]: mean ± standard error, Student-t intervals, number formatting.
//! - [`causes`]: the measured causes of disagreement, printed for the rows that disagree.
//! - [`coverage`]: which cells have run, as a table of N_p against v.
//! - [`fast_mode`]: fast mode's error in the study itself, each check of a fast run against the
//!   same impact run without fast mode.

pub mod causes;
mod coverage;
pub mod fast_mode;
pub mod paper;
pub mod render;
pub mod stats;
pub mod two_grain;

use crate::spec::FitSpec;
use crate::store::{FitRow, JobRow, SpectrumFitRow, Store, StoreError, SweepInfo};
use crate::store::{CollisionRow, StickingRow, TargetRow};
use two_grain::{COR_SPEEDS_M_S, CollideError, Engine, PRESETS};

/// `--key value` or `--key=value` in an engine argument list.
pub(crate) fn arg_value(args: &[String], key: &str) -> Option<String> {
    let eq = format!("{key}=");
    args.iter()
        .enumerate()
        .find_map(|(i, a)| if a == key { args.get(i + 1).cloned() } else { a.strip_prefix(&eq).map(str::to_string) })
}

/// Surface energy γ of silica (J/m²) [P §2.2].
const GAMMA_J_M2: f64 = 25e-3;
/// Young's modulus (Pa) and Poisson ratio [P §2.2].
const YOUNG_PA: f64 = 54e9;
const POISSON: f64 = 0.17;

/// The adhesion force of a preset (N): `eq2` 8πγR_red, `dmt-reduced` 4πγR_red (physics.md §6).
pub fn adhesion_force_n(preset: &str) -> Option<f64> {
    let r_red = crate::identity::GRAIN_RADIUS_M / 2.0;
    match preset {
        "eq2" => Some(8.0 * std::f64::consts::PI * GAMMA_J_M2 * r_red),
        "dmt-reduced" => Some(4.0 * std::f64::consts::PI * GAMMA_J_M2 * r_red),
        _ => None,
    }
}

/// Equilibrium overlap δ_eq = (f_adh/k_H)^{2/3} (m), k_H = (4/3)M√R_red (physics.md §1).
pub fn equilibrium_overlap_m(f_adh_n: f64) -> f64 {
    let r_red = crate::identity::GRAIN_RADIUS_M / 2.0;
    let m = YOUNG_PA / (2.0 * (1.0 - POISSON * POISSON));
    let k_h = 4.0 / 3.0 * m * r_red.sqrt();
    (f_adh_n / k_h).powf(2.0 / 3.0)
}

/// Well depth E_well = (3/5) f_adh δ_eq (J), the physical break energy (physics.md §6).
pub fn well_depth_j(preset: &str) -> Option<f64> {
    adhesion_force_n(preset).map(|f| 0.6 * f * equilibrium_overlap_m(f))
}

/// The two-grain results of a report.
#[derive(Debug, Clone, PartialEq)]
pub enum TwoGrain {
    /// Measured (now or by an earlier report), as stored.
    Measured {
        /// Engine that ran them.
        engine_version: String,
        /// Its compat version.
        compat_version: i64,
        /// Time step (s).
        dt_s: f64,
        /// Every stored collision of that engine at that step.
        collisions: Vec<CollisionRow>,
        /// The sticking velocities.
        sticking: Vec<StickingRow>,
        /// Remark (e.g. another engine than the study's), or empty.
        note: String,
    },
    /// Not available, and why.
    Missing(String),
}

/// Where the two-grain results come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TwoGrainMode {
    /// Stored ones if present for the study's engine, else run the engine (if there is one).
    Auto,
    /// Stored ones only; never run the engine.
    Stored,
    /// Run the engine again and replace the stored ones.
    Recompute,
}

/// A failure while getting the two-grain results.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// The database.
    #[error(transparent)]
    Store(#[from] StoreError),
    /// The engine.
    #[error("two-grain collision: {0}")]
    Collide(#[from] CollideError),
}

fn complete(c: &[CollisionRow], s: &[StickingRow]) -> bool {
    PRESETS.iter().all(|p| {
        s.iter().any(|x| x.adhesion == *p)
            && COR_SPEEDS_M_S.iter().all(|v| c.iter().any(|x| x.adhesion == *p && x.v_m_s == *v))
    })
}

async fn stored(
    store: &Store,
    version: &str,
    compat: i64,
    dt_s: f64,
    note: String,
) -> Result<Option<TwoGrain>, StoreError> {
    let (collisions, sticking) = store.two_grain(version, compat, dt_s).await?;
    Ok(complete(&collisions, &sticking).then(|| TwoGrain::Measured {
        engine_version: version.into(),
        compat_version: compat,
        dt_s,
        collisions,
        sticking,
        note,
    }))
}

/// The two-grain results for a sweep's report: stored ones for the study's engine, else (per
/// `mode`) measured now with `engine` and stored, else stored ones of another engine, else
/// missing with the reason. `no_engine` says why `engine` is `None`.
pub async fn two_grain_results(
    store: &Store,
    sweep: &SweepInfo,
    dt_s: f64,
    mode: TwoGrainMode,
    engine: Option<&Engine>,
    no_engine: &str,
) -> Result<TwoGrain, ReportError> {
    let other = |v: &str, c: i64| {
        if v == sweep.engine_version && c == sweep.compat_version {
            String::new()
        } else {
            format!(
                "the study's runs used engine {} (compat {}), not this one",
                sweep.engine_version, sweep.compat_version
            )
        }
    };
    if mode != TwoGrainMode::Recompute {
        if let Some(t) = stored(store, &sweep.engine_version, sweep.compat_version, dt_s, String::new()).await? {
            return Ok(t);
        }
    }
    if let (Some(e), true) = (engine, mode != TwoGrainMode::Stored) {
        if mode == TwoGrainMode::Auto {
            if let Some(t) =
                stored(store, &e.engine_version, e.compat_version, dt_s, other(&e.engine_version, e.compat_version))
                    .await?
            {
                return Ok(t);
            }
        }
        let (collisions, sticking) = two_grain::measure(e, dt_s).await?;
        store.store_two_grain(&collisions, &sticking).await?;
        if let Some(t) =
            stored(store, &e.engine_version, e.compat_version, dt_s, other(&e.engine_version, e.compat_version)).await?
        {
            return Ok(t);
        }
    }
    for (v, c) in store.two_grain_engines(dt_s).await? {
        if let Some(t) = stored(store, &v, c, dt_s, other(&v, c)).await? {
            return Ok(t);
        }
    }
    Ok(TwoGrain::Missing(match mode {
        TwoGrainMode::Stored => {
            format!("none stored in the database for Δt = {dt_s:e} s (`--two-grain stored` runs no engine)")
        }
        _ => format!("none stored in the database for Δt = {dt_s:e} s, and {no_engine}"),
    }))
}

/// Everything a report is made from.
#[derive(Debug)]
pub struct Input<'a> {
    /// The database as named on the command line.
    pub db_display: String,
    /// The output directory as named on the command line.
    pub out_display: String,
    /// The sweep.
    pub sweep: SweepInfo,
    /// SHA-256 of its study file.
    pub spec_sha256: Option<String>,
    /// Newest ingestion of its results (ms since the epoch).
    pub last_ingested_ms: Option<i64>,
    /// The work left, forecast from the finished jobs' cost ([`crate::forecast`]).
    pub work_left: Option<crate::forecast::Forecast>,
    /// Git commit of the work tree holding the database, if any.
    pub commit: Option<String>,
    /// Version of `sweep`.
    pub sweep_version: String,
    /// Every job of the sweep, in grid order.
    pub rows: &'a [JobRow],
    /// The sweep's targets.
    pub targets: Vec<TargetRow>,
    /// The fits.
    pub fits: &'a [FitRow],
    /// The spectrum fits.
    pub spectra: &'a [SpectrumFitRow],
    /// Fit settings of the study.
    pub fit_spec: FitSpec,
    /// Two-grain collisions.
    pub two_grain: TwoGrain,
    /// Figure files, relative to the output directory.
    pub figures: Vec<String>,
}

/// The generated files (besides results.csv and the figures).
#[derive(Debug, Clone, PartialEq)]
pub struct Files {
    /// REPORT.md.
    pub report_md: String,
    /// comparison.csv: the §10 table.
    pub comparison_csv: String,
    /// fits.csv.
    pub fits_csv: String,
    /// spectrum_fits.csv.
    pub spectra_csv: String,
    /// two_grain.csv.
    pub two_grain_csv: String,
}

/// Builds the report's files.
pub fn build(input: &Input) -> Files {
    let data = paper::Data::new(input.rows, input.fits, input.spectra, input.fit_spec.np_split);
    let rows = paper::comparisons(&data);
    Files {
        report_md: render::report_md(input, &rows),
        comparison_csv: render::comparison_csv(&rows),
        fits_csv: render::fits_csv(input),
        spectra_csv: render::spectra_csv(input),
        two_grain_csv: render::two_grain_csv(input),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn adhesion_constants_match_physics_md() {
        // physics.md §1/§6: 2.3876e-7 N, δ_eq 4.779e-10 m, E_well 6.85e-17 J; DMT 1.194e-7 N, 3.01 Å.
        let f = adhesion_force_n("eq2").unwrap();
        assert!((f - 2.3876e-7).abs() < 1e-10);
        assert!((equilibrium_overlap_m(f) - 4.779e-10).abs() < 2e-13);
        assert!((well_depth_j("eq2").unwrap() - 6.85e-17).abs() < 1e-19);
        let g = adhesion_force_n("dmt-reduced").unwrap();
        assert!((equilibrium_overlap_m(g) - 3.01e-10).abs() < 1e-12);
    }
}
