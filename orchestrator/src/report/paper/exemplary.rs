//! Rows 6 and 8–11 of physics.md §10: the exemplary impact (N_p = 50, v = 150 m/s) — its yield,
//! the crater's depth and the compaction of the bed below and around it [P §3.1]; rows 7, 12
//! and 13 (its time-resolved rows) come from `timeline`.

use super::{Comparison, Data, Done, EXEMPLARY, Unit, cell_name, compaction, impacts, judge_cell, not_measured, profile, row, show, timeline};
use crate::identity::GRAIN_RADIUS_M;
use crate::report::stats::{Estimate, short};
use serde_json::Value;

/// Rows 6–13, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
    let ex = [EXEMPLARY];
    // 6. Yield, exemplary.
    out.push(d.per_cell(
        "6",
        "ejection yield Y",
        &ex,
        291.0,
        0.15 * 291.0,
        "291 (±15 %, physics.md §10) [P §3.1]",
        Unit::Plain,
        |x| x.row.ejecta_yield,
    ));
    // 7. Timeline.
    out.push(timeline::timeline(d));
    // 8. Crater depth at 2 µs.
    {
        let mut c = row("8", "crater depth at 2 µs", &cell_name(50, 150.0), "≈ 20 µm [P §3.1]", "C");
        match d.exemplary_at(2e-6) {
            Err(why) => c.ours = why,
            Ok(runs) => match Estimate::of(&runs.iter().filter_map(|x| x.row.depth_m).collect::<Vec<_>>()) {
                None => c = not_measured(c, "the states at 2 µs report no depth"),
                Some(e) => {
                    c.value = Some(e.mean);
                    c.ours = format!("{} ({})", show(&e, Unit::Micron), impacts(e.n));
                    c.verdict = judge_cell(&e, 20e-6, 0.0);
                    (c.lo, c.hi) = e.ci95().unzip();
                }
            },
        }
        out.push(c);
    }
    // 9–11. Compaction of the column below the impact point and of the shell around the crater
    // (rule T: the paper's value within a stated band).
    for (id, quantity, paper_text, t_s, paper, band, unit, measure) in COMPACTION_ROWS {
        let c = row(id, quantity, &cell_name(50, 150.0), paper_text, "T");
        out.push(d.exemplary_profile(c, t_s, paper, band, unit, measure));
    }
    // The peak of one 1 µm bin carries the counting noise of its ~20 grains: said beside it.
    if let (Some(c9), Ok(runs)) = (out.iter_mut().find(|c| c.id == "9a"), d.exemplary_at(2e-6)) {
        if let Some((sigma, n)) = runs.iter().find_map(|x| column_peak_noise(x)) {
            c9.ours.push_str(&format!(
                "; counting noise of the peak bin ±{} points (1σ; {} grains in it before), and the highest of the column's bins is biased up by it",
                short(sigma * 100.0, 2),
                short(n, 2)
            ));
        }
    }
    // 12. Compaction-wave speed; 13. displacement pattern.
    out.push(timeline::wave_speed(d));
    out.push(timeline::displacement(d));
}

/// A compaction row of the exemplary impact: (row id, quantity, the paper's text, time of the
/// state (s), the paper's value, the band around it, unit, the measure of a run).
type CompactionRow = (&'static str, &'static str, &'static str, f64, f64, f64, Unit, fn(&Done) -> Option<f64>);

/// Rows 9–11 [P §3.1, Fig. 3].
const COMPACTION_ROWS: [CompactionRow; 5] = [
    ("9a", "column compaction at 2 µs: peak below the crater floor (band ±5 points)", "≈ +20 % [P §3.1, Fig. 3a]", 2e-6, 0.20, 0.05, Unit::Percent, |x| column_compaction(x).map(|c| c.0)),
    ("9b", "column compaction at 2 µs: layer thickness (≥ half the peak; band 10–15 µm)", "10–15 µm [P §3.1]", 2e-6, 12.5e-6, 2.5e-6, Unit::Micron, |x| column_compaction(x).map(|c| c.1)),
    ("10a", "compaction at 20 µs: peak in the wall below the crater floor (band ±5 points)", "≈ +10 % [P §3.1, Fig. 3a]", 20e-6, 0.10, 0.05, Unit::Percent, |x| column_compaction(x).map(|c| c.0)),
    ("10b", "compaction at 20 µs: affected zone (deepest bin ≥ +2 %; band ±15 %)", "down to 60 µm depth [P §3.1]", 20e-6, 60e-6, 9e-6, Unit::Micron, |x| column_compaction(x).map(|c| c.2)),
    ("11", "shell compaction peak at 2 µs (band ±5 points)", "≈ +25 % [P §3.1, Fig. 3b]", 2e-6, 0.25, 0.05, Unit::Percent, shell_peak),
];

/// (peak compaction below the crater floor, width of the layer at ≥ half the peak around it,
/// deepest bottom of a bin compacted by ≥ 2 %) of a run's column profile.
fn column_compaction(d: &Done) -> Option<(f64, f64, f64)> {
    let bins = profile(d, "column_profile");
    let floor = d.row.depth_m.unwrap_or(0.0);
    let below: Vec<(usize, f64)> =
        bins.iter().enumerate().filter(|(_, b)| b.0 >= floor).filter_map(|(i, b)| Some((i, compaction(b)?))).collect();
    let &(ipk, peak) = below.iter().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let half = 0.5 * peak;
    let (mut a, mut b) = (ipk, ipk);
    while a > 0 && compaction(&bins[a - 1]).is_some_and(|c| c >= half) && bins[a - 1].0 >= floor {
        a -= 1;
    }
    while b + 1 < bins.len() && compaction(&bins[b + 1]).is_some_and(|c| c >= half) {
        b += 1;
    }
    let width = bins[b].1 - bins[a].0;
    let deepest = bins.iter().filter(|x| compaction(x).is_some_and(|c| c >= 0.02)).map(|x| x.1).fold(0.0, f64::max);
    Some((peak, width, deepest))
}

/// Counting noise of the column peak of [`column_compaction`]: one standard deviation of
/// F/I − 1 in the peak bin from the grains it holds before (N_i) and after (N_f),
/// (1 + c)·√(1/N_i + 1/N_f), with N = filling × column area × bin height / grain volume
/// (Poisson counts: the bins of a 10 µm column 1 µm high hold about twenty grains). (σ, N_i).
pub(super) fn column_peak_noise(d: &Done) -> Option<(f64, f64)> {
    let bins = profile(d, "column_profile");
    let floor = d.row.depth_m.unwrap_or(0.0);
    let width = d.result.pointer("/analysis/structure/column_width_m").and_then(Value::as_f64)?;
    let b = bins.iter().filter(|b| b.0 >= floor && b.2 > 0.0).max_by(|a, b| (a.3 / a.2).total_cmp(&(b.3 / b.2)))?;
    let grain = 4.0 / 3.0 * std::f64::consts::PI * GRAIN_RADIUS_M.powi(3);
    let count = |filling: f64| filling * width * width * (b.1 - b.0) / grain;
    let (n_i, n_f) = (count(b.2), count(b.3));
    (n_i > 0.0 && n_f > 0.0).then(|| (b.3 / b.2 * (1.0 / n_i + 1.0 / n_f).sqrt(), n_i))
}

/// Peak compaction over the shells of a run.
fn shell_peak(d: &Done) -> Option<f64> {
    profile(d, "shell_profile").iter().filter_map(compaction).max_by(f64::total_cmp)
}
