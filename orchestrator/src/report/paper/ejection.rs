//! Rows 23–31 of physics.md §10: the ejection yield — its share of the crater, its power law
//! (Eq. 11), growth against erosion, the small projectiles at 100 m/s and the ejecta clusters of
//! Table 1 [P §4.1].

use super::{Comparison, Data, Done, TABLE1, Unit, Verdict, cell_name, counts_agree, judge_cell, plural, row, same_v, show, table1_verdict, within_counting_noise};
use crate::report::stats::{Estimate, short, sig};
use std::collections::BTreeMap;

/// Rows 23–31, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
    let n_done = d.done.len();
    // 23. Ejected fraction of the crater.
    {
        // Only a resolved crater has a volume to compare with (crate::fit::crater_resolved).
        let frac = |x: &Done| -> Option<f64> {
            let v = x.row.volume_m3.filter(|v| *v > 0.0 && x.row.crater_resolved())?;
            Some(x.row.ejecta_yield? * x.omega_m3() / v)
        };
        for (id, what, keep, limit, paper) in [
            (
                "23a",
                "max Y/(V/Ω) ≤ 0.115 (~10 %, +15 %)",
                Box::new(|_: &Done| true) as Box<dyn Fn(&Done) -> bool>,
                0.115,
                "Y < ~10 % of V/Ω (high only for N_p ≤ 10) [P §4.1, Fig. 8a]",
            ),
            (
                "23b",
                "max Y/(V/Ω) < 1 % for N_p > 10 (+15 %)",
                Box::new(|x: &Done| x.row.np > 10),
                0.0115,
                "< 1 % for large N_p [P §4.1]",
            ),
        ] {
            let mut c = row(
                id,
                &format!("ejected fraction of the crater: {what}"),
                if id == "23a" { "all runs" } else { "runs with N_p > 10" },
                paper,
                "Q",
            );
            let best = d
                .done
                .iter()
                .filter(|x| keep(x))
                .filter_map(|x| Some((frac(x)?, x)))
                .max_by(|a, b| a.0.total_cmp(&b.0));
            match best {
                None => c.ours = "not yet run (no finished run with a resolved crater)".into(),
                Some((f, x)) => {
                    c.value = Some(f);
                    c.ours = format!("{} % at {}", sig(100.0 * f, 3), cell_name(x.row.np as u32, x.row.v_m_s));
                    c.verdict = Verdict::of(f <= limit);
                }
            }
            out.push(c);
        }
    }
    // 24. Y N_p^{1/3} = 0.2 V/Ω for V > 2000 Ω.
    {
        let mut c = row(
            "24",
            "Y N_p^{1/3} / (V/Ω) for V > 2000 Ω (mean over runs)",
            "runs with V > 2000 Ω",
            "0.2 [P Eq. 12, Fig. 8b]",
            "C",
        );
        // Only a crater the measurement resolves and the box does not truncate has a volume
        // (crate::fit::crater_resolved, crate::frame), as in row 22.
        let by_run: Vec<(f64, f64)> = d
            .done
            .iter()
            .filter(|x| x.row.crater_resolved() && x.row.volume_m3.is_some_and(|v| v > 2000.0 * x.omega_m3()))
            .filter_map(|x| Some((x.row.v_m_s, x.row.ejecta_yield? * (x.row.np as f64).cbrt() * x.omega_m3() / x.row.volume_m3?)))
            .collect();
        let values: Vec<f64> = by_run.iter().map(|r| r.1).collect();
        match Estimate::of(&values) {
            None => {
                c.ours = if n_done == 0 {
                    "not yet run (no finished job)".into()
                } else {
                    "not yet run (no crater larger than 2000 Ω)".into()
                }
            }
            Some(e) => {
                c.value = Some(e.mean);
                c.lo = e.ci95().map(|c| c.0);
                c.hi = e.ci95().map(|c| c.1);
                c.ours = format!("{} ({})", show(&e, Unit::Plain), plural(e.n, "run"));
                // Eq. 12 is Eq. 11 over Eq. 8 with ε = α [P §4.1]: where they differ the ratio moves
                // with the speed, and the mean depends on the speeds of the large craters.
                let mut speeds: BTreeMap<u64, Vec<f64>> = BTreeMap::new();
                for (v, r) in &by_run {
                    speeds.entry(v.to_bits()).or_default().push(*r);
                }
                if speeds.len() > 1 {
                    let mut per: Vec<(f64, Estimate)> =
                        speeds.into_iter().filter_map(|(v, rs)| Some((f64::from_bits(v), Estimate::of(&rs)?))).collect();
                    per.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let list: Vec<String> = per
                        .iter()
                        .enumerate()
                        .map(|(i, (v, e))| format!("{} ({}{}, {})", sig(e.mean, 2), short(*v, 3), if i == 0 { " m/s" } else { "" }, e.n))
                        .collect();
                    c.ours += &format!("; by speed (mean, v, runs): {}", list.join(", "));
                }
                c.verdict = judge_cell(&e, 0.2, 0.0);
            }
        }
        out.push(c);
    }
    // 25. Y ∝ v^ε N_p^ζ (Eq. 11).
    d.exponents(
        &[
            ("25a", "Y ∝ v^ε N_p^ζ (Eq. 11)", "ε, all runs", ("yield", "v", "joint"), 1.0, "1 [P Eq. 11, Fig. 9a]"),
            ("25b", "Y ∝ v^ε N_p^ζ (Eq. 11)", "ζ, all runs", ("yield", "np", "joint"), 1.0 / 3.0, "1/3 [P Eq. 11, Fig. 9b]"),
        ],
        out,
    );
    // 26. Growth vs erosion.
    {
        let mut c = row(
            "26",
            "net growth: mean Y < N_p in every cell with v ≤ 25 m/s and N_p ≥ 10",
            "cells with v ≤ 25 m/s, N_p ≥ 10",
            "Y < N_p for v ≲ 25 m/s and N_p ≳ 10 [P Fig. 9b, §5]",
            "Q",
        );
        let mut cells: BTreeMap<(i64, u64), Vec<f64>> = BTreeMap::new();
        for x in d.done.iter().filter(|x| x.row.v_m_s <= 25.0 && x.row.np >= 10) {
            if let Some(y) = x.row.ejecta_yield {
                cells.entry((x.row.np, x.row.v_m_s.to_bits())).or_default().push(y);
            }
        }
        if cells.is_empty() {
            c.ours = "not yet run (no finished cell with v ≤ 25 m/s and N_p ≥ 10)".into();
        } else {
            // The cells that erode (mean Y ≥ N_p), named with Y/N_p: whether they lie at the edge of
            // the paper's "v ≲ 25 m/s, N_p ≳ 10" or inside it. Every cell holds a yield.
            let eroding: Vec<String> = cells
                .iter()
                .filter_map(|((np, v), ys)| {
                    let mean = Estimate::of(ys)?.mean;
                    (mean >= *np as f64).then(|| format!("{}: Y = {} ({} N_p)", cell_name(*np as u32, f64::from_bits(*v)), short(mean, 3), short(mean / *np as f64, 3)))
                })
                .collect();
            let growing = cells.len() - eroding.len();
            c.value = Some(growing as f64 / cells.len() as f64);
            c.ours = format!("{growing} of {} grow", plural(cells.len(), "cell"));
            if !eroding.is_empty() {
                c.ours += &format!("; not: {}", eroding.join("; "));
            }
            c.verdict = Verdict::of(growing == cells.len());
            let boundaries = growth_boundaries(d);
            if !boundaries.is_empty() {
                c.ours += &format!("; Y = N_p (ln Y interpolated in ln v) at v {}", boundaries.join(", "));
            }
        }
        out.push(c);
    }
    // 27. v = 100, N_p ≥ 20. The paper's "at most one projectile grain reflected" is a bound over
    // its runs, not one run's count (rule K's second case; row 28b is the first): a run holds it
    // within the bound's own noise, 2√max(1, 1) = 2, i.e. ≤ 3 per run; Y > 100 holds as stated.
    {
        let mut c = row(
            "27",
            "at v = 100 m/s, N_p ≥ 20: ≤ 1 projectile grain reflected (a count: ≤ 1 + 2√1 per run) and Y > 100 in every run",
            "v = 100 m/s, N_p ≥ 20",
            "≤ 1 reflected; Y > 100 [P §4.1]",
            "K",
        );
        let runs: Vec<&Done> = d.done.iter().filter(|x| same_v(x.row.v_m_s, 100.0) && x.row.np >= 20).collect();
        if runs.is_empty() {
            c.ours = "not yet run (no finished cell with v = 100 m/s and N_p ≥ 20)".into();
        } else {
            let max_refl = runs.iter().filter_map(|x| x.row.from_projectile).fold(0.0, f64::max);
            let min_y = runs.iter().filter_map(|x| x.row.ejecta_yield).fold(f64::INFINITY, f64::min);
            c.ours = format!("at most {max_refl} reflected, Y ≥ {min_y} ({})", plural(runs.len(), "run"));
            c.verdict = Verdict::of((max_refl <= 1.0 || within_counting_noise(max_refl, 1.0)) && min_y > 100.0);
        }
        out.push(c);
    }
    // 28. N_p = 5, v = 100.
    let c5 = [(5u32, 100.0)];
    out.push(d.per_cell("28a", "yield Y", &c5, 69.0, 0.0, "69 [P §4.1]", Unit::Plain, |x| x.row.ejecta_yield));
    {
        let mut c = d.per_cell("28b", "reflected projectile grains", &c5, 3.0, 0.0, "3 [P §4.1]", Unit::Plain, |x| {
            x.row.from_projectile
        });
        if let Some(m) = c.value {
            // The paper's 3 is one run's count: judged with both counts' noise (rule K).
            let runs = d.done.iter().filter(|x| x.row.np == 5 && same_v(x.row.v_m_s, 100.0) && x.row.from_projectile.is_some()).count();
            c.rule = "K";
            c.verdict = Verdict::of(counts_agree(m, runs, 3.0));
        }
        out.push(c);
    }
    // 29. N_p = 1, v = 100.
    {
        let mut c = row(
            "29",
            "single grain: projectile reflected, no target grain ejected (every run)",
            &cell_name(1, 100.0),
            "reflected; no target grain ejected [P §4.1]",
            "Q",
        );
        let runs = d.cell(1, 100.0);
        if runs.is_empty() {
            c.ours = d.not_run(&[(1, 100.0)]);
        } else {
            let ok = runs.iter().all(|x| x.row.from_projectile == Some(1.0) && x.row.from_target == Some(0.0));
            let desc: Vec<String> = runs
                .iter()
                .map(|x| {
                    format!(
                        "{} reflected, {} target",
                        x.row.from_projectile.map_or("?".into(), |v| v.to_string()),
                        x.row.from_target.map_or("?".into(), |v| v.to_string())
                    )
                })
                .collect();
            c.ours = desc.join("; ");
            c.verdict = Verdict::of(ok);
        }
        out.push(c);
    }
    // 30, 31. Table 1.
    for (id, (cell, paper)) in ["30", "31"].into_iter().zip(TABLE1) {
        let text = paper.iter().map(|(s, n)| format!("n = {s}: {n}")).collect::<Vec<_>>().join("; ");
        let total: f64 = paper.iter().map(|(s, n)| *s as f64 * n).sum();
        let mut c = row(
            id,
            "ejecta clusters (Table 1)",
            &cell_name(cell.0, cell.1),
            &format!("{text} ({total} grains) [P Table 1]"),
            "K",
        );
        let runs = d.cell(cell.0, cell.1);
        if runs.is_empty() {
            c.ours = d.not_run(&[cell]);
        } else {
            let (v, t) = table1_verdict(&runs, paper);
            c.ours = t;
            c.verdict = v;
        }
        out.push(c);
    }
}

