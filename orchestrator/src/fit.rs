//! Power-law fits of the crater and ejecta observables (physics.md §10, Eqs. 7, 8, 10, 11) and the
//! ejecta energy spectrum (Eq. 13).
//!
//! - Single power law y = c·x^k: ordinary least squares of ln y on ln x, x ∈ {E_tot, v, N_p}, one
//!   point per (N_p, v) cell: the mean of ln y over its impacts. The laws bend (the residuals
//!   about a line are systematic, not run-to-run noise), so a fit over runs would tilt towards
//!   the few cells that have extra impacts for the error estimate and the spectra (3–5 against 1
//!   in the paper study); one point per cell describes the grid, whichever cells got more runs.
//! - Joint form y = c·v^a·N_p^b: least squares of ln y on (ln v, ln N_p); stored as two rows
//!   (against v and against np) that share c.
//! - Regimes: all runs, N_p < split and N_p ≥ split (the paper's 100), and per series (fixed N_p
//!   against v, fixed v against N_p) — the paper's α grows from 1 to 4/3 with N_p. The laws
//!   against E_tot and the joint forms are fitted a second time over the faster impacts only,
//!   v ≥ the study's speed floor (regimes `v>=25 np<100`, `joint v>=25`, …; [`FitSpec`]): the
//!   laws bend at low v, so an exponent depends on the range it is fitted over ([`local`]: the
//!   slopes between adjacent speeds).
//! - 95 % intervals: percentile bootstrap that resamples (N_p, v) cells with replacement and,
//!   within each drawn cell, its impacts (shifted impact points) with replacement, then fits the
//!   replicate's cell means; so both the cell-to-cell scatter about the law and the run-to-run
//!   scatter enter. Seeded per fit (hash of
//!   the study seed and the fit's name), so output is deterministic and independent of order.
//! - Runs whose quantity is not positive cannot enter a log-log fit; they are counted as excluded.
//! - Craters below the resolution of the measurement (see [`crater_resolved`]) have no V, d, r or
//!   d/r to fit: the paper's laws hold "except small craters" [P §3.3]. They are counted as
//!   excluded from the crater fits; their yield is a count like any other and stays in.
//! - Spectrum: maximum likelihood for p(E) = 2U·E/(E+U)³, i.e. N/U = 3·Σ 1/(E_k+U)
//!   (physics.md §9), solved by bisection in ln U; impacts of a cell pooled.

mod local;
pub use local::{LOCAL_QUANTITIES, Window, local_exponents};

use crate::spec::FitSpec;
use crate::store::{FitRow, JobRow, SpectrumFitRow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sha2::{Digest, Sha256};

/// The quantities that are fitted, with their column in the results.
pub const QUANTITIES: [&str; 5] = ["volume", "depth", "radius", "aspect_ratio", "yield"];

/// The quantities that describe the crater, measured only where it is resolved.
pub const CRATER_QUANTITIES: [&str; 4] = ["volume", "depth", "radius", "aspect_ratio"];

/// Whether an impact left a crater that the measurement of physics.md §9 resolves: its top
/// opening was found (r > 0) and its floor lies at or below the height at which r is measured,
/// z_s − 2R, i.e. below the surface roughness [physics.md §9, "Radius r"]. A shallower dent is
/// part of the rough surface: z_s is a mean over columns, so its depth and volume are the
/// roughness and the re-deposited grains, not a crater (N_p = 1 at 5 m/s: V = 2 Ω, d = 0.4 R,
/// no opening). The paper's crater laws likewise hold "except small craters" [P §3.3].
pub fn crater_resolved(depth_m: f64, radius_m: f64) -> bool {
    radius_m > 0.0 && depth_m >= 2.0 * crate::identity::GRAIN_RADIUS_M
}

/// One finished run, as the fits see it.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Projectile size.
    pub np: u32,
    /// Impact speed (m/s).
    pub v_m_s: f64,
    /// Impact energy (J).
    pub energy_j: f64,
    /// Crater volume (m³).
    pub volume_m3: f64,
    /// Crater depth (m).
    pub depth_m: f64,
    /// Crater radius (m).
    pub radius_m: f64,
    /// d / r.
    pub aspect_ratio: f64,
    /// Ejection yield.
    pub ejecta_yield: f64,
    /// Energy-spectrum cell.
    pub spectrum: bool,
    /// Ejecta energies (J).
    pub energies_j: Vec<f64>,
    /// Mean depth of origin of the ejecta (m), if reported.
    pub mean_origin_depth_m: Option<f64>,
    /// The crater reaches the volume slab's lower face ([`crate::frame`]).
    pub box_limited: bool,
}

