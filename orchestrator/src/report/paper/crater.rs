//! Rows 14–22 of physics.md §10: the crater — the power laws of its volume and depth (Eqs. 7, 8,
//! 10) and its shape (aspect ratio, radius, the ellipsoid volume) [P §3.2, §3.3].

use super::{Comparison, Data, Done, EXEMPLARY, SINGLE_RUN_SCATTER, Scatter, Unit, Verdict, cell_name, impacts, plural, row, show};
use crate::identity::GRAIN_RADIUS_M;
use crate::report::stats::{Estimate, sig};
use crate::store::FitRow;
use std::collections::BTreeMap;

/// d/r of a run whose crater is resolved; a dent in the rough surface has no shape to compare
/// ([`crate::fit::crater_resolved`]).
fn aspect_ratio(x: &Done) -> Option<f64> {
    x.row.aspect_ratio.filter(|_| x.row.crater_resolved())
}

/// Rows 14–22, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
    let ex = [EXEMPLARY];
    let small = d.small();
    let large = d.large();
    let joint_small = format!("joint {small}");
    let joint_large = format!("joint {large}");
    let n_done = d.done.len();
    // 14. V vs E_tot (Eq. 7).
    d.exponents(
        &[
            ("14a", "V ∝ E_tot^ν (Eq. 7)", "ν, N_p < split", ("volume", "energy", &small), 0.5, "1/2 (N_p < 100) [P Eq. 7, Fig. 5a]"),
            ("14b", "V ∝ E_tot^ν (Eq. 7)", "ν, N_p ≥ split", ("volume", "energy", &large), 2.0 / 3.0, "2/3 (N_p ≥ 100) [P Eq. 7]"),
        ],
        out,
    );
    {
        let mut c = row(
            "14c",
            "V ∝ E_tot^ν (Eq. 7): ν = 1 excluded",
            "fits `volume` against `energy`, both regimes",
            "excludes ν = 1 [P §3.2]",
            "Q",
        );
        let fits: Vec<&FitRow> = [&small, &large].iter().filter_map(|r| d.fit("volume", "energy", r)).collect();
        let with_ci: Vec<(f64, f64, &str)> =
            fits.iter().filter_map(|f| Some((f.ci_lo?, f.ci_hi?, f.regime.as_str()))).collect();
        if with_ci.is_empty() {
            c.ours = if fits.is_empty() {
                "not yet run (no `volume` against `energy` fit per regime)".into()
            } else {
                "not measured yet (no interval)".into()
            };
        } else {
            c.ours =
                with_ci.iter().map(|(lo, hi, r)| format!("{r}: [{lo:.3}, {hi:.3}]")).collect::<Vec<_>>().join("; ");
            c.verdict = Verdict::of(with_ci.iter().all(|(lo, hi, _)| !(*lo <= 1.0 && 1.0 <= *hi)));
        }
        out.push(c);
    }
    // 15. V ∝ v^α N_p^β (Eq. 8).
    // 16. d ∝ v^α′ N_p^β′ (Eq. 10).
    d.exponents(
        &[
            ("15a", "V ∝ v^α N_p^β (Eq. 8)", "α, N_p < split", ("volume", "v", &joint_small), 1.0, "1 (small N_p) [P Eq. 8, Fig. 5b]"),
            ("15b", "V ∝ v^α N_p^β (Eq. 8)", "α, N_p ≥ split", ("volume", "v", &joint_large), 4.0 / 3.0, "4/3 (large N_p) [P Eq. 8]"),
            ("15c", "V ∝ v^α N_p^β (Eq. 8)", "β, all runs", ("volume", "np", "joint"), 2.0 / 3.0, "2/3 (→ 1 for large, slow projectiles) [P Eq. 8, Fig. 5c]"),
            ("16a", "d ∝ v^α′ N_p^β′ (Eq. 10)", "α′, N_p < split", ("depth", "v", &joint_small), 1.0 / 3.0, "1/3 (N_p < 100) [P Eq. 10, Fig. 6]"),
            ("16b", "d ∝ v^α′ N_p^β′ (Eq. 10)", "α′, N_p ≥ split", ("depth", "v", &joint_large), 4.0 / 9.0, "4/9 (N_p ≥ 100) [P Eq. 10]"),
            ("16c", "d ∝ v^α′ N_p^β′ (Eq. 10)", "β′, all runs", ("depth", "np", "joint"), 1.0 / 3.0, "1/3 [P Eq. 10]"),
        ],
        out,
    );
    // 17. Aspect ratio, exemplary.
    out.push(d.per_cell_with(
        "17",
        "aspect ratio d/r",
        &ex,
        (1.62, 0.162, "1.62 (±10 %, physics.md §10) [P §3.3]"),
        Unit::Plain,
        Scatter::PooledGeometry,
        aspect_ratio,
    ));
    // 18. Maximum aspect ratio over the cells.
    {
        let mut c = row(
            "18",
            "maximum aspect ratio (largest cell mean; band ±15 %)",
            "all cells",
            "≈ 1.6 [P §3.3, Fig. 6c]",
            "T",
        );
        let mut cells: BTreeMap<(i64, u64), Vec<f64>> = BTreeMap::new();
        for x in &d.done {
            if let Some(a) = aspect_ratio(x) {
                cells.entry((x.row.np, x.row.v_m_s.to_bits())).or_default().push(a);
            }
        }
        let largest = |keep: &dyn Fn(i64, f64) -> bool| {
            cells
                .iter()
                .filter(|((np, v), _)| keep(*np, f64::from_bits(*v)))
                .filter_map(|(k, v)| Some((*k, Estimate::of(v)?.mean)))
                .max_by(|a, b| a.1.total_cmp(&b.1))
        };
        match largest(&|_, _| true) {
            None => c.ours = "not yet run (no finished job)".into(),
            Some(((np, v), m)) => {
                c.value = Some(m);
                c.ours = format!(
                    "{} at {} (over {})",
                    sig(m, 3),
                    cell_name(np as u32, f64::from_bits(v)),
                    plural(cells.len(), "cell")
                );
                // The paper studied the aspect ratio of N_p = 100–500 only "for small impact
                // velocities" [P §3.3] (its rows 19a, 19b: 10 and 25 m/s); its largest 1.6 is
                // over the cells it studied. The verdict keeps every cell; the text adds those.
                let studied = |np: i64, v: f64| np < 100 || v <= 25.0;
                if let Some(((np, v), m)) = largest(&studied).filter(|_| cells.keys().any(|(np, v)| !studied(*np, f64::from_bits(*v)))) {
                    c.ours += &format!(
                        "; {} at {} over the cells whose aspect ratio the paper studied (N_p < 100; N_p = 100–500 at v ≤ 25 m/s)",
                        sig(m, 3),
                        cell_name(np as u32, f64::from_bits(v))
                    );
                }
                c.verdict = Verdict::of((m - 1.6).abs() <= 0.24);
            }
        }
        out.push(c);
    }
    // 19. d/r of large, slow projectiles.
    let large_np: Vec<u32> = [100, 150, 200, 300, 500].into_iter().collect();
    for (id, v, p) in [("19a", 10.0, 0.8), ("19b", 25.0, 1.6)] {
        let mut cells: Vec<(u32, f64)> =
            large_np.iter().filter(|&&np| !d.cell(np, v).is_empty()).map(|&np| (np, v)).collect();
        if cells.is_empty() {
            cells = large_np.iter().map(|&np| (np, v)).collect();
        }
        let mut c = d.per_cell(
            id,
            "d/r of large, slow projectiles (N_p = 100–500, pooled)",
            &cells,
            p,
            0.0,
            &format!("≈ {p} at v = {v} m/s [P §3.3]"),
            Unit::Plain,
            aspect_ratio,
        );
        if c.verdict == Verdict::NotMeasured {
            c.conditions = format!("N_p = 100–500, v = {v} m/s");
            c.ours = format!("not yet run (no finished cell with N_p = 100–500 at v = {v} m/s)");
        }
        out.push(c);
    }
    // 20. Crater shape: 20a the paper's hemispheric example, 20b its deep craters.
    {
        let (np, v) = (10u32, 25.0);
        let mut c = row(
            "20a",
            "crater shape: hemispheric or shallow: d/r ≤ 1.15 (1 + the 15 % scatter)",
            &cell_name(np, v),
            "hemispheric (N_p = 10, v = 25) [P §3.3, Fig. 7]",
            "Q",
        );
        let runs = d.cell(np, v);
        match (runs.is_empty(), Estimate::of(&runs.iter().filter_map(|x| aspect_ratio(x)).collect::<Vec<_>>())) {
            (true, _) => c.ours = d.not_run(&[(np, v)]),
            (false, None) => c.ours = "not measured yet (no aspect ratio)".into(),
            (false, Some(e)) => {
                c.value = Some(e.mean);
                c.ours = format!("d/r = {} ({})", show(&e, Unit::Plain), impacts(e.n));
                c.verdict = Verdict::of(e.mean <= 1.0 + SINGLE_RUN_SCATTER);
            }
        }
        out.push(c);
        out.push(deep_craters(d));
    }
    // 21. Radius at small E: the cell of smallest E_tot among the resolved craters (a smaller
    // impact that left no resolved crater has no radius to converge). "A few grain radii" is read
    // as at most 5 R, and like row 20a's bound it allows the paper's 15 % single-run scatter
    // [P §2.2]: one run's r of 5.01 R is no evidence against a bound of 5 R.
    {
        let mut c = row(
            "21",
            "radius at small E_tot: r ≤ 5.75 R (\"a few grain radii\": 5 R, + the 15 % scatter)",
            "the cell of smallest E_tot with a resolved crater",
            "converges to a few grain radii [P §3.3]",
            "Q",
        );
        let energy = |x: &&Done| x.row.impact_energy_j.unwrap_or(0.0);
        let smallest =
            d.done.iter().filter(|x| x.row.impact_energy_j.is_some() && x.row.crater_resolved()).min_by(|a, b| energy(a).total_cmp(&energy(b)));
        match smallest {
            None if n_done == 0 => c.ours = "not yet run (no finished job)".into(),
            None => c.ours = "not measured yet (no resolved crater)".into(),
            Some(s) => {
                let runs = d.cell(s.row.np as u32, s.row.v_m_s);
                let e = Estimate::of(&runs.iter().filter(|x| x.row.crater_resolved()).filter_map(|x| x.row.radius_m).collect::<Vec<_>>());
                if let Some(e) = e {
                    c.conditions = format!(
                        "{} (E_tot = {} J)",
                        cell_name(s.row.np as u32, s.row.v_m_s),
                        sig(s.row.impact_energy_j.unwrap_or(0.0), 3)
                    );
                    c.value = Some(e.mean);
                    c.ours = format!("r = {} R ({})", sig(e.mean / GRAIN_RADIUS_M, 3), impacts(e.n));
                    let below = d.done.iter().filter(|x| x.row.impact_energy_j.is_some() && energy(x) < energy(&s) && !x.row.crater_resolved()).count();
                    if below > 0 {
                        c.ours += &format!("; {} of smaller E_tot left no resolved crater", plural(below, "run"));
                    }
                    c.verdict = Verdict::of(e.mean <= 5.0 * (1.0 + SINGLE_RUN_SCATTER) * GRAIN_RADIUS_M);
                }
            }
        }
        out.push(c);
    }
    // 22. V vs ellipsoid.
    {
        let mut c = row(
            "22",
            "V / ((2π/3) r² d): median within [0.85, 1.15] for craters V > 2000 Ω",
            "all runs with V > 2000 Ω",
            "V ≈ (2π/3) r² d, except small, irregular craters [P §3.3]",
            "Q",
        );
        let mut ratios: Vec<f64> = d
            .done
            .iter()
            .filter(|x| x.row.crater_resolved() && x.row.volume_m3.is_some_and(|v| v > 2000.0 * x.omega_m3()))
            .filter_map(|x| Some(x.row.volume_m3? / x.row.ellipsoid_volume_m3.filter(|e| *e > 0.0)?))
            .collect();
        ratios.sort_by(f64::total_cmp);
        if ratios.is_empty() {
            c.ours = if n_done == 0 {
                "not yet run (no finished job)".into()
            } else {
                "not yet run (no crater larger than 2000 Ω)".into()
            };
        } else {
            let med = ratios[ratios.len() / 2];
            c.value = Some(med);
            c.ours = format!(
                "median {} (range {}–{}, {})",
                sig(med, 3),
                sig(ratios[0], 3),
                sig(ratios[ratios.len() - 1], 3),
                plural(ratios.len(), "run")
            );
            c.verdict = Verdict::of((0.85..=1.15).contains(&med));
        }
        out.push(c);
    }
}

