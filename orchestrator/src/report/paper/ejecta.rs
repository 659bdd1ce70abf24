//! Rows 32–36 of physics.md §10: the ejecta — where they come from, their energy spectrum
//! (Eq. 13), the depth of their origin and the energy they carry away [P §4.2].

use super::{Comparison, Data, Done, EXEMPLARY, Unit, Verdict, cell_name, not_measured, plural, row, same_v, timeline};
use crate::fit::fit_spectrum_u;
use crate::frame::ejecta_energies;
use crate::report::stats::{short, sig};

/// Rows 32–36, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
    let ex = [EXEMPLARY];
    // 32. Ejecta origin.
    {
        let mut c = d.per_cell(
            "32a",
            "ejecta origin: target grains / Y (> 0.5: \"mostly target grains\")",
            &ex,
            1.0,
            0.5,
            "mostly target grains [P §3.1]",
            Unit::Plain,
            |x| Some(x.row.from_target? / x.row.ejecta_yield.filter(|y| *y > 0.0)?),
        );
        c.rule = "Q";
        if let Some(m) = c.value {
            c.verdict = Verdict::of(m > 0.5);
        }
        out.push(c);
        out.push(timeline::ejecta_origin(d));
    }
    // 33. Energy spectrum.
    {
        let mut c = row(
            "33a",
            "energy spectrum maximum E_max = U/2 in (1–10)e-15 J for every spectrum cell",
            "spectrum cells",
            "(1–10)e-15 J [P §4.2, Fig. 10a]",
            "Q",
        );
        if d.spectra.is_empty() {
            c.ours = "not yet run (no spectrum fit: no cell with ≥ 20 pooled ejecta)".into();
        } else {
            let e: Vec<(f64, String)> =
                d.spectra.iter().map(|s| (s.u_j / 2.0, cell_name(s.np as u32, s.v_m_s))).collect();
            c.ours = e.iter().map(|(x, n)| format!("{} J ({n})", sig(*x, 3))).collect::<Vec<_>>().join("; ");
            c.verdict = Verdict::of(e.iter().all(|(x, _)| (1e-15..=1e-14).contains(x)));
        }
        out.push(c);
        out.push(spectrum_tail(d));
    }
    // 34. Fitted U.
    for (id, (np, v), p, text) in [
        ("34a", (50u32, 25.0), 1.4e-15, "1.4e-15 J [P §4.2]"),
        ("34b", (150u32, 25.0), 2.0e-15, "2.0e-15 J [P §4.2]"),
        ("34c", (50u32, 150.0), 8.0e-15, "8.0e-15 J [P §4.2]"),
    ] {
        out.push(u_row(d, id, np, v, p, text));
    }
    // 35. Mean depth of origin.
    out.push(d.per_cell(
        "35a",
        "mean depth of origin of the ejecta",
        &[(50, 25.0)],
        1.10e-6,
        0.07e-6,
        "1.10 ± 0.07 µm [P §4.2, Fig. 10b]",
        Unit::Micron,
        |x| x.row.mean_origin_depth_m,
    ));
    out.push(d.per_cell(
        "35b",
        "mean depth of origin of the ejecta",
        &ex,
        1.53e-6,
        0.05e-6,
        "1.53 ± 0.05 µm [P §4.2, Fig. 10b]",
        Unit::Micron,
        |x| x.row.mean_origin_depth_m,
    ));
    // 35c/d. The same, below the highest grain centre of the target: the other reading of the
    // paper's "original surface" (physics.md §11 #11). The ejecta of slow impacts come mostly
    // from grains that stand out of the mean surface (negative depths below z_s), so the two
    // readings differ by the target's top-grain height above z_s (≈ 0.9 µm, about one radius).
    let below_top = |x: &Done| {
        Some(x.row.mean_origin_depth_m? + x.num("/analysis/surface/top_grain_z_m")? - x.num("/analysis/surface/surface_z_m")?)
    };
    for (id, cells, paper, band, text) in [
        ("35c", vec![(50u32, 25.0)], 1.10e-6, 0.07e-6, "1.10 ± 0.07 µm [P §4.2, Fig. 10b]"),
        ("35d", ex.to_vec(), 1.53e-6, 0.05e-6, "1.53 ± 0.05 µm [P §4.2, Fig. 10b]"),
    ] {
        out.push(d.per_cell(
            id,
            "mean depth of origin, measured below the highest grain of the target instead of z_s",
            &cells,
            paper,
            band,
            text,
            Unit::Micron,
            below_top,
        ));
    }
    // 35e. The increase between the two cells, which the surface reference cancels.
    out.push(origin_depth_increase(d));
    // 36. Energy fraction.
    out.push(d.per_cell(
        "36",
        "ejecta energy fraction Σ E / E_tot",
        &ex,
        0.003,
        0.0,
        "0.3 % [P §4.2]",
        Unit::Percent,
        |x| x.row.energy_fraction,
    ));
}