impl Run {
    /// Whether the run's crater is resolved ([`crater_resolved`]) and not box-limited
    /// ([`crate::frame`]).
    pub fn crater_resolved(&self) -> bool {
        !self.box_limited && crater_resolved(self.depth_m, self.radius_m)
    }

    /// The value of a quantity (see [`QUANTITIES`]); NaN for a crater quantity of a crater that
    /// is not resolved, so that fits and plots leave it out.
    pub fn quantity(&self, q: &str) -> f64 {
        if CRATER_QUANTITIES.contains(&q) && !self.crater_resolved() {
            return f64::NAN;
        }
        match q {
            "volume" => self.volume_m3,
            "depth" => self.depth_m,
            "radius" => self.radius_m,
            "aspect_ratio" => self.aspect_ratio,
            "yield" => self.ejecta_yield,
            _ => f64::NAN,
        }
    }
}

/// The finished impacts of the grid among a sweep's rows (snapshot runs, the state of an impact
/// at an earlier time, are not impacts of their cell; monomer runs are another projectile).
pub fn runs_from_rows(rows: &[JobRow]) -> Vec<Run> {
    rows.iter()
        .filter(|r| r.state == "done" && r.is_grid_impact())
        .filter_map(|r| {
            let result: serde_json::Value = r.result_json.as_deref().and_then(|t| serde_json::from_str(t).ok())?;
            let depth = r.depth_m?;
            let radius = r.radius_m?;
            Some(Run {
                np: r.np as u32,
                v_m_s: r.v_m_s,
                energy_j: r.impact_energy_j?,
                volume_m3: r.volume_m3?,
                depth_m: depth,
                radius_m: radius,
                aspect_ratio: r.aspect_ratio.unwrap_or(if radius > 0.0 { depth / radius } else { f64::NAN }),
                ejecta_yield: r.ejecta_yield?,
                spectrum: r.spectrum,
                energies_j: crate::frame::ejecta_energies(&result),
                mean_origin_depth_m: r.mean_origin_depth_m,
                box_limited: r.box_limited,
            })
        })
        .collect()
}

/// Least squares y = a + b·x; `None` if x has no spread. Returns (a, b, r²).
pub fn ols1(x: &[f64], y: &[f64]) -> Option<(f64, f64, f64)> {
    let n = x.len() as f64;
    if x.len() < 2 {
        return None;
    }
    let mx = x.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for (&xi, &yi) in x.iter().zip(y) {
        sxx += (xi - mx) * (xi - mx);
        sxy += (xi - mx) * (yi - my);
        syy += (yi - my) * (yi - my);
    }
    if sxx <= 1e-12 * n {
        return None;
    }
    let b = sxy / sxx;
    let r2 = if syy > 0.0 { (sxy * sxy) / (sxx * syy) } else { 1.0 };
    Some((my - b * mx, b, r2))
}

/// Least squares y = a + b1·x1 + b2·x2; `None` if the design is singular. Returns (a, b1, b2, r²).
pub fn ols2(x1: &[f64], x2: &[f64], y: &[f64]) -> Option<(f64, f64, f64, f64)> {
    let n = x1.len() as f64;
    if x1.len() < 3 {
        return None;
    }
    let m1 = x1.iter().sum::<f64>() / n;
    let m2 = x2.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let (mut s11, mut s12, mut s22, mut s1y, mut s2y, mut syy) = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for i in 0..x1.len() {
        let (a, b, c) = (x1[i] - m1, x2[i] - m2, y[i] - my);
        s11 += a * a;
        s12 += a * b;
        s22 += b * b;
        s1y += a * c;
        s2y += b * c;
        syy += c * c;
    }
    let det = s11 * s22 - s12 * s12;
    // Relative test: collinear regressors (e.g. one v only) make det vanish against s11·s22.
    if det.is_nan() || det <= 1e-9 * s11 * s22 || s11 <= 0.0 || s22 <= 0.0 {
        return None;
    }
    let b1 = (s22 * s1y - s12 * s2y) / det;
    let b2 = (s11 * s2y - s12 * s1y) / det;
    let ss_res = syy - b1 * s1y - b2 * s2y;
    let r2 = if syy > 0.0 { 1.0 - ss_res / syy } else { 1.0 };
    Some((my - b1 * m1 - b2 * m2, b1, b2, r2))
}

