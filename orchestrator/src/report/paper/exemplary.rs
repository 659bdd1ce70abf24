//! Rows 6 and 8–11 of physics.md §10: the exemplary impact (N_p = 50, v = 150 m/s) — its yield,
//! the crater's depth and the compaction of the bed below and around it [P §3.1]; rows 7, 12
//! and 13 (its time-resolved rows) come from `timeline`.

use super::{Comparison, Data, Done, EXEMPLARY, Unit, cell_name, compactions, impacts, judge_cell, mean_filling, not_measured, profile, row, show, timeline};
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
    // The peak of the column's running mean carries the counting noise of its ~140 grains: said
    // beside it.
    if let (Some(c9), Ok(runs)) = (out.iter_mut().find(|c| c.id == "9a"), d.exemplary_at(2e-6)) {
        if let Some((sigma, n)) = runs.iter().find_map(|x| column_peak_noise(x)) {
            c9.ours.push_str(&format!(
                "; counting noise of the {} µm window at the peak ≈ ±{} points (1σ, Poisson on the {} grains in it after)",
                short(COLUMN_WINDOW_M * 1e6, 2),
                short(sigma * 100.0, 2),
                short(n, 3)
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
    ("9a", "column compaction at 2 µs: peak of the 5 µm running mean below the crater floor (band ±5 points)", "≈ +20 % [P §3.1, Fig. 3a]", 2e-6, 0.20, 0.05, Unit::Percent, |x| column_compaction(x).map(|c| c.0)),
    ("9b", "column compaction at 2 µs: layer thickness (≥ half the peak; band 10–15 µm)", "10–15 µm [P §3.1]", 2e-6, 12.5e-6, 2.5e-6, Unit::Micron, |x| column_compaction(x).map(|c| c.1)),
    ("10a", "compaction at 20 µs: peak of the 5 µm running mean in the wall below the crater floor (band ±5 points)", "≈ +10 % [P §3.1, Fig. 3a]", 20e-6, 0.10, 0.05, Unit::Percent, |x| column_compaction(x).map(|c| c.0)),
    ("10b", "compaction at 20 µs: affected zone (deepest bin of the running mean ≥ +2 %; band ±15 %)", "down to 60 µm depth [P §3.1]", 20e-6, 60e-6, 9e-6, Unit::Micron, |x| column_compaction(x).map(|c| c.2)),
    ("11", "shell compaction peak at 2 µs (band ±5 points)", "≈ +25 % [P §3.1, Fig. 3b]", 2e-6, 0.25, 0.05, Unit::Percent, shell_peak),
];

/// Window of the column profile's running mean (m). The paper reads its column [P Fig. 3a] as
/// "around 20 % [...] which extends around 10–15 µm in thickness", a level over a layer, not the
/// highest of its bins; the highest of 1 µm bins holding ~20 grains each is biased up by their
/// counting noise (±20–45 points), and one bin short of half a noisy peak ends the layer (row
/// 9b read 1 µm at 2 µs where the layer is 10 µm deep). 5 µm is the thickness of the paper's
/// shells [P Fig. 3b], its own averaging for the same profile.
const COLUMN_WINDOW_M: f64 = 5e-6;

/// One bin of a column profile: (lo, hi, filling before, filling after, compaction).
type ColumnBin = (f64, f64, f64, f64, f64);

/// The column profile of a run below its crater floor (bins whose top is at or below the depth
/// d).
fn column_below_floor(d: &Done) -> Vec<ColumnBin> {
    let (Some(mean), floor) = (mean_filling(d), d.row.depth_m.unwrap_or(0.0)) else { return Vec::new() };
    profile(d, "column_profile").iter().filter(|b| b.0 >= floor).map(|b| (b.0, b.1, b.2, b.3, (b.3 - b.2) / mean)).collect()
}

/// The bins of `bins` in the window of [`COLUMN_WINDOW_M`] centred on bin `k` (cut at the floor
/// and at the profile's end).
fn window(bins: &[ColumnBin], k: usize) -> impl Iterator<Item = &ColumnBin> {
    let centre = |b: &ColumnBin| 0.5 * (b.0 + b.1);
    let c = centre(&bins[k]);
    bins.iter().filter(move |o| (centre(o) - c).abs() < 0.5 * COLUMN_WINDOW_M)
}

/// A bin's running mean: (lo, hi, mean compaction over its window).
type MeanBin = (f64, f64, f64);

/// The running mean of the compaction of the column's bins below the crater floor
/// ([`column_below_floor`]), per bin, and the index of its peak.
fn running_mean(bins: &[ColumnBin]) -> Option<(Vec<MeanBin>, usize)> {
    let mean: Vec<MeanBin> = (0..bins.len())
        .map(|k| {
            let (sum, n) = window(bins, k).fold((0.0, 0usize), |(s, n), o| (s + o.4, n + 1));
            (bins[k].0, bins[k].1, sum / n as f64)
        })
        .collect();
    let peak = (0..mean.len()).max_by(|&a, &b| mean[a].2.total_cmp(&mean[b].2))?;
    Some((mean, peak))
}

/// (peak compaction of the running mean below the crater floor, width of the layer at ≥ half
/// the peak around it, deepest bottom of a bin whose running mean is compacted by ≥ 2 %) of a
/// run's column profile.
pub(super) fn column_compaction(d: &Done) -> Option<(f64, f64, f64)> {
    let (bins, ipk) = running_mean(&column_below_floor(d))?;
    let half = 0.5 * bins[ipk].2;
    let (mut a, mut b) = (ipk, ipk);
    while a > 0 && bins[a - 1].2 >= half {
        a -= 1;
    }
    while b + 1 < bins.len() && bins[b + 1].2 >= half {
        b += 1;
    }
    let deepest = bins.iter().filter(|x| x.2 >= 0.02).map(|x| x.1).fold(0.0, f64::max);
    Some((bins[ipk].2, bins[b].1 - bins[a].0, deepest))
}

/// Counting noise of the column peak of [`column_compaction`]: one standard deviation of the
/// peak window's relative filling after, (φ/φ̄)/√N, with N = φ × column area × window height /
/// grain volume its grains after (Poisson counts; the grains that did not move cancel in the
/// compaction, so this is the scale of those that moved in). (σ, N).
pub(super) fn column_peak_noise(d: &Done) -> Option<(f64, f64)> {
    let bins = column_below_floor(d);
    let (_, ipk) = running_mean(&bins)?;
    let width = d.result.pointer("/analysis/structure/column_width_m").and_then(Value::as_f64)?;
    let mean = mean_filling(d)?;
    let (height, volume) = window(&bins, ipk).fold((0.0, 0.0), |(h, v), b| (h + (b.1 - b.0), v + b.3 * (b.1 - b.0)));
    let grain = 4.0 / 3.0 * std::f64::consts::PI * GRAIN_RADIUS_M.powi(3);
    let n = volume * width * width / grain;
    (n > 0.0).then(|| (volume / height / mean / n.sqrt(), n))
}

/// Peak compaction over the shells of a run.
fn shell_peak(d: &Done) -> Option<f64> {
    compactions(d, "shell_profile").iter().map(|b| b.2).max_by(f64::total_cmp)
}

/// The density profiles of one state of the exemplary impact, for the figure like the paper's
/// Fig. 3: the relative density φ_after/φ̄ of every bin (the paper's quantity, with its scatter)
/// and, for the column, 1 + the running mean of the compaction below the crater floor that rows
/// 9–10 read. Positions are bin centres: depth below z_s (column), distance from the impact point
/// on z_s (shells), in m.
#[derive(Debug, Clone, PartialEq)]
pub struct ProfileState {
    /// Time since launch (s).
    pub t_s: f64,
    /// Column: (depth, φ_after/φ̄) per bin.
    pub column: Vec<(f64, f64)>,
    /// Column below the floor: (depth, 1 + running mean of the compaction).
    pub column_mean: Vec<(f64, f64)>,
    /// Shells: (distance, φ_after/φ̄) per shell.
    pub shells: Vec<(f64, f64)>,
}

/// The profiles of the states, one per time, of the exemplary impact that has snapshot runs
/// (the reference-mode run where the fast run ends at the same time); empty without them.
pub fn exemplary_profiles(rows: &[crate::store::JobRow]) -> Vec<ProfileState> {
    let d = Data::new(rows, &[], &[], 100);
    // One state per time, the snapshot (reference mode) where the fast run ends at the same time.
    let states = timeline::series(&d);
    let relative = |x: &Done, which: &str| -> Vec<(f64, f64)> {
        let Some(mean) = mean_filling(x) else { return Vec::new() };
        profile(x, which).iter().map(|b| (0.5 * (b.0 + b.1), b.3 / mean)).collect()
    };
    states
        .into_iter()
        .map(|(t_s, x)| ProfileState {
            t_s,
            column: relative(x, "column_profile"),
            column_mean: running_mean(&column_below_floor(x)).map(|(bins, _)| bins.iter().map(|b| (0.5 * (b.0 + b.1), 1.0 + b.2)).collect()).unwrap_or_default(),
            shells: relative(x, "shell_profile"),
        })
        .filter(|p| !p.column.is_empty() || !p.shells.is_empty())
        .collect()
}
