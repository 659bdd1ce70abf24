//! Row 40 of physics.md §10: the earlier study the paper compares with (RBU12b), whose projectile
//! was one sphere of radius 3R (27 grain masses) at 10–30 m/s [P §3.3, §4.2]. Measured on the
//! study's own target by the `[[monomers]]` runs (`impact run --monomer-radius 3`).

use super::{Comparison, Data, Done, Verdict, plural, row};
use crate::fit::{fit_spectrum_u, spectrum_ci};
use crate::frame::ejecta_energies;
use crate::report::stats::{Estimate, interval, overlap, pm, short, sig};

/// RBU12b's monomer radius in grain radii.
const RADIUS_FACTOR: f64 = 3.0;
/// The speeds of the statement (m/s).
const SPEEDS_M_S: (f64, f64) = (10.0, 30.0);
/// The paper's run-to-run scatter of the yield between impact points: 15 % [P §2.2].
const YIELD_SCATTER: f64 = 0.15;
/// Resamples of the bootstrap interval of U (as the study's spectrum fits) and their seed (any
/// fixed value: the report must come out the same each time).
const BOOTSTRAP: u32 = 400;
const BOOTSTRAP_SEED: u64 = 40;

/// Rows 40a–c: d/r at 10–30 m/s, U at 30 m/s, and Y ∝ v.
pub fn monomer_rows(d: &Data) -> Vec<Comparison> {
    let runs: Vec<&Done> = d
        .monomers
        .iter()
        .filter(|x| x.row.monomer_radius_factor().is_some_and(|k| (k - RADIUS_FACTOR).abs() < 1e-9))
        .filter(|x| x.row.v_m_s >= SPEEDS_M_S.0 - 1e-9 && x.row.v_m_s <= SPEEDS_M_S.1 + 1e-9)
        .collect();
    let pending = d
        .rows
        .iter()
        .filter(|r| r.state != "done" && r.monomer_radius_factor().is_some_and(|k| (k - RADIUS_FACTOR).abs() < 1e-9))
        .count();
    let conditions = "a single 3R projectile (`[[monomers]]`), 10–30 m/s";
    let mut rows = vec![
        row("40a", "earlier monomer impact (RBU12b): aspect ratio d/r, mean over 10–30 m/s (within 15 %)", conditions, "d/r = 1.2 at 10–30 m/s [P §3.3]", "Q"),
        row("40b", "earlier monomer impact (RBU12b): fitted U of f(E) ∝ E/(E+U)³ at 30 m/s (95 % interval meets ±15 %)", conditions, "U = 1.4e-15 J at 30 m/s [P §4.2]", "Q"),
        row("40c", "earlier monomer impact (RBU12b): yield exponent ε of Y ∝ v^ε (95 % interval meets 0.7–1.3)", conditions, "Y ∝ v [P §4.2]", "Q"),
    ];
    if runs.is_empty() {
        let why = if pending > 0 {
            format!("not yet run ({} pending)", plural(pending, "monomer run"))
        } else {
            "not measured yet: needs `[[monomers]]` runs (radius_factor = 3, v_m_s in 10–30) in the study".to_string()
        };
        for c in &mut rows {
            c.ours = why.clone();
        }
        return rows;
    }
    rows[0] = aspect_ratio(rows[0].clone(), &runs);
    rows[1] = spectrum_u(rows[1].clone(), &runs);
    rows[2] = yield_exponent(rows[2].clone(), &runs);
    rows
}