/// Linear-interpolated quantile of sorted data.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let pos = q * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    sorted[lo] + (sorted[hi] - sorted[lo]) * (pos - lo as f64)
}

/// Percentile interval from bootstrap replicates; `None` if fewer than half of the requested
/// replicates could be fitted (too few distinct cells to resample).
fn percentile_ci(mut reps: Vec<f64>, requested: u32) -> Option<(f64, f64)> {
    if reps.len() * 2 < requested as usize || reps.len() < 20 {
        return None;
    }
    reps.sort_by(|a, b| a.total_cmp(b));
    Some((quantile(&reps, 0.025), quantile(&reps, 0.975)))
}

/// The interval an exponent is reported with: the cell bootstrap's percentile interval, widened to
/// the least-squares Student-t interval b ± t_{0.975, n−p}·se where that is wider, and none with
/// fewer than two residual degrees of freedom.
///
/// Why both: the bootstrap resamples the cells, so it carries their real scatter (heteroscedastic,
/// not log-normal), but with few cells it is far too narrow — the resamples that leave the design
/// singular are dropped, and those kept repeat the same few points (four cells and three
/// parameters gave β of Eq. 8 as 0.86 [0.83, 0.89] in the paper grid on 2026-12-24: an interval
/// from one residual degree of freedom). The t interval counts the degrees of freedom; the bootstrap
/// guards the case where the residuals are not what least squares assumes. With one degree of
/// freedom any interval is too wide to test an exponent, so there is none.
fn reported_ci(bootstrap: Option<(f64, f64)>, estimate: f64, se: f64, residual_dof: usize) -> Option<(f64, f64)> {
    if residual_dof < 2 || !se.is_finite() {
        return None;
    }
    let h = crate::report::stats::t975(residual_dof) * se;
    bootstrap.map(|(lo, hi)| (lo.min(estimate - h), hi.max(estimate + h)))
}

/// Standard error of the slope of y = a + b·x by least squares [any regression text]:
/// √(SSR/(n−2) / Σ(x−x̄)²).
fn ols1_se(x: &[f64], y: &[f64], a: f64, b: f64) -> f64 {
    let n = x.len() as f64;
    let mx = x.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|xi| (xi - mx) * (xi - mx)).sum();
    let ssr: f64 = x.iter().zip(y).map(|(xi, yi)| (yi - a - b * xi).powi(2)).sum();
    (ssr / (n - 2.0) / sxx).sqrt()
}

/// Standard errors of b1, b2 of y = a + b1·x1 + b2·x2 by least squares: σ² = SSR/(n−3) times the
/// diagonal of the inverse of the centred normal matrix, (s22, s11)/(s11·s22 − s12²).
fn ols2_se(x1: &[f64], x2: &[f64], y: &[f64], fit: (f64, f64, f64)) -> (f64, f64) {
    let (a, b1, b2) = fit;
    let n = x1.len() as f64;
    let (m1, m2) = (x1.iter().sum::<f64>() / n, x2.iter().sum::<f64>() / n);
    let (mut s11, mut s12, mut s22, mut ssr) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..x1.len() {
        let (d1, d2) = (x1[i] - m1, x2[i] - m2);
        s11 += d1 * d1;
        s12 += d1 * d2;
        s22 += d2 * d2;
        ssr += (y[i] - a - b1 * x1[i] - b2 * x2[i]).powi(2);
    }
    let sigma2 = ssr / (n - 3.0);
    let det = s11 * s22 - s12 * s12;
    ((sigma2 * s22 / det).sqrt(), (sigma2 * s11 / det).sqrt())
}

/// Observations grouped by cell, in log space: (ln x1, ln x2, ln y).
type Cells = Vec<Vec<(f64, f64, f64)>>;