/// Mean depth of origin of a cell's grid runs and its standard error: the ejecta's counting error
/// (each run's `ejecta.origin_depth_stderr_m`) combined over the runs, or the impacts' scatter
/// (SD/√n) where that is larger. (mean, standard error, runs); `None` without a run reporting it.
fn cell_origin_depth(d: &Data, np: u32, v: f64) -> Option<(f64, f64, usize)> {
    let runs: Vec<(f64, f64)> = d.cell(np, v).iter().filter_map(|x| Some((x.row.mean_origin_depth_m?, x.num("/ejecta/origin_depth_stderr_m")?))).collect();
    let n = runs.len();
    if n == 0 {
        return None;
    }
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / n as f64;
    let counting = runs.iter().map(|r| r.1 * r.1).sum::<f64>().sqrt() / n as f64;
    let scatter = if n >= 2 { (runs.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1) as f64 / n as f64).sqrt() } else { 0.0 };
    Some((mean, counting.max(scatter), n))
}

/// The paper's depths of origin at N_p = 50 [P §4.2, Fig. 10b]: (v (m/s), mean, its ± (m)).
const ORIGIN_DEPTHS: [(f64, f64, f64); 2] = [(25.0, 1.10e-6, 0.07e-6), (150.0, 1.53e-6, 0.05e-6)];

/// Row 35e: how much deeper the ejecta of N_p = 50 come from at 150 m/s than at 25 m/s [P §4.2,
/// Fig. 10b; §5, item 8: "The depth of origin of ejecta [...] increases with projectile size and
/// speed"]. A difference of two depths below the same surface, so the reading of the paper's
/// "original surface", on which rows 35a–d depend, cancels. Agrees if ours and the paper's
/// 0.43 ± 0.09 µm differ by at most 1.96 × their combined standard error (the paper's ± taken as
/// standard errors, as its "±" of a mean over pooled ejecta reads).
pub(super) fn origin_depth_increase(d: &Data) -> Comparison {
    let [(v_slow, p_slow, e_slow), (v_fast, p_fast, e_fast)] = ORIGIN_DEPTHS;
    let cells = [(50u32, v_slow), (50u32, v_fast)];
    let c = row(
        "35e",
        "increase of the mean depth of origin from 25 to 150 m/s (the surface reference cancels; band 1.96 × the combined standard error)",
        &cells.iter().map(|&(np, v)| cell_name(np, v)).collect::<Vec<_>>().join("; "),
        "0.43 ± 0.09 µm (1.53 ± 0.05 − 1.10 ± 0.07) [P §4.2, Fig. 10b]",
        "T",
    );
    if cells.iter().any(|&(np, v)| d.cell(np, v).is_empty()) {
        return Comparison { ours: d.not_run(&cells), ..c };
    }
    let (Some(slow), Some(fast)) = (cell_origin_depth(d, 50, v_slow), cell_origin_depth(d, 50, v_fast)) else {
        return not_measured(c, "the runs do not report the depth of origin with its standard error");
    };
    let (paper, paper_se) = (p_fast - p_slow, e_fast.hypot(e_slow));
    let (ours, ours_se) = (fast.0 - slow.0, fast.1.hypot(slow.1));
    let band = 1.96 * ours_se.hypot(paper_se);
    let um = |x: f64| short(x * 1e6, 3);
    Comparison {
        ours: format!(
            "{} ± {} µm ({} µm at 25 m/s, {} µm at 150 m/s; {} and {}; band ±{} µm)",
            um(ours),
            um(ours_se),
            um(slow.0),
            um(fast.0),
            plural(slow.2, "impact"),
            plural(fast.2, "impact"),
            um(band)
        ),
        verdict: Verdict::of((ours - paper).abs() <= band),
        value: Some(ours),
        lo: Some(ours - 1.96 * ours_se),
        hi: Some(ours + 1.96 * ours_se),
        ..c
    }
}

/// Maximum-likelihood exponent α of a power-law tail f(E) ∝ E^−α over `energies` ≥ `e_min`:
/// α̂ = 1 + n / Σ ln(E/E_min), standard error (α̂ − 1)/√n (the continuous Pareto law; Clauset,
/// Shalizi & Newman 2009, Eq. 3.1). (α̂, se, n); `None` below 20 tail energies.
fn tail_exponent(energies: &[f64], e_min: f64) -> Option<(f64, f64, usize)> {
    let logs: Vec<f64> = energies.iter().filter(|e| e.is_finite() && **e >= e_min).map(|e| (e / e_min).ln()).collect();
    let n = logs.len();
    let sum: f64 = logs.iter().sum();
    if n < 20 || sum <= 0.0 {
        return None;
    }
    let alpha = 1.0 + n as f64 / sum;
    Some((alpha, (alpha - 1.0) / (n as f64).sqrt(), n))
}