/// Where a projectile of N_p grains ejects as many grains as it brings, Y = N_p: the boundary
/// between growth and erosion of the target, the thin line of [P Fig. 9b], which the paper puts
/// at "approximately 25 m/s" for N_p ≳ 10 [P §4.1, §5].
#[derive(Debug, Clone, Copy, PartialEq)]
enum GrowthBoundary {
    /// Y ≥ N_p already at the slowest speed run.
    Below(f64),
    /// Y/N_p rises through 1 here.
    At(f64),
    /// Y < N_p up to the fastest speed run.
    Above(f64),
}

/// The growth boundary of one N_p from its cell means `(v, mean Y)`, sorted by v: the first rise
/// of Y/N_p through 1 between adjacent speeds, interpolated linearly in ln Y against ln v (the
/// local form of Eq. 11's power law), or in Y against v where the slower cell ejected nothing.
fn growth_boundary(np: f64, cells: &[(f64, f64)]) -> Option<GrowthBoundary> {
    let (first, last) = (cells.first()?, cells.last()?);
    if first.1 >= np {
        return Some(GrowthBoundary::Below(first.0));
    }
    for w in cells.windows(2) {
        let ((v0, y0), (v1, y1)) = (w[0], w[1]);
        if y0 < np && y1 >= np {
            let v = if y0 > 0.0 {
                v0 * ((v1 / v0).ln() * (np / y0).ln() / (y1 / y0).ln()).exp()
            } else {
                v0 + (v1 - v0) * np / y1
            };
            return Some(GrowthBoundary::At(v));
        }
    }
    Some(GrowthBoundary::Above(last.0))
}