/// Deterministic seed of one fit.
fn fit_seed(base: u64, name: &str) -> u64 {
    let mut h = Sha256::new();
    h.update(base.to_le_bytes());
    h.update(name.as_bytes());
    let d = h.finalize();
    u64::from_le_bytes(d[..8].try_into().expect("8 bytes"))
}

/// Each cell's point: the mean of its impacts' (ln x1, ln x2, ln y) (x1, x2 are the cell's own).
fn cell_means(cells: &Cells) -> Vec<(f64, f64, f64)> {
    cells.iter().map(|c| mean_point(c.iter().copied(), c.len())).collect()
}

fn mean_point(points: impl Iterator<Item = (f64, f64, f64)>, n: usize) -> (f64, f64, f64) {
    let (a, b, c) = points.fold((0.0, 0.0, 0.0), |s, p| (s.0 + p.0, s.1 + p.1, s.2 + p.2));
    let n = n as f64;
    (a / n, b / n, c / n)
}

/// One bootstrap replicate, one point per drawn cell: cells with replacement, then impacts within
/// each drawn cell, averaged ([`cell_means`]).
fn resample(cells: &Cells, rng: &mut ChaCha8Rng, out: &mut Vec<(f64, f64, f64)>) {
    out.clear();
    for _ in 0..cells.len() {
        let c = &cells[rng.random_range(0..cells.len())];
        out.push(mean_point((0..c.len()).map(|_| c[rng.random_range(0..c.len())]), c.len()));
    }
}

/// Result of a single power-law fit.
#[derive(Debug, Clone, PartialEq)]
pub struct SingleFit {
    /// Exponent k.
    pub exponent: f64,
    /// 95 % interval of k.
    pub ci95: Option<(f64, f64)>,
    /// Prefactor c.
    pub prefactor: f64,
    /// r² in log space.
    pub r2: f64,
    /// Observations used.
    pub points: usize,
    /// Cells used.
    pub cells: usize,
}

/// Result of a joint fit y = c·x1^a·x2^b.
#[derive(Debug, Clone, PartialEq)]
pub struct JointFit {
    /// Exponent a of x1.
    pub exponent1: f64,
    /// Exponent b of x2.
    pub exponent2: f64,
    /// 95 % interval of a.
    pub ci95_1: Option<(f64, f64)>,
    /// 95 % interval of b.
    pub ci95_2: Option<(f64, f64)>,
    /// Prefactor c.
    pub prefactor: f64,
    /// r² in log space.
    pub r2: f64,
    /// Observations used.
    pub points: usize,
    /// Cells used.
    pub cells: usize,
}

fn distinct(values: impl Iterator<Item = f64>) -> usize {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1e-300));
    v.len()
}

/// Fits y = c·x^k to observations grouped by cell, `(x, y)` with x, y > 0. Needs three distinct
/// x values.
pub fn fit_single(cells: &[Vec<(f64, f64)>], bootstrap: u32, seed: u64) -> Option<SingleFit> {
    let logged: Cells = cells
        .iter()
        .map(|c| c.iter().map(|&(x, y)| (x.ln(), 0.0, y.ln())).collect::<Vec<_>>())
        .filter(|c: &Vec<_>| !c.is_empty())
        .collect();
    let points = logged.iter().map(Vec::len).sum();
    let means = cell_means(&logged);
    if distinct(means.iter().map(|p| p.0)) < 3 {
        return None;
    }
    let xs: Vec<f64> = means.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = means.iter().map(|p| p.2).collect();
    let (a, b, r2) = ols1(&xs, &ys)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut reps = Vec::with_capacity(bootstrap as usize);
    let mut sample = Vec::new();
    let (mut bx, mut by) = (Vec::new(), Vec::new());
    for _ in 0..bootstrap {
        resample(&logged, &mut rng, &mut sample);
        bx.clear();
        by.clear();
        bx.extend(sample.iter().map(|p| p.0));
        by.extend(sample.iter().map(|p| p.2));
        if let Some((_, bb, _)) = ols1(&bx, &by) {
            reps.push(bb);
        }
    }
    let se = ols1_se(&xs, &ys, a, b);
    Some(SingleFit {
        exponent: b,
        ci95: reported_ci(percentile_ci(reps, bootstrap), b, se, means.len().saturating_sub(2)),
        prefactor: a.exp(),
        r2,
        points,
        cells: logged.len(),
    })
}

