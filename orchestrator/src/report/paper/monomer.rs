//! Row 40 of physics.md §10: the earlier study the paper compares with (RBU12b), whose projectile
//! was one sphere of radius 3R (27 grain masses) at 10–30 m/s [P §3.3, §4.2]. Measured on the
//! study's own target by the `[[monomers]]` runs (`impact run --monomer-radius 3`).

use super::{Comparison, Data, Done, Verdict, plural, row};
use crate::fit::{fit_spectrum_u, ols1};
use crate::ingest::ejecta_energies;
use crate::report::stats::{Estimate, pm, short, sig};

/// RBU12b's monomer radius in grain radii.
const RADIUS_FACTOR: f64 = 3.0;
/// The speeds of the statement (m/s).
const SPEEDS_M_S: (f64, f64) = (10.0, 30.0);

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
        row("40b", "earlier monomer impact (RBU12b): fitted U of f(E) ∝ E/(E+U)³ at 30 m/s (within 15 %)", conditions, "U = 1.4e-15 J at 30 m/s [P §4.2]", "Q"),
        row("40c", "earlier monomer impact (RBU12b): yield exponent ε of Y ∝ v^ε (ε within 0.7–1.3)", conditions, "Y ∝ v [P §4.2]", "Q"),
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
            c.ours = format!("{} J ({} ejecta of {} pooled; no interval)", sig(u, 3), energies.len(), plural(at_30.len(), "impact"));
            c.verdict = Verdict::of((u / 1.4e-15 - 1.0).abs() <= 0.15);
        }
        None => c.ours = format!("not measured yet (only {} ejecta at 30 m/s in {})", energies.len(), plural(at_30.len(), "impact")),
    }
    c
}

fn yield_exponent(mut c: Comparison, runs: &[&Done]) -> Comparison {
    let points: Vec<(f64, f64)> = runs.iter().filter_map(|x| Some((x.row.v_m_s, x.row.ejecta_yield?))).filter(|&(_, y)| y > 0.0).collect();
    let shown = by_speed(runs, |x| x.row.ejecta_yield);
    let (x, y): (Vec<f64>, Vec<f64>) = points.iter().map(|&(v, y)| (v.ln(), y.ln())).unzip();
    // (ols1 refuses x without spread: fewer than two speeds.)
    match ols1(&x, &y) {
        Some((_, slope, _)) => {
            c.value = Some(slope);
            c.ours = format!("ε = {} from {} with Y > 0 (Y at {shown}; no interval)", short(slope, 3), plural(points.len(), "run"));
            c.verdict = Verdict::of((0.7..=1.3).contains(&slope));
        }
        _ => c.ours = format!("not measured yet (needs Y > 0 at two speeds or more; Y at {shown})"),
    }
    c
}
