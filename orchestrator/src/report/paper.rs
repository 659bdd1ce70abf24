//! The paper's quantitative results (physics.md §10, rows 1–40) side by side with ours, each
//! with a verdict computed by a stated rule ([`RULES`]).
//!
//! Every row of §10 appears, split into sub-rows (14a, 14b, …) where it states several numbers.
//! A row whose (N_p, v) cells have no finished job says "not yet run"; a row that this pipeline
//! cannot measure from the database says "not measured yet" and what it would need.

use super::stats::{Estimate, overlap, pm, short, sig};
use crate::fit::fit_spectrum_u;
use crate::identity::{GRAIN_RADIUS_M, JobParams, parse_job_json};
use crate::ingest::ejecta_energies;
use crate::store::{FitRow, JobRow, SpectrumFitRow};
use serde_json::Value;
use std::collections::BTreeMap;

mod monomer;
mod timeline;
pub use timeline::{PAPER_END_S, TimelinePoint, exemplary_timeline, slope};

/// A verdict of one comparison.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The rule holds.
    Agrees,
    /// The rule fails.
    Disagrees,
    /// Nothing to compare (cells not run, or not measurable from the database).
    NotMeasured,
}

impl Verdict {
    /// The word in the report.
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "disagrees",
            Verdict::NotMeasured => "not measured yet",
        }
    }

    fn of(ok: bool) -> Verdict {
        if ok { Verdict::Agrees } else { Verdict::Disagrees }
    }
}

/// The verdict rules, by letter, as printed in the report.
pub const RULES: [(&str, &str); 8] = [
    (
        "E",
        "exponent: agrees if the paper's exponent lies inside our 95 % bootstrap interval (cells and, within them, impacts resampled; `sweep fit`); not measured without an interval",
    ),
    (
        "C",
        "per-cell value: with n ≥ 2 impacts our value is mean ± standard error and agrees if its Student-t 95 % interval (mean ± t·SE) overlaps the paper's band (its stated ± error, or the physics.md §10 tolerance: ±15 % for #6, ±10 % for #17; otherwise the value itself); with one impact it agrees if it is within max(band, 15 %) of the paper's value — the paper's single-run scatter is 3–15 % [P §2.2]. For fitted U the 95 % bootstrap interval of the pooled fit takes the place of mean ± t·SE",
    ),
    ("P", "constant: agrees if ours, rounded to the paper's printed precision, equals the paper's value"),
    ("T", "tolerance: agrees if |ours − paper| is within the band stated in the row"),
    (
        "K",
        "counts (Table 1, reflected grains): agrees if every count, per impact, is within 2√max(paper, 1) of the paper's (Poisson 2σ)",
    ),
    ("Q", "statement: agrees if the inequality or condition stated in the row holds for our runs"),
    ("S", "study setting: agrees if the study used the paper's setting (a smaller study disagrees by design)"),
    ("F", "error estimate: agrees if ours is at most twice the paper's"),
];

/// One row of the comparison table.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    /// Row of physics.md §10, with a letter for sub-rows ("14a").
    pub id: String,
    /// What is compared.
    pub quantity: String,
    /// Conditions (cell, regime).
    pub conditions: String,
    /// The paper's value as printed, with its section.
    pub paper: String,
    /// Our value with its uncertainty, or why there is none.
    pub ours: String,
    /// The verdict.
    pub verdict: Verdict,
    /// The rule letter (see [`RULES`]).
    pub rule: &'static str,
    /// Our value as a number (SI units, or dimensionless), for the CSV.
    pub value: Option<f64>,
    /// Lower end of our 95 % interval (same units).
    pub lo: Option<f64>,
    /// Upper end of our 95 % interval (same units).
    pub hi: Option<f64>,
}

/// A finished job with its parsed result.
#[derive(Debug)]
pub struct Done<'a> {
    /// The row.
    pub row: &'a JobRow,
    /// The whole result.json.
    pub result: Value,
    /// The job's parameters.
    pub params: Option<JobParams>,
}

impl Done<'_> {
    fn num(&self, pointer: &str) -> Option<f64> {
        self.result.pointer(pointer).and_then(Value::as_f64).filter(|x| x.is_finite())
    }
    /// Simulated time at the end (s).
    pub fn simulated_s(&self) -> f64 {
        self.num("/run/simulated_s").unwrap_or(self.row.steps as f64 * self.row.dt_s)
    }
    /// The time the final state stands for (s): the end time a fast-mode run projected its
    /// settled state to (`run.early_stop.projected_to_s`: free clusters carried ballistically, the
    /// bed with its drift), else the simulated time.
    pub fn end_state_s(&self) -> f64 {
        self.num("/run/early_stop/projected_to_s").unwrap_or_else(|| self.simulated_s())
    }
    /// Ω = box volume / grains of the run's target (m³), else (4/3)πR³/0.36.
    pub fn omega_m3(&self) -> f64 {
        let grains = self.row.target_grains.filter(|g| *g > 0.0);
        match (&self.params, grains) {
            (Some(p), Some(n)) => p.target.side_m * p.target.side_m * p.target.height_m / n,
            _ => crate::plot::omega_m3(0.36),
        }
    }
    /// Cluster size → clusters of this run.
    pub fn clusters(&self) -> BTreeMap<u64, f64> {
        self.result
            .pointer("/ejecta/cluster_sizes")
            .and_then(Value::as_object)
            .map(|m| m.iter().filter_map(|(k, v)| Some((k.parse().ok()?, v.as_f64()?))).collect())
            .unwrap_or_default()
    }
}