/// Fits y = c·x1^a·x2^b to observations grouped by cell, `(x1, x2, y)` all > 0. Needs two
/// distinct values of each variable and four cells.
pub fn fit_joint(cells: &[Vec<(f64, f64, f64)>], bootstrap: u32, seed: u64) -> Option<JointFit> {
    let logged: Cells = cells
        .iter()
        .map(|c| c.iter().map(|&(x1, x2, y)| (x1.ln(), x2.ln(), y.ln())).collect::<Vec<_>>())
        .filter(|c: &Vec<_>| !c.is_empty())
        .collect();
    if logged.len() < 4 {
        return None;
    }
    let points = logged.iter().map(Vec::len).sum();
    let means = cell_means(&logged);
    if distinct(means.iter().map(|p| p.0)) < 2 || distinct(means.iter().map(|p| p.1)) < 2 {
        return None;
    }
    let split = |s: &[(f64, f64, f64)]| -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        (s.iter().map(|p| p.0).collect(), s.iter().map(|p| p.1).collect(), s.iter().map(|p| p.2).collect())
    };
    let (x1, x2, y) = split(&means);
    let (a, b1, b2, r2) = ols2(&x1, &x2, &y)?;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut r1, mut r2s) = (Vec::new(), Vec::new());
    let mut sample = Vec::new();
    for _ in 0..bootstrap {
        resample(&logged, &mut rng, &mut sample);
        let (x1, x2, y) = split(&sample);
        if let Some((_, c1, c2, _)) = ols2(&x1, &x2, &y) {
            r1.push(c1);
            r2s.push(c2);
        }
    }
    let (se1, se2) = ols2_se(&x1, &x2, &y, (a, b1, b2));
    let dof = means.len().saturating_sub(3);
    Some(JointFit {
        exponent1: b1,
        exponent2: b2,
        ci95_1: reported_ci(percentile_ci(r1, bootstrap), b1, se1, dof),
        ci95_2: reported_ci(percentile_ci(r2s, bootstrap), b2, se2, dof),
        prefactor: a.exp(),
        r2,
        points,
        cells: logged.len(),
    })
}

/// The paper's exponent for a fit row, where the paper states one (physics.md §10 #14–#25).
/// A speed floor (`v>=25 …`, [`speed_floored`]) does not change which exponent the paper states.
pub fn paper_exponent(quantity: &str, against: &str, regime: &str) -> Option<f64> {
    let regime = unfloored(regime);
    let regime = regime.as_str();
    let small = regime.ends_with("np<100");
    let large = regime.ends_with("np>=100");
    let pooled = regime == "all" || regime == "joint";
    if regime.starts_with("np=") || regime.starts_with("v=") {
        return None;
    }
    match (quantity, against) {
        ("volume", "energy") if small => Some(0.5),
        ("volume", "energy") if large => Some(2.0 / 3.0),
        ("volume", "v") if small => Some(1.0),
        ("volume", "v") if large => Some(4.0 / 3.0),
        ("volume", "np") if small || large || pooled => Some(2.0 / 3.0),
        ("depth", "v") if small => Some(1.0 / 3.0),
        ("depth", "v") if large => Some(4.0 / 9.0),
        ("depth", "np") if small || large || pooled => Some(1.0 / 3.0),
        ("yield", "v") if small || large || pooled => Some(1.0),
        ("yield", "np") if small || large || pooled => Some(1.0 / 3.0),
        _ => None,
    }
}