/// Per speed: "v m/s: value" for the runs at that speed, in order of speed.
fn by_speed(runs: &[&Done], value: impl Fn(&Done) -> Option<f64>) -> String {
    let mut speeds: Vec<f64> = runs.iter().map(|x| x.row.v_m_s).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    speeds
        .iter()
        .map(|&v| {
            let here: Vec<f64> = runs.iter().filter(|x| x.row.v_m_s == v).filter_map(|x| value(x)).collect();
            let shown = Estimate::of(&here).map_or("–".to_string(), |e| pm(e.mean, e.se));
            format!("{} m/s: {shown}", short(v, 3))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn aspect_ratio(mut c: Comparison, runs: &[&Done]) -> Comparison {
    let ratios: Vec<f64> = runs.iter().filter_map(|x| x.row.aspect_ratio).collect();
    let Some(e) = Estimate::of(&ratios) else {
        c.ours = "not measured yet (no finished run reports d/r)".into();
        return c;
    };
    c.value = Some(e.mean);
    c.ours = format!("{} over {} ({})", short(e.mean, 3), plural(e.n, "run"), by_speed(runs, |x| x.row.aspect_ratio));
    c.verdict = Verdict::of((e.mean / 1.2 - 1.0).abs() <= 0.15);
    c
}

fn spectrum_u(mut c: Comparison, runs: &[&Done]) -> Comparison {
    let at_30: Vec<&&Done> = runs.iter().filter(|x| (x.row.v_m_s - SPEEDS_M_S.1).abs() < 1e-9).collect();
    if at_30.is_empty() {
        c.ours = "not yet run (no finished monomer run at 30 m/s)".into();
        return c;
    }
    let energies: Vec<f64> = at_30.iter().flat_map(|x| ejecta_energies(&x.result)).collect();
    match (energies.len() >= 10).then(|| fit_spectrum_u(&energies)).flatten() {
        Some(u) => {
            c.value = Some(u);
            let band = (0.85 * 1.4e-15, 1.15 * 1.4e-15);
            match spectrum_ci(&energies, BOOTSTRAP, BOOTSTRAP_SEED) {
                Some((lo, hi)) => {
                    (c.lo, c.hi) = (Some(lo), Some(hi));
                    c.ours = format!(
                        "{} J [{}, {}] (95 %, ejecta resampled; {} ejecta of {} pooled)",
                        sig(u, 3),
                        sig(lo, 2),
                        sig(hi, 2),
                        energies.len(),
                        plural(at_30.len(), "impact")
                    );
                    c.verdict = Verdict::of(overlap((lo, hi), band));
                }
                None => {
                    c.ours = format!("{} J ({} ejecta of {} pooled; no interval)", sig(u, 3), energies.len(), plural(at_30.len(), "impact"));
                    c.verdict = Verdict::of(u >= band.0 && u <= band.1);
                }
            }
        }
        None => c.ours = format!("not measured yet (only {} ejecta at 30 m/s in {})", energies.len(), plural(at_30.len(), "impact")),
    }
    c
}

/// The slope of ln Y against ln v by weighted least squares and its standard error: each run
/// weighted by 1/σ² with σ² = 1/Y (counting noise of Y ejecta) + 0.15² (the paper's run-to-run
/// scatter of the yield [P §2.2]), since one impact per speed says nothing of its own scatter.
/// None without two distinct speeds.
fn yield_slope(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let w: Vec<f64> = points.iter().map(|&(_, y)| 1.0 / (1.0 / y + YIELD_SCATTER * YIELD_SCATTER)).collect();
    let (x, y): (Vec<f64>, Vec<f64>) = points.iter().map(|&(v, y)| (v.ln(), y.ln())).unzip();
    let sw: f64 = w.iter().sum();
    let mx = w.iter().zip(&x).map(|(w, x)| w * x).sum::<f64>() / sw;
    let my = w.iter().zip(&y).map(|(w, y)| w * y).sum::<f64>() / sw;
    let sxx: f64 = w.iter().zip(&x).map(|(w, x)| w * (x - mx).powi(2)).sum();
    let sxy: f64 = w.iter().zip(x.iter().zip(&y)).map(|(w, (x, y))| w * (x - mx) * (y - my)).sum();
    (sxx > 1e-12 * sw).then(|| (sxy / sxx, 1.0 / sxx.sqrt()))
}

fn yield_exponent(mut c: Comparison, runs: &[&Done]) -> Comparison {
    let points: Vec<(f64, f64)> = runs.iter().filter_map(|x| Some((x.row.v_m_s, x.row.ejecta_yield?))).filter(|&(_, y)| y > 0.0).collect();
    let shown = by_speed(runs, |x| x.row.ejecta_yield);
    match yield_slope(&points) {
        Some((slope, se)) => {
            let (lo, hi) = (slope - 1.96 * se, slope + 1.96 * se);
            (c.value, c.lo, c.hi) = (Some(slope), Some(lo), Some(hi));
            c.ours = format!(
                "ε = {} {} (95 %; weights: counting noise and the paper's 15 % run-to-run scatter of Y) from {} with Y > 0 (Y at {shown})",
                short(slope, 3),
                interval(lo, hi, 2),
                plural(points.len(), "run")
            );
            c.verdict = Verdict::of(overlap((lo, hi), (0.7, 1.3)));
        }
        _ => c.ours = format!("not measured yet (needs Y > 0 at two speeds or more; Y at {shown})"),
    }
    c
}

#[cfg(test)]
mod tests {
    use super::yield_slope;

    /// Two runs of Y = 100 and 400 at ln v = 0 and 1: slope ln 4, and SE² = σ₁² + σ₂² with
    /// σ² = 1/Y + 0.15², i.e. 0.0325 + 0.025 = 0.0575. Y ∝ v² exactly is slope 2 at any weights.
    #[test]
    fn the_yield_slope_and_its_error_follow_the_weights() {
        let e = std::f64::consts::E;
        let (slope, se) = yield_slope(&[(1.0, 100.0), (e, 400.0)]).unwrap();
        assert!((slope - 4f64.ln()).abs() < 1e-12, "{slope}");
        assert!((se - 0.0575f64.sqrt()).abs() < 1e-12, "{se}");
        let (s3, _) = yield_slope(&[(10.0, 10.0), (20.0, 40.0), (30.0, 90.0)]).unwrap();
        assert!((s3 - 2.0).abs() < 1e-12, "{s3}");
        assert!(yield_slope(&[(10.0, 10.0), (10.0, 12.0)]).is_none(), "one speed");
    }
}