/// The cells of row 20b: the largest, fastest projectiles whose aspect ratio the paper studied.
/// Its d/r covers N_p < 100 at every speed and N_p = 100–500 only at v ≤ 25 m/s [P §3.3] (the
/// reading of row 18), so "large and fast" there means N_p = 30–50 at v ≥ 100 m/s. (Before
/// 2026-12-25 the row read N_p = 500 at 200 m/s, a cell the paper's d/r leaves out and whose
/// crater reaches the bottom of the 70.7 µm bed, as N_p = 500 at 150 m/s does: box-limited, so
/// never measured.)
pub(super) const DEEP_CELLS: [(u32, f64); 6] = [(30, 100.0), (30, 150.0), (30, 200.0), (50, 100.0), (50, 150.0), (50, 200.0)];

/// Row 20b: deep craters (d > r) "for both large and fast projectiles" [P §3.3]: the cell mean
/// of d/r above 1 in every cell of [`DEEP_CELLS`] the study runs.
fn deep_craters(d: &Data) -> Comparison {
    let mut c = row(
        "20b",
        "crater shape: deep for large, fast projectiles: d/r > 1 in every cell",
        "N_p = 30–50, v = 100–200 m/s (the largest, fastest whose d/r the paper studied)",
        "deep (d > r) for large or fast projectiles [P §3.3]",
        "Q",
    );
    let in_grid: Vec<(u32, f64)> = DEEP_CELLS.iter().copied().filter(|&(np, v)| d.planned(np, v).next().is_some()).collect();
    let means: Vec<((u32, f64), f64)> = in_grid
        .iter()
        .filter_map(|&(np, v)| Some(((np, v), Estimate::of(&d.cell(np, v).iter().filter_map(|x| aspect_ratio(x)).collect::<Vec<_>>())?.mean)))
        .collect();
    if in_grid.is_empty() {
        c.ours = d.not_run(&DEEP_CELLS);
        return c;
    }
    let Some(&(lowest_cell, lowest)) = means.iter().min_by(|a, b| a.1.total_cmp(&b.1)) else {
        let waiting: Vec<(u32, f64)> = in_grid.iter().copied().filter(|k| d.cell(k.0, k.1).is_empty()).collect();
        c.ours = if waiting.is_empty() { "not measured yet (no resolved crater in these cells)".into() } else { d.not_run(&waiting) };
        return c;
    };
    let without = |k: &(u32, f64)| !means.iter().any(|(m, _)| m == k);
    let pending: Vec<(u32, f64)> = in_grid.iter().copied().filter(|k| without(k) && d.cell(k.0, k.1).is_empty()).collect();
    let unresolved: Vec<String> = in_grid.iter().filter(|k| without(k) && !d.cell(k.0, k.1).is_empty()).map(|k| cell_name(k.0, k.1)).collect();
    let list = means.iter().map(|((np, v), m)| format!("{} ({np}, {v})", sig(*m, 3))).collect::<Vec<_>>().join(", ");
    c.value = Some(lowest);
    c.ours = format!(
        "smallest d/r {} at {} over {} (d/r (N_p, v): {list}){}{}",
        sig(lowest, 3),
        cell_name(lowest_cell.0, lowest_cell.1),
        plural(means.len(), "cell"),
        if unresolved.is_empty() { String::new() } else { format!("; no resolved crater at {}", unresolved.join(", ")) },
        if pending.is_empty() { String::new() } else { format!("; {}", d.not_run(&pending)) }
    );
    c.verdict = Verdict::of(lowest > 1.0);
    c
}