/// Row 33b: the tail of each spectrum cell's pooled ejecta energies above 10 U (where Eq. 13's
/// local exponent, 1 − 3E/(E + U), is already −1.73 and tends to −2), by [`tail_exponent`];
/// agrees if every cell's 95 % interval (±1.96 se) contains 2.
fn spectrum_tail(d: &Data) -> Comparison {
    let c = row("33b", "energy spectrum tail ∝ E⁻² (exponent above 10 U, maximum likelihood)", "spectrum cells", "tail ∝ E⁻² [P §4.2]", "Q");
    if d.spectra.is_empty() {
        return Comparison { ours: "not yet run (no spectrum fit: no cell with ≥ 20 pooled ejecta)".into(), ..c };
    }
    let mut parts = Vec::new();
    let mut all_ok = true;
    let mut measured = 0;
    for s in d.spectra {
        let energies: Vec<f64> = d.cell(s.np as u32, s.v_m_s).iter().flat_map(|x| ejecta_energies(&x.result)).collect();
        match tail_exponent(&energies, 10.0 * s.u_j) {
            Some((a, se, n)) => {
                measured += 1;
                let (lo, hi) = (a - 1.96 * se, a + 1.96 * se);
                all_ok &= lo <= 2.0 && 2.0 <= hi;
                parts.push(format!(
                    "{}: α = {} [{}, {}] ({n} of {} ejecta above 10 U)",
                    cell_name(s.np as u32, s.v_m_s),
                    short(a, 3),
                    short(lo, 3),
                    short(hi, 3),
                    energies.len()
                ));
            }
            None => parts.push(format!("{}: fewer than 20 of {} ejecta above 10 U", cell_name(s.np as u32, s.v_m_s), energies.len())),
        }
    }
    if measured == 0 {
        return not_measured(c, &parts.join("; "));
    }
    Comparison { ours: parts.join("; "), verdict: Verdict::of(all_ok), ..c }
}

/// Row 34: the fitted U of a cell (pooled spectrum fit with its bootstrap interval, else a fit
/// of the pooled energies without interval).
fn u_row(d: &Data, id: &str, np: u32, v: f64, p: f64, text: &str) -> Comparison {
    let mut c = row(id, "fitted U of f(E) ∝ E/(E+U)³ (Eq. 13)", &cell_name(np, v), text, "C");
    if let Some(s) = d.spectra.iter().find(|s| s.np == i64::from(np) && same_v(s.v_m_s, v)) {
        c.value = Some(s.u_j);
        c.lo = s.u_ci95_j[0];
        c.hi = s.u_ci95_j[1];
        match (s.u_ci95_j[0], s.u_ci95_j[1]) {
            (Some(lo), Some(hi)) => {
                c.ours = format!(
                    "{} J [{}, {}] ({} ejecta of {} pooled)",
                    sig(s.u_j, 3),
                    sig(lo, 2),
                    sig(hi, 2),
                    s.ejecta,
                    plural(s.impacts as usize, "impact")
                );
                c.verdict = Verdict::of(lo <= p && p <= hi);
            }
            _ => {
                c.ours = format!(
                    "{} J, no interval ({} ejecta of {})",
                    sig(s.u_j, 3),
                    s.ejecta,
                    plural(s.impacts as usize, "impact")
                );
                c.verdict = Verdict::of((s.u_j - p).abs() <= 0.15 * p);
            }
        }
        return c;
    }
    let runs = d.cell(np, v);
    if runs.is_empty() {
        c.ours = d.not_run(&[(np, v)]);
        return c;
    }
    let energies: Vec<f64> = runs.iter().flat_map(|x| ejecta_energies(&x.result)).collect();
    match (energies.len() >= 20).then(|| fit_spectrum_u(&energies)).flatten() {
        Some(u) => {
            c.value = Some(u);
            c.ours = format!(
                "{} J, no interval (not a spectrum cell; {} ejecta of {} pooled)",
                sig(u, 3),
                energies.len(),
                plural(runs.len(), "impact")
            );
            c.verdict = Verdict::of((u - p).abs() <= 0.15 * p);
        }
        None => {
            c.ours = format!("not measured yet (only {} ejecta in {})", energies.len(), plural(runs.len(), "impact"))
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::tail_exponent;
    use rand::{Rng, SeedableRng};

    /// Pareto samples of known exponent give it back within 3 standard errors, and the standard
    /// error is (α − 1)/√n; too few tail values give none.
    #[test]
    fn tail_exponent_of_pareto_samples() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for alpha in [1.5, 2.0, 3.0] {
            // Inverse CDF of f(E) ∝ E^−α on E ≥ 1e-15, plus values below E_min that must be ignored.
            let mut e: Vec<f64> = (0..5000).map(|_| 1e-15 * (1.0 - rng.random::<f64>()).powf(-1.0 / (alpha - 1.0))).collect();
            e.extend((0..500).map(|_| 1e-16 * rng.random::<f64>()));
            let (a, se, n) = tail_exponent(&e, 1e-15).unwrap();
            assert_eq!(n, 5000);
            assert!((a - alpha).abs() < 3.0 * se, "α = {alpha}: {a} ± {se}");
            assert!((se - (a - 1.0) / 5000f64.sqrt()).abs() < 1e-15);
        }
        assert!(tail_exponent(&[2e-15; 19], 1e-15).is_none());
    }
}