/// The exponents the paper states for Eqs. 7, 8, 10 and 11 (physics.md §10 #14–#25), each as
/// the fit that measures it: (symbol, quantity, against, regime), regimes named for `np_split`.
/// REPORT.md's rule-E rows read the same fits.
pub fn headline_exponents(np_split: u32) -> [(&'static str, &'static str, &'static str, String); 10] {
    let (small, large) = (format!("np<{np_split}"), format!("np>={np_split}"));
    let (joint_small, joint_large) = (format!("joint {small}"), format!("joint {large}"));
    [
        ("ν (Eq. 7), N_p < split", "volume", "energy", small),
        ("ν (Eq. 7), N_p ≥ split", "volume", "energy", large),
        ("α (Eq. 8), N_p < split", "volume", "v", joint_small.clone()),
        ("α (Eq. 8), N_p ≥ split", "volume", "v", joint_large.clone()),
        ("β (Eq. 8)", "volume", "np", "joint".into()),
        ("α′ (Eq. 10), N_p < split", "depth", "v", joint_small),
        ("α′ (Eq. 10), N_p ≥ split", "depth", "v", joint_large),
        ("β′ (Eq. 10)", "depth", "np", "joint".into()),
        ("ε (Eq. 11)", "yield", "v", "joint".into()),
        ("ζ (Eq. 11)", "yield", "np", "joint".into()),
    ]
}

/// The size exponents β and ζ fitted on each side of `np_split` (joint forms): the paper gives
/// one value for all sizes, which these test beside the headline fits over all sizes
/// (REPORT.md's table of size exponents, `fig_exponents`).
pub fn size_split_exponents(np_split: u32) -> [(&'static str, &'static str, &'static str, String); 4] {
    let (small, large) = (format!("joint np<{np_split}"), format!("joint np>={np_split}"));
    [
        ("β (Eq. 8), N_p < split", "volume", "np", small.clone()),
        ("β (Eq. 8), N_p ≥ split", "volume", "np", large.clone()),
        ("ζ (Eq. 11), N_p < split", "yield", "np", small),
        ("ζ (Eq. 11), N_p ≥ split", "yield", "np", large),
    ]
}

/// The name of a regime restricted to v ≥ `floor_m_s`: "np<100" → "v>=25 np<100", "all" →
/// "v>=25", "joint np<100" → "joint v>=25 np<100", "joint" → "joint v>=25".
pub fn speed_floored(regime: &str, floor_m_s: f64) -> String {
    let floor = format!("v>={}", fmt_v(floor_m_s));
    let (joint, rest) = match regime.strip_prefix("joint") {
        Some(rest) => ("joint ", rest.trim_start()),
        None => ("", regime),
    };
    match rest {
        "" | "all" => format!("{joint}{floor}"),
        _ => format!("{joint}{floor} {rest}"),
    }
}

/// The regime without its speed floor: the inverse of [`speed_floored`].
fn unfloored(regime: &str) -> String {
    let (joint, rest) = match regime.strip_prefix("joint") {
        Some(rest) => ("joint", rest.trim_start()),
        None => ("", regime),
    };
    let Some(after) = rest.strip_prefix("v>=") else { return regime.to_string() };
    let rest = after.split_once(' ').map_or("", |(_, r)| r);
    match (joint, rest) {
        ("", "") => "all".into(),
        ("", r) => r.into(),
        (j, "") => j.into(),
        (j, r) => format!("{j} {r}"),
    }
}

/// Which runs a fit uses.
type Keep = Box<dyn Fn(&Run) -> bool>;

/// Groups runs into cells (N_p, v) in a stable order.
fn by_cell<'a>(runs: impl Iterator<Item = &'a Run>) -> Vec<Vec<&'a Run>> {
    let mut cells: Vec<Vec<&Run>> = Vec::new();
    for r in runs {
        match cells.iter_mut().find(|c| c[0].np == r.np && c[0].v_m_s == r.v_m_s) {
            Some(c) => c.push(r),
            None => cells.push(vec![r]),
        }
    }
    cells.sort_by(|a, b| (a[0].np, a[0].v_m_s).partial_cmp(&(b[0].np, b[0].v_m_s)).expect("finite"));
    cells
}

fn x_of(r: &Run, against: &str) -> f64 {
    match against {
        "energy" => r.energy_j,
        "v" => r.v_m_s,
        _ => f64::from(r.np),
    }
}

fn fmt_v(v: f64) -> String {
    format!("{v}")
}