/// Everything the comparisons read.
pub struct Data<'a> {
    /// Every job of the sweep (done or not).
    pub rows: &'a [JobRow],
    /// The finished impacts of the grid.
    pub done: Vec<Done<'a>>,
    /// The finished snapshot runs (`[[snapshots]]`: a grid impact's state at an earlier time).
    pub snapshots: Vec<Done<'a>>,
    /// The finished monomer runs (`[[monomers]]`: one sphere of a few grain radii).
    pub monomers: Vec<Done<'a>>,
    /// The sweep's fits.
    pub fits: &'a [FitRow],
    /// The sweep's spectrum fits.
    pub spectra: &'a [SpectrumFitRow],
    /// Regime boundary of the fits.
    pub np_split: u32,
}

fn same_v(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

/// "N_p = 50, v = 150 m/s".
pub fn cell_name(np: u32, v: f64) -> String {
    format!("N_p = {np}, v = {v} m/s")
}

/// Display units of a per-cell quantity.
#[derive(Debug, Clone, Copy)]
enum Unit {
    /// Dimensionless or a count.
    Plain,
    /// A fraction shown in per cent.
    Percent,
    /// A length shown in µm.
    Micron,
}

impl Unit {
    fn scale(self) -> f64 {
        match self {
            Unit::Plain => 1.0,
            Unit::Percent => 100.0,
            Unit::Micron => 1e6,
        }
    }
    fn suffix(self) -> &'static str {
        match self {
            Unit::Plain => "",
            Unit::Percent => " %",
            Unit::Micron => " µm",
        }
    }
}

/// `mean ± se` in a unit.
fn show(e: &Estimate, unit: Unit) -> String {
    let s = unit.scale();
    format!("{}{}", pm(e.mean * s, e.se.map(|x| x * s)), unit.suffix())
}

fn plural(n: usize, what: &str) -> String {
    format!("{n} {what}{}", if n == 1 { "" } else { "s" })
}

fn impacts(n: usize) -> String {
    if n == 1 { "1 impact; single-run scatter 3–15 % [P §2.2]".into() } else { format!("{n} impacts") }
}

impl<'a> Data<'a> {
    /// Builds the data of a sweep's rows.
    pub fn new(rows: &'a [JobRow], fits: &'a [FitRow], spectra: &'a [SpectrumFitRow], np_split: u32) -> Data<'a> {
        let (monomers, others): (Vec<Done>, Vec<Done>) = rows
            .iter()
            .filter(|r| r.state == "done")
            .filter_map(|r| {
                let result = serde_json::from_str(r.result_json.as_deref()?).ok()?;
                let params = parse_job_json(&r.params_json).ok().map(|p| p.1);
                Some(Done { row: r, result, params })
            })
            .partition(|d| d.row.monomer_radius_factor().is_some());
        let (snapshots, done) = others.into_iter().partition(|d| d.row.snapshot);
        Data { rows, done, snapshots, monomers, fits, spectra, np_split }
    }

    /// The exemplary impacts and their snapshots, by the time their state stands for.
    fn exemplary_states(&self) -> Vec<&Done<'a>> {
        let (np, v) = EXEMPLARY;
        let mut all: Vec<&Done> = self.cell(np, v);
        all.extend(self.snapshots.iter().filter(|d| d.row.np == i64::from(np) && same_v(d.row.v_m_s, v)));
        all.sort_by(|a, b| a.end_state_s().total_cmp(&b.end_state_s()));
        all
    }

    /// Snapshot runs of the exemplary cell not finished yet.
    fn exemplary_snapshots_pending(&self) -> usize {
        self.exemplary_snapshots_pending_before(f64::INFINITY)
    }

    /// As [`Self::exemplary_snapshots_pending`], counting only those that end before `t_s`.
    fn exemplary_snapshots_pending_before(&self, t_s: f64) -> usize {
        let (np, v) = EXEMPLARY;
        self.rows
            .iter()
            .filter(|r| r.snapshot && r.state != "done" && r.np == i64::from(np) && same_v(r.v_m_s, v))
            .filter(|r| (r.steps as f64) * r.dt_s < t_s)
            .count()
    }