/// Row 26's growth boundary of every N_p ≥ 10 with finished cells, from the cell means of Y
/// over every speed: "19 m/s (N_p = 10), 25 (20), > 50 (200)".
fn growth_boundaries(d: &Data) -> Vec<String> {
    let mut by_np: BTreeMap<i64, BTreeMap<u64, Vec<f64>>> = BTreeMap::new();
    for x in d.done.iter().filter(|x| x.row.np >= 10) {
        if let Some(y) = x.row.ejecta_yield {
            by_np.entry(x.row.np).or_default().entry(x.row.v_m_s.to_bits()).or_default().push(y);
        }
    }
    let mut first = true;
    by_np
        .into_iter()
        .filter_map(|(np, by_v)| {
            let mut cells: Vec<(f64, f64)> =
                by_v.into_iter().filter_map(|(v, ys)| Some((f64::from_bits(v), Estimate::of(&ys)?.mean))).collect();
            cells.sort_by(|a, b| a.0.total_cmp(&b.0));
            let boundary = growth_boundary(np as f64, &cells)?;
            let unit = if std::mem::take(&mut first) { " m/s" } else { "" };
            let at = match boundary {
                GrowthBoundary::Below(v) => format!("< {}{unit}", short(v, 3)),
                GrowthBoundary::At(v) => format!("≈ {}{unit}", short(v, 2)),
                GrowthBoundary::Above(v) => format!("> {}{unit}", short(v, 3)),
            };
            Some(format!("{at} (N_p = {np})"))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{GrowthBoundary, growth_boundary};

    /// The boundary of a power law Y = c v² crosses N_p where c v² = N_p, exactly in ln–ln;
    /// a slower cell without ejecta interpolates linearly; no crossing is bounded by the grid.
    #[test]
    fn the_growth_boundary_is_where_the_yield_reaches_the_projectile() {
        let law = |v: f64| 0.04 * v * v;
        let cells: Vec<(f64, f64)> = [5.0, 10.0, 25.0, 50.0].iter().map(|&v| (v, law(v))).collect();
        let GrowthBoundary::At(v) = growth_boundary(20.0, &cells).unwrap() else { panic!() };
        assert!((v - (20.0f64 / 0.04).sqrt()).abs() < 1e-9, "{v}");
        assert_eq!(growth_boundary(0.5, &cells), Some(GrowthBoundary::Below(5.0)));
        assert_eq!(growth_boundary(500.0, &cells), Some(GrowthBoundary::Above(50.0)));
        assert_eq!(growth_boundary(10.0, &[(5.0, 0.0), (10.0, 20.0)]), Some(GrowthBoundary::At(7.5)));
        assert_eq!(growth_boundary(10.0, &[]), None);
    }
}