/// Every fit of a sweep: single laws against energy, v and N_p in every regime, the joint forms,
/// and the spectra of the spectrum cells.
pub fn compute_fits(runs: &[Run], spec: &FitSpec) -> (Vec<FitRow>, Vec<SpectrumFitRow>) {
    let FitSpec { np_split, bootstrap, seed, speed_floor_m_s: floor } = *spec;
    let split = f64::from(np_split);
    let fast = move |r: &Run| r.v_m_s >= floor * (1.0 - 1e-9);
    let small = format!("np<{np_split}");
    let large = format!("np>={np_split}");
    let mut nps: Vec<u32> = runs.iter().map(|r| r.np).collect();
    nps.sort_unstable();
    nps.dedup();
    let mut vs: Vec<f64> = runs.iter().map(|r| r.v_m_s).collect();
    vs.sort_by(|a, b| a.total_cmp(b));
    vs.dedup();

    let mut rows = Vec::new();
    for q in QUANTITIES {
        // Single power laws.
        let mut single: Vec<(&str, String, Keep)> = Vec::new();
        for against in ["energy", "v", "np"] {
            single.push((against, "all".into(), Box::new(|_: &Run| true)));
            single.push((against, small.clone(), Box::new(move |r: &Run| f64::from(r.np) < split)));
            single.push((against, large.clone(), Box::new(move |r: &Run| f64::from(r.np) >= split)));
        }
        // Eq. 7 over the faster impacts.
        single.push(("energy", speed_floored(&small, floor), Box::new(move |r: &Run| fast(r) && f64::from(r.np) < split)));
        single.push(("energy", speed_floored(&large, floor), Box::new(move |r: &Run| fast(r) && f64::from(r.np) >= split)));
        for &np in &nps {
            single.push(("v", format!("np={np}"), Box::new(move |r: &Run| r.np == np)));
        }
        for &v in &vs {
            single.push(("np", format!("v={}", fmt_v(v)), Box::new(move |r: &Run| r.v_m_s == v)));
        }
        for (against, regime, keep) in &single {
            let chosen: Vec<&Run> = runs.iter().filter(|r| keep(r)).collect();
            let usable: Vec<&Run> =
                chosen.iter().copied().filter(|r| r.quantity(q) > 0.0 && r.quantity(q).is_finite()).collect();
            let cells: Vec<Vec<(f64, f64)>> = by_cell(usable.iter().copied())
                .into_iter()
                .map(|c| c.iter().map(|r| (x_of(r, against), r.quantity(q))).collect())
                .collect();
            let name = format!("{q}|{against}|{regime}");
            if let Some(f) = fit_single(&cells, bootstrap, fit_seed(seed, &name)) {
                rows.push(FitRow {
                    quantity: q.into(),
                    against: (*against).into(),
                    regime: regime.clone(),
                    form: "single".into(),
                    exponent: f.exponent,
                    ci_lo: f.ci95.map(|c| c.0),
                    ci_hi: f.ci95.map(|c| c.1),
                    prefactor: f.prefactor,
                    points: f.points as i64,
                    cells: f.cells as i64,
                    excluded: (chosen.len() - usable.len()) as i64,
                    r2: Some(f.r2),
                });
            }
        }
        // Joint forms y = c·v^a·N_p^b.
        let joint: [(String, Keep); 6] = [
            ("joint".into(), Box::new(|_: &Run| true)),
            (format!("joint {small}"), Box::new(move |r: &Run| f64::from(r.np) < split)),
            (format!("joint {large}"), Box::new(move |r: &Run| f64::from(r.np) >= split)),
            (speed_floored("joint", floor), Box::new(fast)),
            (speed_floored(&format!("joint {small}"), floor), Box::new(move |r: &Run| fast(r) && f64::from(r.np) < split)),
            (speed_floored(&format!("joint {large}"), floor), Box::new(move |r: &Run| fast(r) && f64::from(r.np) >= split)),
        ];
        for (regime, keep) in &joint {
            let chosen: Vec<&Run> = runs.iter().filter(|r| keep(r)).collect();
            let usable: Vec<&Run> =
                chosen.iter().copied().filter(|r| r.quantity(q) > 0.0 && r.quantity(q).is_finite()).collect();
            let cells: Vec<Vec<(f64, f64, f64)>> = by_cell(usable.iter().copied())
                .into_iter()
                .map(|c| c.iter().map(|r| (r.v_m_s, f64::from(r.np), r.quantity(q))).collect())
                .collect();
            let name = format!("{q}|joint|{regime}");
            if let Some(f) = fit_joint(&cells, bootstrap, fit_seed(seed, &name)) {
                for (against, exponent, ci) in [("v", f.exponent1, f.ci95_1), ("np", f.exponent2, f.ci95_2)] {
                    rows.push(FitRow {
                        quantity: q.into(),
                        against: against.into(),
                        regime: regime.clone(),
                        form: "joint".into(),
                        exponent,
                        ci_lo: ci.map(|c| c.0),
                        ci_hi: ci.map(|c| c.1),
                        prefactor: f.prefactor,
                        points: f.points as i64,
                        cells: f.cells as i64,
                        excluded: (chosen.len() - usable.len()) as i64,
                        r2: Some(f.r2),
                    });
                }
            }
        }
    }

    // Spectra: the flagged cells, or if none is flagged, every cell with at least 20 ejecta.
    let cells = by_cell(runs.iter());
    let flagged = runs.iter().any(|r| r.spectrum);
    let mut spectra = Vec::new();
    for c in cells {
        if flagged && !c[0].spectrum {
            continue;
        }
        let energies: Vec<f64> = c.iter().flat_map(|r| r.energies_j.iter().copied()).collect();
        if energies.len() < 20 {
            continue;
        }
        let name = format!("spectrum|{}|{}", c[0].np, c[0].v_m_s);
        if let Some(u) = fit_spectrum_u(&energies) {
            let ci = spectrum_ci(&energies, bootstrap.min(400), fit_seed(seed, &name));
            spectra.push(SpectrumFitRow {
                np: i64::from(c[0].np),
                v_m_s: c[0].v_m_s,
                u_j: u,
                u_ci95_j: [ci.map(|c| c.0), ci.map(|c| c.1)],
                ejecta: energies.len() as i64,
                impacts: c.len() as i64,
            });
        }
    }
    (rows, spectra)
}