    /// Finished runs of one cell.
    pub fn cell(&self, np: u32, v: f64) -> Vec<&Done<'a>> {
        self.done.iter().filter(|d| d.row.np == i64::from(np) && same_v(d.row.v_m_s, v)).collect()
    }

    /// Why a cell has no finished run: "not yet run (…: 2 pending)" or "(not in the study's grid)".
    pub fn not_run(&self, cells: &[(u32, f64)]) -> String {
        let mut parts = Vec::new();
        for &(np, v) in cells {
            let mut states: BTreeMap<&str, usize> = BTreeMap::new();
            for r in self.rows.iter().filter(|r| r.is_grid_impact() && r.np == i64::from(np) && same_v(r.v_m_s, v)) {
                *states.entry(r.state.as_str()).or_default() += 1;
            }
            let what = if states.is_empty() {
                "not in the study's grid".to_string()
            } else {
                states.iter().map(|(s, n)| format!("{n} {s}")).collect::<Vec<_>>().join(", ")
            };
            parts.push(format!("{}: {what}", cell_name(np, v)));
        }
        format!("not yet run ({})", parts.join("; "))
    }

    fn fit(&self, quantity: &str, against: &str, regime: &str) -> Option<&FitRow> {
        self.fits.iter().find(|f| f.quantity == quantity && f.against == against && f.regime == regime)
    }

    fn small(&self) -> String {
        format!("np<{}", self.np_split)
    }
    fn large(&self) -> String {
        format!("np>={}", self.np_split)
    }

    /// Rule E: one fitted exponent, `fit` = (quantity, against, regime), against the paper's.
    fn exponent(
        &self,
        id: &str,
        quantity: &str,
        what: &str,
        fit: (&str, &str, &str),
        paper: f64,
        paper_text: &str,
    ) -> Comparison {
        let (q, against, regime) = fit;
        let conditions = format!("fit `{q}` against `{against}`, regime `{regime}`");
        let mut c = Comparison {
            id: id.into(),
            quantity: format!("{quantity}: {what}"),
            conditions,
            paper: paper_text.into(),
            ours: String::new(),
            verdict: Verdict::NotMeasured,
            rule: "E",
            value: None,
            lo: None,
            hi: None,
        };
        match self.fit(q, against, regime) {
            None => {
                c.ours = format!("not yet run (no `{regime}` fit: too few finished cells in the regime)");
            }
            Some(f) => {
                c.value = Some(f.exponent);
                c.lo = f.ci_lo;
                c.hi = f.ci_hi;
                match (f.ci_lo, f.ci_hi) {
                    (Some(lo), Some(hi)) => {
                        c.ours = format!(
                            "{:.3} [{lo:.3}, {hi:.3}] ({}, {})",
                            f.exponent,
                            plural(f.cells as usize, "cell"),
                            plural(f.points as usize, "run")
                        );
                        c.verdict = Verdict::of(lo <= paper && paper <= hi);
                    }
                    _ => {
                        c.ours = format!("{:.3}, no interval (too few cells to resample: {})", f.exponent, f.cells);
                    }
                }
            }
        }
        c
    }

    /// Rule C: a per-cell quantity (mean ± SE over the cell's impacts) against the paper's value.
    #[allow(clippy::too_many_arguments)]
    fn per_cell(
        &self,
        id: &str,
        quantity: &str,
        cells: &[(u32, f64)],
        paper: f64,
        band: f64,
        paper_text: &str,
        unit: Unit,
        get: impl Fn(&Done) -> Option<f64>,
    ) -> Comparison {
        let runs: Vec<&Done> = cells.iter().flat_map(|&(np, v)| self.cell(np, v)).collect();
        let conditions = cells.iter().map(|&(np, v)| cell_name(np, v)).collect::<Vec<_>>().join("; ");
        let mut c = Comparison {
            id: id.into(),
            quantity: quantity.into(),
            conditions,
            paper: paper_text.into(),
            ours: String::new(),
            verdict: Verdict::NotMeasured,
            rule: "C",
            value: None,
            lo: None,
            hi: None,
        };
        if runs.is_empty() {
            c.ours = self.not_run(cells);
            return c;
        }
        let values: Vec<f64> = runs.iter().filter_map(|d| get(d)).collect();
        let Some(e) = Estimate::of(&values) else {
            c.ours = format!("not measured yet (the {} finished runs do not report it)", runs.len());
            return c;
        };
        c.value = Some(e.mean);
        c.ours = format!("{} ({})", show(&e, unit), impacts(e.n));
        c.verdict = judge_cell(&e, paper, band);
        if let Some((lo, hi)) = e.ci95() {
            c.lo = Some(lo);
            c.hi = Some(hi);
        }
        c
    }
}

/// Rule C on an estimate.
fn judge_cell(e: &Estimate, paper: f64, band: f64) -> Verdict {
    match e.ci95() {
        Some(ci) => Verdict::of(overlap(ci, (paper - band, paper + band))),
        None => Verdict::of((e.mean - paper).abs() <= band.max(0.15 * paper.abs())),
    }
}

fn row(id: &str, quantity: &str, conditions: &str, paper: &str, rule: &'static str) -> Comparison {
    Comparison {
        id: id.into(),
        quantity: quantity.into(),
        conditions: conditions.into(),
        paper: paper.into(),
        ours: String::new(),
        verdict: Verdict::NotMeasured,
        rule,
        value: None,
        lo: None,
        hi: None,
    }
}

fn not_measured(mut c: Comparison, why: &str) -> Comparison {
    c.ours = format!("not measured yet: {why}");
    c.verdict = Verdict::NotMeasured;
    c
}

/// The exemplary case [P §3.1].
pub const EXEMPLARY: (u32, f64) = (50, 150.0);

/// (cluster size, clusters) of one impact.
pub type ClusterCounts = &'static [(u64, f64)];

/// Table 1 of the paper: cell → (cluster size, clusters).
pub const TABLE1: [((u32, f64), ClusterCounts); 2] = [
    ((30, 100.0), &[(1, 121.0), (2, 7.0), (4, 2.0), (7, 1.0)]),
    ((500, 25.0), &[(1, 76.0), (2, 11.0), (3, 1.0), (4, 2.0)]),
];

/// Mean clusters per impact by size (1..=7, then 8 for "> 7") over a cell's runs.
pub fn mean_clusters(runs: &[&Done]) -> BTreeMap<u64, f64> {
    let mut sum: BTreeMap<u64, f64> = (1..=8).map(|k| (k, 0.0)).collect();
    for d in runs {
        for (size, n) in d.clusters() {
            *sum.entry(size.min(8)).or_default() += n;
        }
    }
    let k = runs.len().max(1) as f64;
    sum.into_iter().map(|(s, n)| (s, n / k)).collect()
}

