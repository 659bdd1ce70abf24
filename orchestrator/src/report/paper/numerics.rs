//! Rows 37–39 of physics.md §10: how far the numbers can be trusted — longer runs, shifted impact
//! points and the ejection height of the yield [P §2.2, §4.1].

use super::{Comparison, Data, Done, Unit, Verdict, not_measured, plural, row, show};
use crate::report::stats::{Estimate, short, sig};
use std::collections::BTreeMap;

/// Rows 37–39, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
    // 37. Longer runs.
    out.extend(longer_runs(d));
    // 38. Shifted impact points.
    out.extend(shift_scatter(d));
    // 39. The ejection height.
    out.push(cut_sensitivity(d));
}

/// (largest |Y(c)/Y(3.5 µm) − 1| over the heights, the (height, Y) pairs, Y(3.5 µm)).
type CutChanges = (f64, Vec<(f64, f64)>, f64);

/// [`CutChanges`] of `ejecta.yield_by_cut` of a run with Y(3.5 µm) ≥ 20, counted against the
/// same surface as its Y (the lab frame's counts where recorded: [`crate::frame::cut_yields`]).
fn cut_changes(x: &Done) -> Option<CutChanges> {
    let list = crate::frame::cut_yields(&x.result)?;
    let by: Vec<(f64, f64)> = list.iter().filter_map(|e| Some((e.get("cut_m")?.as_f64()?, e.get("yield")?.as_f64()?))).collect();
    let &(_, y0) = by.iter().find(|(c, _)| (c - 3.5e-6).abs() < 1e-12)?;
    if y0 < 20.0 {
        return None;
    }
    let worst = by.iter().map(|(_, y)| (y / y0 - 1.0).abs()).fold(0.0, f64::max);
    Some((worst, by, y0))
}

/// Row 39: how much the yield changes when the ejection height moves from 3.5 µm to 3 µm or to
/// 5, 7 or 10 µm (`ejecta.yield_by_cut`): per run the largest |Y(c)/Y(3.5 µm) − 1|, then the
/// mean over the runs with Y ≥ 20 (fewer ejecta make a relative change meaningless). Rule F:
/// agrees if that mean is at most twice the paper's 5 %.
pub(super) fn cut_sensitivity(d: &Data) -> Comparison {
    let c = row("39", "yield-cutoff sensitivity (ejection height 3 µm or 5–10 µm instead of 3.5 µm)", "all", "≤ 5 % [P §4.1]", "F");
    let mut changes: Vec<f64> = Vec::new();
    let mut per_cut: std::collections::BTreeMap<i64, Vec<f64>> = std::collections::BTreeMap::new();
    // Counts against the bed's shifted surface measure another cut: left out, and said.
    let in_bed = |x: &Done| crate::frame::lists_in_bed(&x.result);
    let mut left_out = 0;
    for x in &d.done {
        let Some((worst, by, y0)) = cut_changes(x) else { continue };
        if in_bed(x) {
            left_out += 1;
            continue;
        }
        changes.push(worst);
        for &(c, y) in by.iter().filter(|(c, _)| (c - 3.5e-6).abs() >= 1e-12) {
            per_cut.entry((c * 1e9).round() as i64).or_default().push(y / y0 - 1.0);
        }
    }
    // The same measure on the exemplary impact at 20 µs and on its longest run (a snapshot run
    // beyond 20 µs): whether the sensitivity is the slow ejecta still rising at 20 µs. Both
    // states of one impact, the one the snapshots replay.
    let states = super::timeline::series(d);
    let at = |pick: &dyn Fn(f64) -> bool| {
        states.iter().rev().filter(|(t, _)| pick(*t)).find_map(|(t, x)| Some((*t, cut_changes(x)?.0, in_bed(x))))
    };
    let frame = |bed: bool| if bed { " (counted in the bed's frame: the run predates the fixed frame's counts)" } else { "" };
    let later = match (at(&|t| (t - 20e-6).abs() <= 0.4e-6), at(&|t| t > 30e-6)) {
        (Some((_, w20, bed20)), Some((t, wl, bedl))) => format!(
            "; the exemplary impact run on to {} µs: largest change {} %{} there against {} %{} at 20 µs",
            short(t * 1e6, 3),
            short(wl * 100.0, 2),
            frame(bedl),
            short(w20 * 100.0, 2),
            frame(bed20)
        ),
        _ => String::new(),
    };
    let Some(e) = Estimate::of(&changes) else {
        return not_measured(c, "no finished run with Y ≥ 20 carries `ejecta.yield_by_cut` (engines before 2026-12-14 do not write it)");
    };
    // The mean signed change at each other height: which way the count moves, and where.
    let by_cut = per_cut
        .iter()
        .filter_map(|(nm, v)| {
            let m = Estimate::of(v)?.mean * 100.0;
            Some(format!("{} µm {}{} %", short(*nm as f64 * 1e-3, 2), if m >= 0.0 { "+" } else { "" }, short(m, 2)))
        })
        .collect::<Vec<_>>()
        .join(", ");
    Comparison {
        ours: format!(
            "{} (mean over {} of the largest change per run; mean change at {by_cut}){}{}{later}",
            show(&e, Unit::Percent),
            plural(e.n, "run"),
            if e.n < 5 { "; few runs so far" } else { "" },
            match left_out {
                0 => String::new(),
                n => format!("; {} whose counts are the bed frame's left out", plural(n, "run")),
            }
        ),
        verdict: Verdict::of(e.mean <= 0.10),
        value: Some(e.mean),
        ..c
    }
}