/// Maximum-likelihood U of p(E) = 2U·E/(E+U)³ for energies E_k > 0: the root of
/// N/U − 3·Σ 1/(E_k+U), found by bisection in ln U.
pub fn fit_spectrum_u(energies: &[f64]) -> Option<f64> {
    let e: Vec<f64> = energies.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    if e.len() < 2 {
        return None;
    }
    let n = e.len() as f64;
    let g = |u: f64| n / u - 3.0 * e.iter().map(|x| 1.0 / (x + u)).sum::<f64>();
    let min = e.iter().copied().fold(f64::INFINITY, f64::min);
    let max = e.iter().copied().fold(0.0, f64::max);
    let (mut lo, mut hi) = ((min * 1e-6).ln(), (max * 1e6).ln());
    if !(g(lo.exp()) > 0.0 && g(hi.exp()) < 0.0) {
        return None;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid.exp()) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    Some((0.5 * (lo + hi)).exp())
}

/// Bootstrap interval of U (energies resampled with replacement).
pub fn spectrum_ci(energies: &[f64], bootstrap: u32, seed: u64) -> Option<(f64, f64)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut reps = Vec::new();
    let mut sample = vec![0.0; energies.len()];
    for _ in 0..bootstrap {
        for s in sample.iter_mut() {
            *s = energies[rng.random_range(0..energies.len())];
        }
        if let Some(u) = fit_spectrum_u(&sample) {
            reps.push(u);
        }
    }
    percentile_ci(reps, bootstrap)
}

/// The normalised spectrum p(E) = 2U·E/(E+U)³ (1/J).
pub fn spectrum_pdf(e: f64, u: f64) -> f64 {
    2.0 * u * e / (e + u).powi(3)
}

/// Probability density of `energies` in logarithmic bins (`per_decade` per decade):
/// (bin centre, count / (N · bin width)), empty bins left out.
pub fn log_histogram(energies: &[f64], per_decade: u32) -> Vec<(f64, f64)> {
    let e: Vec<f64> = energies.iter().copied().filter(|x| x.is_finite() && *x > 0.0).collect();
    if e.is_empty() {
        return Vec::new();
    }
    let step = 1.0 / f64::from(per_decade);
    let lmin = e.iter().map(|x| x.log10()).fold(f64::INFINITY, f64::min);
    let start = (lmin / step).floor() * step;
    let mut counts = std::collections::BTreeMap::<i64, usize>::new();
    for x in &e {
        let k = ((x.log10() - start) / step).floor() as i64;
        *counts.entry(k).or_default() += 1;
    }
    counts
        .into_iter()
        .map(|(k, c)| {
            let lo = 10f64.powf(start + k as f64 * step);
            let hi = 10f64.powf(start + (k + 1) as f64 * step);
            ((lo * hi).sqrt(), c as f64 / (e.len() as f64 * (hi - lo)))
        })
        .collect()
}