/// Rule K on Table 1: (verdict, our text).
pub fn table1_verdict(runs: &[&Done], paper: &[(u64, f64)]) -> (Verdict, String) {
    let ours = mean_clusters(runs);
    let p = |size: u64| paper.iter().find(|(s, _)| *s == size).map_or(0.0, |x| x.1);
    let ok = ours.iter().all(|(&size, &n)| (n - p(size)).abs() <= 2.0 * p(size).max(1.0).sqrt());
    let grains: f64 = ours.iter().filter(|(s, _)| **s <= 7).map(|(s, n)| *s as f64 * n).sum();
    let text = ours
        .iter()
        .filter(|(_, n)| **n > 0.0)
        .map(|(s, n)| format!("n{}{}: {}", if *s == 8 { ">" } else { " = " }, if *s == 8 { 7 } else { *s }, sig(*n, 3)))
        .collect::<Vec<_>>()
        .join("; ");
    (Verdict::of(ok), format!("{text} ({} grains in clusters of ≤ 7; {})", sig(grains, 3), impacts(runs.len())))
}

/// Column or shell profile of a run: (lo, hi, filling_initial, filling_final).
fn profile(d: &Done, which: &str) -> Vec<(f64, f64, f64, f64)> {
    d.result
        .pointer(&format!("/analysis/structure/{which}"))
        .and_then(Value::as_array)
        .map(|a| {
            a.iter()
                .filter_map(|b| {
                    let f = |k: &str| b.get(k).and_then(Value::as_f64);
                    Some((f("lo_m")?, f("hi_m")?, f("filling_initial")?, f("filling_final")?))
                })
                .collect()
        })
        .unwrap_or_default()
}

/// Compaction of a bin: filling after / before − 1 (bins that were empty before are skipped).
fn compaction(b: &(f64, f64, f64, f64)) -> Option<f64> {
    (b.2 > 0.0).then(|| b.3 / b.2 - 1.0)
}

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
fn column_peak_noise(d: &Done) -> Option<(f64, f64)> {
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

impl Data<'_> {
    /// The exemplary cell's runs and snapshot runs whose state stands for `t_s` (±2 %), or why
    /// there are none.
    fn exemplary_at(&self, t_s: f64) -> Result<Vec<&Done<'_>>, String> {
        let runs = self.exemplary_states();
        let at: Vec<&Done> = runs.iter().copied().filter(|d| (d.end_state_s() - t_s).abs() <= 0.02 * t_s).collect();
        if !at.is_empty() {
            return Ok(at);
        }
        let pending = self.exemplary_snapshots_pending();
        if runs.is_empty() && pending == 0 {
            return Err(self.not_run(&[EXEMPLARY]));
        }
        let mut ends: Vec<String> = runs.iter().map(|d| format!("{} µs", short(d.end_state_s() * 1e6, 3))).collect();
        ends.dedup();
        let finished = if ends.is_empty() { "no run has finished".to_string() } else { format!("the finished states are at {}", ends.join(", ")) };
        Err(if pending > 0 {
            format!("not yet run: needs the state at {} µs ({finished}; {} pending)", short(t_s * 1e6, 3), plural(pending, "snapshot run"))
        } else {
            format!(
                "not measured yet: needs the state at {} µs ({finished}; add the time to the study's `[[snapshots]]`)",
                short(t_s * 1e6, 3)
            )
        })
    }

    /// A row over the exemplary runs ending at `t_s` with a tolerance band (rule T) or per-cell
    /// rule (C).
    #[allow(clippy::too_many_arguments)]
    fn exemplary_profile(
        &self,
        mut c: Comparison,
        t_s: f64,
        paper: f64,
        band: f64,
        unit: Unit,
        get: impl Fn(&Done) -> Option<f64>,
    ) -> Comparison {
        match self.exemplary_at(t_s) {
            Err(why) => {
                c.ours = why;
                c
            }
            Ok(runs) => {
                let values: Vec<f64> = runs.iter().filter_map(|d| get(d)).collect();
                let Some(e) = Estimate::of(&values) else {
                    return not_measured(c, "the results carry no density profile");
                };
                c.value = Some(e.mean);
                c.ours = format!("{} ({})", show(&e, unit), impacts(e.n));
                c.verdict = Verdict::of((e.mean - paper).abs() <= band);
                c
            }
        }
    }
}