/// Row 37: the same impact (same parameters and engine arguments) run for different lengths of
/// at least the paper's 4e5 steps: grid impacts and snapshot runs alike (e.g. `[[snapshots]]` at
/// 20 and 50 µs without fast mode); per impact the shortest such run against the longest.
pub(super) fn longer_runs(d: &Data) -> Vec<Comparison> {
    let mut groups: BTreeMap<String, Vec<&Done>> = BTreeMap::new();
    for x in d.done.iter().chain(&d.snapshots).filter(|x| x.row.steps >= 400_000) {
        if let Some(p) = &x.params {
            let key = format!(
                "{:?}|{}|{:x}|{:x}|{:x}|{}|{:x}|{:?}",
                p.target,
                p.np,
                p.v_m_s.to_bits(),
                p.shift_x_m.to_bits(),
                p.shift_y_m.to_bits(),
                p.seed,
                p.dt_s.to_bits(),
                p.extra_args
            );
            groups.entry(key).or_default().push(x);
        }
    }
    let pairs: Vec<(&Done, &Done)> = groups
        .values()
        .filter_map(|g| {
            let short = g.iter().min_by_key(|x| x.row.steps)?;
            let long = g.iter().max_by_key(|x| x.row.steps)?;
            (long.row.steps > short.row.steps).then_some((*short, *long))
        })
        .collect();
    let rel = |a: Option<f64>, b: Option<f64>| -> Option<f64> {
        let (a, b) = (a?, b?);
        (a.abs() > 0.0).then(|| ((b - a) / a).abs())
    };
    type Change = Box<dyn Fn(&Done, &Done) -> Option<f64>>;
    let items: [(&str, &str, f64, &str, Change); 3] = [
        (
            "37a",
            "crater extensions (d, r)",
            0.08,
            "< 8 %",
            Box::new(move |s: &Done, l: &Done| {
                Some(rel(s.row.depth_m, l.row.depth_m)?.max(rel(s.row.radius_m, l.row.radius_m)?))
            }),
        ),
        (
            "37b",
            "crater volume",
            0.02,
            "< 2 %",
            Box::new(move |s: &Done, l: &Done| rel(s.row.volume_m3, l.row.volume_m3)),
        ),
        (
            "37c",
            "yield",
            0.05,
            "≈ 5 %",
            Box::new(move |s: &Done, l: &Done| rel(s.row.ejecta_yield, l.row.ejecta_yield)),
        ),
    ];
    items
        .into_iter()
        .map(|(id, what, p, text, get)| {
            let mut c = row(
                id,
                &format!("change with longer runs: {what}"),
                "the same impact run for different lengths",
                &format!("{text} (4e5 → 1e6 steps) [P §2.2]"),
                "F",
            );
            let changes: Vec<f64> = pairs.iter().filter_map(|(s, l)| get(s, l)).collect();
            match changes.iter().copied().fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x)))) {
                None => {
                    c.ours =
                        "not measured yet: needs the same impact run for two lengths (e.g. 4e5 and 1e6 steps)".into()
                }
                Some(m) => {
                    c.value = Some(m);
                    c.ours = format!("up to {} % ({})", sig(100.0 * m, 2), plural(changes.len(), "pair"));
                    c.verdict = Verdict::of(m <= 2.0 * p);
                }
            }
            c
        })
        .collect()
}

/// Row 38: the scatter over shifted impact points, pooled over the cells with several impacts:
/// s² = Σ_cells Σ_runs (x/x̄_cell − 1)² / Σ_cells (n_cell − 1), the relative variance of one run
/// about its cell's mean with every cell's own mean removed. Pooling the variances rather than
/// averaging each cell's s keeps the estimate unbiased where cells hold two or three impacts
/// (the mean of s from two values is 0.80 σ).
fn shift_scatter(d: &Data) -> Vec<Comparison> {
    type Get = Box<dyn Fn(&Done) -> Option<f64>>;
    let items: [(&str, &str, f64, &str, Get); 4] = [
        ("38a", "crater depth", 0.03, "extensions ≈ 3 %", Box::new(|x: &Done| x.row.depth_m)),
        ("38b", "crater radius", 0.03, "extensions ≈ 3 %", Box::new(|x: &Done| x.row.radius_m)),
        ("38c", "crater volume", 0.04, "volume 4 %", Box::new(|x: &Done| x.row.volume_m3)),
        ("38d", "yield", 0.15, "yield 15 %", Box::new(|x: &Done| x.row.ejecta_yield)),
    ];
    items
        .into_iter()
        .map(|(id, what, p, text, get)| {
            let mut c = row(
                id,
                &format!("scatter over shifted impact points: {what} (relative SD, pooled over cells)"),
                "cells with ≥ 2 impacts",
                &format!("{text} [P §2.2]"),
                "F",
            );
            match d.pooled_scatter(&*get) {
                None => c.ours = "not yet run (no cell with two or more finished impacts)".into(),
                Some(s) => {
                    c.value = Some(s.rel_sd);
                    c.ours = format!("{} % ({}, {} of freedom)", sig(100.0 * s.rel_sd, 2), plural(s.cells, "cell"), plural(s.dof, "degree"));
                    c.verdict = Verdict::of(s.rel_sd <= 2.0 * p);
                }
            }
            c
        })
        .collect()
}