/// Every comparison of physics.md §10, in order.
pub fn comparisons(d: &Data) -> Vec<Comparison> {
    let mut out = Vec::new();
    let small = d.small();
    let large = d.large();
    let joint_small = format!("joint {small}");
    let joint_large = format!("joint {large}");
    let n_done = d.done.len();

    // 1. Time step, steps, duration.
    {
        let mut c = row("1", "time step, steps, duration", "all runs", "50 ps, 4e5 steps, 20 µs [P §2.1]", "S");
        let mut set: Vec<(String, bool)> = d
            .done
            .iter()
            .map(|x| {
                let t = x.row.steps as f64 * x.row.dt_s;
                (
                    format!("{} ps, {} steps, {} µs", short(x.row.dt_s * 1e12, 3), x.row.steps, short(t * 1e6, 3)),
                    same_v(x.row.dt_s, 5e-11) && x.row.steps == 400_000,
                )
            })
            .collect();
        set.sort();
        set.dedup();
        if set.is_empty() {
            c.ours = "not yet run (no finished job)".into();
        } else {
            c.ours = set.iter().map(|s| s.0.clone()).collect::<Vec<_>>().join("; ");
            c.verdict = Verdict::of(set.iter().all(|s| s.1));
        }
        out.push(c);
    }
    // 2. Parameter range.
    {
        let mut c = row("2", "parameter range", "all runs", "N_p = 1–500; v = 5–200 m/s [P §2.1]", "S");
        if n_done == 0 {
            c.ours = "not yet run (no finished job)".into();
        } else {
            let np: Vec<i64> = d.done.iter().map(|x| x.row.np).collect();
            let v: Vec<f64> = d.done.iter().map(|x| x.row.v_m_s).collect();
            let (a, b) = (np.iter().min().copied().unwrap_or(0), np.iter().max().copied().unwrap_or(0));
            let (lo, hi) = (v.iter().copied().fold(f64::INFINITY, f64::min), v.iter().copied().fold(0.0, f64::max));
            let mut cells: Vec<(i64, u64)> = d.done.iter().map(|x| (x.row.np, x.row.v_m_s.to_bits())).collect();
            cells.sort_unstable();
            cells.dedup();
            let mut grid: Vec<(i64, u64)> = d.rows.iter().filter(|x| x.is_grid_impact()).map(|x| (x.np, x.v_m_s.to_bits())).collect();
            grid.sort_unstable();
            grid.dedup();
            c.ours = format!(
                "N_p = {a}–{b}; v = {lo}–{hi} m/s ({} of the study's {} cells finished)",
                cells.len(),
                grid.len()
            );
            c.verdict = Verdict::of(a == 1 && b == 500 && same_v(lo, 5.0) && same_v(hi, 200.0));
        }
        out.push(c);
    }
    // 3. Grain mass from the engine's impact energy E = ½ N_p m v².
    {
        let mut c = row("3", "grain mass", "from E_tot = ½N_p m v² of each run", "3.68e-15 kg [P §2.2]", "P");
        let masses: Vec<f64> = d
            .done
            .iter()
            .filter_map(|x| Some(2.0 * x.row.impact_energy_j? / (x.row.np as f64 * x.row.v_m_s * x.row.v_m_s)))
            .collect();
        match Estimate::of(&masses) {
            None => c.ours = "not yet run (no finished job)".into(),
            Some(e) => {
                c.value = Some(e.mean);
                c.ours = format!("{:.4e} kg ({})", e.mean, plural(e.n, "run"));
                c.verdict = Verdict::of(format!("{:.2e}", e.mean) == "3.68e-15");
            }
        }
        out.push(c);
    }
    // 4. Mean coordination before impact.
    {
        let mut c =
            row("4", "mean coordination before impact", "target interior", "2.75 (some grains with 4–5) [P §3.1]", "T");
        let mut by_target: BTreeMap<String, f64> = BTreeMap::new();
        for x in &d.done {
            let interior =
                x.result.pointer("/analysis/structure/coordination_initial/mean_interior").and_then(Value::as_f64);
            if let Some(cn) = interior.or(x.row.target_mean_coordination) {
                let key = x.params.as_ref().map(|p| format!("{:?}", p.target)).unwrap_or_default();
                by_target.entry(key).or_insert(cn);
            }
        }
        let values: Vec<f64> = by_target.values().copied().collect();
        match Estimate::of(&values) {
            None => c.ours = "not yet run (no finished job)".into(),
            Some(e) => {
                c.value = Some(e.mean);
                c.ours = format!(
                    "{} ({} target{}; band ±0.05, physics.md §8)",
                    sig(e.mean, 4),
                    e.n,
                    if e.n == 1 { "" } else { "s" }
                );
                c.verdict = Verdict::of((e.mean - 2.75).abs() <= 0.05);
            }
        }
        out.push(c);
    }
    // 5. Ω.
    {
        let mut c = row("5", "Ω (volume per grain)", "target volume / grains", "5.11 µm³ [P §4.1]", "P");
        let values: Vec<f64> = d.done.iter().filter(|x| x.row.target_grains.is_some()).map(|x| x.omega_m3()).collect();
        match Estimate::of(&values) {
            None => c.ours = "not yet run (no finished job reports its target)".into(),
            Some(e) => {
                c.value = Some(e.mean);
                c.ours = format!("{} µm³", sig(e.mean * 1e18, 4));
                c.verdict = Verdict::of(format!("{:.2}", e.mean * 1e18) == "5.11");
            }
        }
        out.push(c);
    }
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
    // 9. Column compaction at 2 µs.
    out.push(d.exemplary_profile(
        row(
            "9a",
            "column compaction at 2 µs: peak below the crater floor (band ±5 points)",
            &cell_name(50, 150.0),
            "≈ +20 % [P §3.1, Fig. 3a]",
            "T",
        ),
        2e-6,
        0.20,
        0.05,
        Unit::Percent,
        |x| column_compaction(x).map(|c| c.0),
    ));
    // The peak of one 1 µm bin carries the counting noise of its ~20 grains: said beside it.
    if let (Some(c9), Ok(runs)) = (out.last_mut(), d.exemplary_at(2e-6)) {
        if let Some((sigma, n)) = runs.iter().find_map(|x| column_peak_noise(x)) {
            c9.ours.push_str(&format!(
                "; counting noise of the peak bin ±{} points (1σ; {} grains in it before), and the highest of the column's bins is biased up by it",
                short(sigma * 100.0, 2),
                short(n, 2)
            ));
        }
    }
    out.push(d.exemplary_profile(
        row(
            "9b",
            "column compaction at 2 µs: layer thickness (≥ half the peak; band 10–15 µm)",
            &cell_name(50, 150.0),
            "10–15 µm [P §3.1]",
            "T",
        ),
        2e-6,
        12.5e-6,
        2.5e-6,
        Unit::Micron,
        |x| column_compaction(x).map(|c| c.1),
    ));
    // 10. Compaction at 20 µs.
    out.push(d.exemplary_profile(
        row(
            "10a",
            "compaction at 20 µs: peak in the wall below the crater floor (band ±5 points)",
            &cell_name(50, 150.0),
            "≈ +10 % [P §3.1, Fig. 3a]",
            "T",
        ),
        20e-6,
        0.10,
        0.05,
        Unit::Percent,
        |x| column_compaction(x).map(|c| c.0),
    ));
    out.push(d.exemplary_profile(
        row(
            "10b",
            "compaction at 20 µs: affected zone (deepest bin ≥ +2 %; band ±15 %)",
            &cell_name(50, 150.0),
            "down to 60 µm depth [P §3.1]",
            "T",
        ),
        20e-6,
        60e-6,
        9e-6,
        Unit::Micron,
        |x| column_compaction(x).map(|c| c.2),
    ));
    // 11. Shell compaction peak at 2 µs.
    out.push(d.exemplary_profile(
        row(
            "11",
            "shell compaction peak at 2 µs (band ±5 points)",
            &cell_name(50, 150.0),
            "≈ +25 % [P §3.1, Fig. 3b]",
            "T",
        ),
        2e-6,
        0.25,
        0.05,
        Unit::Percent,
        shell_peak,
    ));
    // 12. Compaction-wave speed; 13. displacement pattern.
    out.push(timeline::wave_speed(d));
    out.push(timeline::displacement(d));
    // 14. V vs E_tot (Eq. 7).
    out.push(d.exponent(
        "14a",
        "V ∝ E_tot^ν (Eq. 7)",
        "ν, N_p < split",
        ("volume", "energy", &small),
        0.5,
        "1/2 (N_p < 100) [P Eq. 7, Fig. 5a]",
    ));
    out.push(d.exponent(
        "14b",
        "V ∝ E_tot^ν (Eq. 7)",
        "ν, N_p ≥ split",
        ("volume", "energy", &large),
        2.0 / 3.0,
        "2/3 (N_p ≥ 100) [P Eq. 7]",
    ));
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
    out.push(d.exponent(
        "15a",
        "V ∝ v^α N_p^β (Eq. 8)",
        "α, N_p < split",
        ("volume", "v", &joint_small),
        1.0,
        "1 (small N_p) [P Eq. 8, Fig. 5b]",
    ));
    out.push(d.exponent(
        "15b",
        "V ∝ v^α N_p^β (Eq. 8)",
        "α, N_p ≥ split",
        ("volume", "v", &joint_large),
        4.0 / 3.0,
        "4/3 (large N_p) [P Eq. 8]",
    ));
    out.push(d.exponent(
        "15c",
        "V ∝ v^α N_p^β (Eq. 8)",
        "β, all runs",
        ("volume", "np", "joint"),
        2.0 / 3.0,
        "2/3 (→ 1 for large, slow projectiles) [P Eq. 8, Fig. 5c]",
    ));
    // 16. d ∝ v^α′ N_p^β′ (Eq. 10).
    out.push(d.exponent(
        "16a",
        "d ∝ v^α′ N_p^β′ (Eq. 10)",
        "α′, N_p < split",
        ("depth", "v", &joint_small),
        1.0 / 3.0,
        "1/3 (N_p < 100) [P Eq. 10, Fig. 6]",
    ));
    out.push(d.exponent(
        "16b",
        "d ∝ v^α′ N_p^β′ (Eq. 10)",
        "α′, N_p ≥ split",
        ("depth", "v", &joint_large),
        4.0 / 9.0,
        "4/9 (N_p ≥ 100) [P Eq. 10]",
    ));
    out.push(d.exponent(
        "16c",
        "d ∝ v^α′ N_p^β′ (Eq. 10)",
        "β′, all runs",
        ("depth", "np", "joint"),
        1.0 / 3.0,
        "1/3 [P Eq. 10]",
    ));
    // 17. Aspect ratio, exemplary.
    out.push(d.per_cell(
        "17",
        "aspect ratio d/r",
        &ex,
        1.62,
        0.162,
        "1.62 (±10 %, physics.md §10) [P §3.3]",
        Unit::Plain,
        |x| x.row.aspect_ratio,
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
            if let Some(a) = x.row.aspect_ratio {
                cells.entry((x.row.np, x.row.v_m_s.to_bits())).or_default().push(a);
            }
        }
        let best =
            cells.iter().filter_map(|(k, v)| Some((*k, Estimate::of(v)?.mean))).max_by(|a, b| a.1.total_cmp(&b.1));
        match best {
            None => c.ours = "not yet run (no finished job)".into(),
            Some(((np, v), m)) => {
                c.value = Some(m);
                c.ours = format!(
                    "{} at {} (over {})",
                    sig(m, 3),
                    cell_name(np as u32, f64::from_bits(v)),
                    plural(cells.len(), "cell")
                );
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
            |x| x.row.aspect_ratio,
        );
        if c.verdict == Verdict::NotMeasured {
            c.conditions = format!("N_p = 100–500, v = {v} m/s");
            c.ours = format!("not yet run (no finished cell with N_p = 100–500 at v = {v} m/s)");
        }
        out.push(c);
    }
    // 20. Crater shape.
    {
        let cells = [(10u32, 25.0), (500u32, 200.0)];
        for (id, (np, v), what, paper, shallow) in [
            (
                "20a",
                cells[0],
                "hemispheric or shallow: d/r ≤ 1.15 (1 + the 15 % scatter)",
                "hemispheric (N_p = 10, v = 25) [P §3.3, Fig. 7]",
                true,
            ),
            (
                "20b",
                cells[1],
                "deep for large, fast projectiles: d/r > 1",
                "deep (d > r) for large or fast projectiles [P §3.3]",
                false,
            ),
        ] {
            let mut c = row(id, &format!("crater shape: {what}"), &cell_name(np, v), paper, "Q");
            let runs = d.cell(np, v);
            let e = Estimate::of(&runs.iter().filter_map(|x| x.row.aspect_ratio).collect::<Vec<_>>());
            match (runs.is_empty(), e) {
                (true, _) => c.ours = d.not_run(&[(np, v)]),
                (false, None) => c.ours = "not measured yet (no aspect ratio)".into(),
                (false, Some(e)) => {
                    c.value = Some(e.mean);
                    c.ours = format!("d/r = {} ({})", show(&e, Unit::Plain), impacts(e.n));
                    c.verdict = Verdict::of(if shallow { e.mean <= 1.15 } else { e.mean > 1.0 });
                }
            }
            out.push(c);
        }
    }
    // 21. Radius at small E.
    {
        let mut c = row(
            "21",
            "radius at small E_tot: r ≤ 5 R (\"a few grain radii\")",
            "the cell of smallest E_tot",
            "converges to a few grain radii [P §3.3]",
            "Q",
        );
        let smallest = d
            .done
            .iter()
            .filter(|x| x.row.impact_energy_j.is_some())
            .min_by(|a, b| a.row.impact_energy_j.unwrap_or(0.0).total_cmp(&b.row.impact_energy_j.unwrap_or(0.0)));
        match smallest {
            None => c.ours = "not yet run (no finished job)".into(),
            Some(s) => {
                let runs = d.cell(s.row.np as u32, s.row.v_m_s);
                let e = Estimate::of(&runs.iter().filter_map(|x| x.row.radius_m).collect::<Vec<_>>());
                if let Some(e) = e {
                    c.conditions = format!(
                        "{} (E_tot = {} J)",
                        cell_name(s.row.np as u32, s.row.v_m_s),
                        sig(s.row.impact_energy_j.unwrap_or(0.0), 3)
                    );
                    c.value = Some(e.mean);
                    c.ours = format!("r = {} R ({})", sig(e.mean / GRAIN_RADIUS_M, 3), impacts(e.n));
                    c.verdict = Verdict::of(e.mean <= 5.0 * GRAIN_RADIUS_M);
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
            .filter(|x| x.row.volume_m3.is_some_and(|v| v > 2000.0 * x.omega_m3()))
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
    // 23. Ejected fraction of the crater.
    {
        let frac = |x: &Done| -> Option<f64> {
            let v = x.row.volume_m3.filter(|v| *v > 0.0)?;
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
                None => c.ours = "not yet run (no finished run with a crater)".into(),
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
        let values: Vec<f64> = d
            .done
            .iter()
            .filter(|x| x.row.volume_m3.is_some_and(|v| v > 2000.0 * x.omega_m3()))
            .filter_map(|x| Some(x.row.ejecta_yield? * (x.row.np as f64).cbrt() * x.omega_m3() / x.row.volume_m3?))
            .collect();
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
                c.verdict = judge_cell(&e, 0.2, 0.0);
            }
        }
        out.push(c);
    }
    // 25. Y ∝ v^ε N_p^ζ (Eq. 11).
    out.push(d.exponent(
        "25a",
        "Y ∝ v^ε N_p^ζ (Eq. 11)",
        "ε, all runs",
        ("yield", "v", "joint"),
        1.0,
        "1 [P Eq. 11, Fig. 9a]",
    ));
    out.push(d.exponent(
        "25b",
        "Y ∝ v^ε N_p^ζ (Eq. 11)",
        "ζ, all runs",
        ("yield", "np", "joint"),
        1.0 / 3.0,
        "1/3 [P Eq. 11, Fig. 9b]",
    ));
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
            let growing =
                cells.iter().filter(|((np, _), ys)| Estimate::of(ys).is_some_and(|e| e.mean < *np as f64)).count();
            c.value = Some(growing as f64 / cells.len() as f64);
            c.ours = format!("{growing} of {} grow", plural(cells.len(), "cell"));
            c.verdict = Verdict::of(growing == cells.len());
        }
        out.push(c);
    }
    // 27. v = 100, N_p ≥ 20.
    {
        let mut c = row(
            "27",
            "at v = 100 m/s, N_p ≥ 20: ≤ 1 projectile grain reflected and Y > 100 in every run",
            "v = 100 m/s, N_p ≥ 20",
            "≤ 1 reflected; Y > 100 [P §4.1]",
            "Q",
        );
        let runs: Vec<&Done> = d.done.iter().filter(|x| same_v(x.row.v_m_s, 100.0) && x.row.np >= 20).collect();
        if runs.is_empty() {
            c.ours = "not yet run (no finished cell with v = 100 m/s and N_p ≥ 20)".into();
        } else {
            let max_refl = runs.iter().filter_map(|x| x.row.from_projectile).fold(0.0, f64::max);
            let min_y = runs.iter().filter_map(|x| x.row.ejecta_yield).fold(f64::INFINITY, f64::min);
            c.ours = format!("at most {max_refl} reflected, Y ≥ {min_y} ({})", plural(runs.len(), "run"));
            c.verdict = Verdict::of(max_refl <= 1.0 && min_y > 100.0);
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
            c.rule = "K";
            c.verdict = Verdict::of((m - 3.0).abs() <= 2.0 * 3f64.sqrt());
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
    // 37. Longer runs.
    out.extend(longer_runs(d));
    // 38. Shifted impact points.
    out.extend(shift_scatter(d));
    // 39, 40.
    out.push(cut_sensitivity(d));
    out.extend(monomer::monomer_rows(d));
    out
}

/// (largest |Y(c)/Y(3.5 µm) − 1| over the heights, the (height, Y) pairs, Y(3.5 µm)).
type CutChanges = (f64, Vec<(f64, f64)>, f64);

/// [`CutChanges`] of `ejecta.yield_by_cut` of a run with Y(3.5 µm) ≥ 20.
fn cut_changes(x: &Done) -> Option<CutChanges> {
    let list = x.result.pointer("/analysis/ejecta/yield_by_cut").and_then(Value::as_array)?;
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
fn cut_sensitivity(d: &Data) -> Comparison {
    let c = row("39", "yield-cutoff sensitivity (ejection height 3 µm or 5–10 µm instead of 3.5 µm)", "all", "≤ 5 % [P §4.1]", "F");
    let mut changes: Vec<f64> = Vec::new();
    let mut per_cut: std::collections::BTreeMap<i64, Vec<f64>> = std::collections::BTreeMap::new();
    for x in &d.done {
        let Some((worst, by, y0)) = cut_changes(x) else { continue };
        changes.push(worst);
        for &(c, y) in by.iter().filter(|(c, _)| (c - 3.5e-6).abs() >= 1e-12) {
            per_cut.entry((c * 1e9).round() as i64).or_default().push(y / y0 - 1.0);
        }
    }
    // The same measure on the exemplary impact at 20 µs and on its longest run (a snapshot run
    // beyond 20 µs): whether the sensitivity is the slow ejecta still rising at 20 µs.
    let states = d.exemplary_states();
    let at = |pick: &dyn Fn(f64) -> bool| {
        states.iter().rev().filter(|x| pick(x.end_state_s())).find_map(|x| Some((x.end_state_s(), cut_changes(x)?.0)))
    };
    let later = match (at(&|t| (t - 20e-6).abs() <= 0.4e-6), at(&|t| t > 30e-6)) {
        (Some((_, w20)), Some((t, wl))) => format!(
            "; the exemplary impact run on to {} µs: largest change {} % there against {} % at 20 µs",
            short(t * 1e6, 3),
            short(wl * 100.0, 2),
            short(w20 * 100.0, 2)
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
            "{} (mean over {} of the largest change per run; mean change at {by_cut}){}{later}",
            show(&e, Unit::Percent),
            plural(e.n, "run"),
            if e.n < 5 { "; few runs so far" } else { "" }
        ),
        verdict: Verdict::of(e.mean <= 0.10),
        value: Some(e.mean),
        ..c
    }
}

/// Maximum-likelihood exponent α of a power-law tail f(E) ∝ E^−α over `energies` ≥ `e_min`:
/// α̂ = 1 + n / Σ ln(E/E_min), standard error (α̂ − 1)/√n (the continuous Pareto law; Clauset,
/// Shalizi & Newman 2009, Eq. 3.1). (α̂, se, n); `None` below 20 tail energies.
pub(crate) fn tail_exponent(energies: &[f64], e_min: f64) -> Option<(f64, f64, usize)> {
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

/// Row 37: the same impact (same parameters and engine arguments) run for different lengths of
/// at least the paper's 4e5 steps: grid impacts and snapshot runs alike (e.g. `[[snapshots]]` at
/// 20 and 50 µs without fast mode); per impact the shortest such run against the longest.
fn longer_runs(d: &Data) -> Vec<Comparison> {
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

/// Row 38: the scatter over shifted impact points (mean relative standard deviation over the
/// cells with several impacts).
fn shift_scatter(d: &Data) -> Vec<Comparison> {
    let mut cells: BTreeMap<(i64, u64), Vec<&Done>> = BTreeMap::new();
    for x in &d.done {
        cells.entry((x.row.np, x.row.v_m_s.to_bits())).or_default().push(x);
    }
    let multi: Vec<&Vec<&Done>> = cells.values().filter(|c| c.len() >= 2).collect();
    let cv = |get: &dyn Fn(&Done) -> Option<f64>| -> Option<(f64, usize)> {
        let per: Vec<f64> = multi
            .iter()
            .filter_map(|c| Estimate::of(&c.iter().filter_map(|x| get(x)).collect::<Vec<_>>())?.rel_sd())
            .filter(|x| x.is_finite())
            .collect();
        Estimate::of(&per).map(|e| (e.mean, e.n))
    };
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
                &format!("scatter over shifted impact points: {what} (relative SD, mean over cells)"),
                "cells with ≥ 2 impacts",
                &format!("{text} [P §2.2]"),
                "F",
            );
            match cv(&*get) {
                None => c.ours = "not yet run (no cell with two or more finished impacts)".into(),
                Some((m, n)) => {
                    c.value = Some(m);
                    c.ours = format!("{} % ({})", sig(100.0 * m, 2), plural(n, "cell"));
                    c.verdict = Verdict::of(m <= 2.0 * p);
                }
            }
            c
        })
        .collect()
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
