//! The paper's quantitative results (physics.md §10, rows 1–40) side by side with ours, each
//! with a verdict computed by a stated rule ([`RULES`]).
//!
//! Every row of §10 appears, split into sub-rows (14a, 14b, …) where it states several numbers.
//! A row whose (N_p, v) cells have no finished job says "not yet run"; a row that this pipeline
//! cannot measure from the database says "not measured yet" and what it would need.
//!
//! This module holds what the rows share (the data, the row type, the rules, the helpers); the
//! rows themselves live with their subject, in §10's order: `setting` (1–5), `exemplary` (6,
//! 8–11) with `timeline` (7, 12, 13), `crater` (14–22), `ejection` (23–31), `ejecta` (32–36),
//! `numerics` (37–39), `monomer` (40).

use super::stats::{Estimate, overlap, pm, short, sig};
use crate::identity::{JobParams, parse_job_json};
use crate::store::{FitRow, JobRow, SpectrumFitRow};
use serde_json::Value;
use std::collections::BTreeMap;

mod crater;
mod ejecta;
mod ejection;
mod exemplary;
mod monomer;
mod numerics;
mod setting;
mod timeline;
#[cfg(test)]
mod tests;
pub use exemplary::{ProfileState, exemplary_profiles};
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
        "exponent: agrees if the paper's exponent lies inside our 95 % interval (the bootstrap's, cells and, within them, impacts resampled, widened to the least-squares Student-t interval where that is wider; `sweep fit`); not measured without an interval, which a fit with fewer than two residual degrees of freedom does not have",
    ),
    (
        "C",
        "per-cell value: with n ≥ 2 impacts our value is mean ± standard error and agrees if its Student-t 95 % interval (mean ± t·SE) overlaps the paper's band (its stated ± error, or the physics.md §10 tolerance: ±15 % for #6, ±10 % for #17; otherwise the value itself); for crater geometry (d/r) of one cell the SE is |mean|·s/√n with s the relative scatter pooled over every cell with two or more impacts (as rows 38a–c; the paper too quotes one scatter for all cells [P §2.2]) and t of its degrees of freedom, where that pools more degrees of freedom than the cell's own n − 1 — two impacts alone give t = 12.7; counts and what derives from them (yield, ejecta energies, depth of origin) keep their own SE, since their scatter goes with the number of ejecta and differs from cell to cell; with one impact it agrees if it is within max(band, 15 %) of the paper's value — the paper's single-run scatter is 3–15 % [P §2.2]. For fitted U the 95 % bootstrap interval of the pooled fit takes the place of mean ± t·SE",
    ),
    ("P", "constant: agrees if ours, rounded to the paper's printed precision, equals the paper's value"),
    ("T", "tolerance: agrees if |ours − paper| is within the band stated in the row"),
    (
        "K",
        "counts (Table 1, reflected grains): a count the paper reports from one run (Table 1, row 28b) agrees if ours, the mean per impact over k impacts, \
         lies within 2σ of both counts' Poisson noise, 2√(ours/k + max(paper, 1)), since the paper's count is one draw as ours is; a bound the paper \
         states over several runs (row 27's \"≤ 1\") holds within its own noise, 2√max(bound, 1), per run",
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
    /// For an exponent (rule E): the fit it reads and the paper's exponent, so that the same
    /// row can be asked of another regime ([`Data::over_fast_impacts`]).
    pub fit: Option<ExponentFit>,
}

#[cfg(test)]
impl Comparison {
    /// A row with only its id, verdict and our text: for the tests of what is built from rows.
    pub(crate) fn stub(id: &str, verdict: Verdict, ours: &str) -> Comparison {
        Comparison { verdict, ours: ours.into(), ..row(id, "", "", "", "Q") }
    }
}

/// The fit behind a row of rule E.
#[derive(Debug, Clone, PartialEq)]
pub struct ExponentFit {
    /// Fitted quantity, as in the fits table (`volume`).
    pub quantity: String,
    /// Its abscissa (`energy`, `v`, `np`).
    pub against: String,
    /// Its regime (`joint np<100`).
    pub regime: String,
    /// The paper's exponent.
    pub paper: f64,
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
    /// Cluster size → clusters of this run (the lab frame's grains where listed:
    /// [`crate::frame::ejecta_list`]).
    pub fn clusters(&self) -> BTreeMap<u64, f64> {
        crate::frame::ejecta_list(&self.result, "cluster_sizes")
            .and_then(Value::as_object)
            .map(|m| m.iter().filter_map(|(k, v)| Some((k.parse().ok()?, v.as_f64()?))).collect())
            .unwrap_or_default()
    }
}

/// One of the paper's exponents as a row: (row id, law, which exponent, (quantity, against,
/// regime) of the fit, the paper's value, the paper's text).
type ExponentRow<'a> = (&'a str, &'a str, &'a str, (&'a str, &'a str, &'a str), f64, &'a str);

/// The impact a run is of: its seed and impact point (a snapshot run replays its grid run's).
pub(super) fn impact_key(d: &Done) -> (i64, u64, u64) {
    (d.row.seed, d.row.shift_x_m.to_bits(), d.row.shift_y_m.to_bits())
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

pub(super) fn plural(n: usize, what: &str) -> String {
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

    /// The exemplary impacts and their snapshots, by the time their state stands for: one state
    /// per impact and time. A fast-mode grid run and the reference-mode snapshot run of the same
    /// impact (seed and impact point) both stand for 20 µs; they are one impact, not two, and the
    /// snapshot, simulated to that time rather than carried there from its stop, is kept (of two
    /// simulated states, the snapshot's).
    fn exemplary_states(&self) -> Vec<&Done<'a>> {
        let (np, v) = EXEMPLARY;
        let mut all: Vec<&Done> = self.cell(np, v);
        all.extend(self.snapshots.iter().filter(|d| d.row.np == i64::from(np) && same_v(d.row.v_m_s, v)));
        // Simulated states before projected ones of the same time, and snapshots (reference
        // mode) before grid runs, so that the dedup keeps them.
        let projected = |d: &Done| d.num("/run/early_stop/projected_to_s").is_some();
        all.sort_by(|a, b| {
            a.end_state_s().total_cmp(&b.end_state_s()).then(projected(a).cmp(&projected(b))).then(b.row.snapshot.cmp(&a.row.snapshot))
        });
        let mut kept: Vec<&Done> = Vec::with_capacity(all.len());
        for d in all {
            let same_state = |k: &&Done| impact_key(k) == impact_key(d) && (k.end_state_s() - d.end_state_s()).abs() <= 0.02 * d.end_state_s();
            if !kept.iter().any(same_state) {
                kept.push(d);
            }
        }
        kept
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

    /// The relative scatter of `get` over impacts of one cell, pooled over every cell with two or
    /// more finished impacts that report it: s² = Σ (x/x̄_cell − 1)² / Σ (n_cell − 1) — the
    /// paper's "3–15 %" for shifted impact points [P §2.2] is one such figure for all cells.
    /// `None` without a cell of two values, or if a value in such a cell is not positive (a
    /// relative scatter means something only for a positive quantity).
    pub fn pooled_scatter(&self, get: &dyn Fn(&Done) -> Option<f64>) -> Option<Pooled> {
        let mut cells: BTreeMap<(i64, u64), Vec<f64>> = BTreeMap::new();
        for x in &self.done {
            if let Some(q) = get(x).filter(|q| q.is_finite()) {
                cells.entry((x.row.np, x.row.v_m_s.to_bits())).or_default().push(q);
            }
        }
        let (mut ss, mut dof, mut n_cells) = (0.0, 0usize, 0usize);
        for xs in cells.values().filter(|xs| xs.len() >= 2) {
            if xs.iter().any(|&x| x <= 0.0) {
                return None;
            }
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            ss += xs.iter().map(|x| (x / mean - 1.0).powi(2)).sum::<f64>();
            dof += xs.len() - 1;
            n_cells += 1;
        }
        (dof > 0).then(|| Pooled { rel_sd: (ss / dof as f64).sqrt(), cells: n_cells, dof })
    }

    /// The jobs of the study's grid in one cell, whatever their state (no snapshot or monomer runs).
    pub fn planned(&self, np: u32, v: f64) -> impl Iterator<Item = &'a JobRow> {
        self.rows.iter().filter(move |r| r.is_grid_impact() && r.np == i64::from(np) && same_v(r.v_m_s, v))
    }

    /// Why a cell has no finished run: "not yet run (…: 2 pending)" or "(not in the study's grid)".
    pub fn not_run(&self, cells: &[(u32, f64)]) -> String {
        let mut parts = Vec::new();
        for &(np, v) in cells {
            let mut states: BTreeMap<&str, usize> = BTreeMap::new();
            for r in self.planned(np, v) {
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

    /// The stored fit of `quantity` against `against` in `regime`.
    pub(in crate::report) fn fit(&self, quantity: &str, against: &str, regime: &str) -> Option<&FitRow> {
        self.fits.iter().find(|f| f.quantity == quantity && f.against == against && f.regime == regime)
    }

    fn small(&self) -> String {
        format!("np<{}", self.np_split)
    }
    fn large(&self) -> String {
        format!("np>={}", self.np_split)
    }

    /// [`Self::exponent`] for each row of a table of the paper's exponents.
    fn exponents(&self, rows: &[ExponentRow], out: &mut Vec<Comparison>) {
        for &(id, law, what, fit, paper, text) in rows {
            out.push(self.exponent(id, law, what, fit, paper, text));
        }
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
            fit: Some(ExponentFit { quantity: q.into(), against: against.into(), regime: regime.into(), paper }),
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
                        let left_out = match f.excluded {
                            0 => String::new(),
                            n if q == "yield" => format!("; {} with Y = 0 left out", plural(n as usize, "run")),
                            n => format!("; {} without a resolved crater or box-limited left out", plural(n as usize, "run")),
                        };
                        c.ours = format!(
                            "{:.3} [{lo:.3}, {hi:.3}] ({}, {}{left_out})",
                            f.exponent,
                            plural(f.cells as usize, "cell"),
                            plural(f.points as usize, "run")
                        );
                        c.verdict = Verdict::of(lo <= paper && paper <= hi);
                    }
                    _ => {
                        // `sweep fit` gives no interval below two residual degrees of freedom
                        // (three parameters for a joint law, two for a single one) or when too
                        // few cells can be resampled.
                        let parameters = if f.regime.starts_with("joint") { 3 } else { 2 };
                        c.ours = format!(
                            "{:.3}, no interval ({} and {}: an interval needs two residual degrees of freedom, {} runs, and enough cells to resample)",
                            f.exponent,
                            plural(f.cells as usize, "cell"),
                            plural(f.points as usize, "run"),
                            parameters + 2
                        );
                    }
                }
            }
        }
        c
    }

    /// An exponent row asked again of the impacts at or above `floor_m_s` (the fits of regime
    /// `v>=floor …`, [`crate::fit::speed_floored`]); `None` for rows that are not exponents.
    pub fn over_fast_impacts(&self, c: &Comparison, floor_m_s: f64) -> Option<Comparison> {
        let f = c.fit.as_ref()?;
        let regime = crate::fit::speed_floored(&f.regime, floor_m_s);
        let mut fast = self.exponent(&c.id, "", "", (&f.quantity, &f.against, &regime), f.paper, &c.paper);
        fast.quantity.clone_from(&c.quantity);
        Some(fast)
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
        self.per_cell_with(id, quantity, cells, (paper, band, paper_text), unit, Scatter::Own, get)
    }

    /// Rule C with the SE of `scatter`.
    #[allow(clippy::too_many_arguments)]
    fn per_cell_with(
        &self,
        id: &str,
        quantity: &str,
        cells: &[(u32, f64)],
        (paper, band, paper_text): (f64, f64, &str),
        unit: Unit,
        scatter: Scatter,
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
            fit: None,
        };
        if runs.is_empty() {
            c.ours = self.not_run(cells);
            return c;
        }
        let values: Vec<f64> = runs.iter().filter_map(|d| get(d)).collect();
        let Some(mut e) = Estimate::of(&values) else {
            c.ours = format!("not measured yet (the {} finished runs do not report it)", runs.len());
            return c;
        };
        // One cell's few impacts estimate its scatter poorly (t = 12.7 at two): for crater
        // geometry the relative scatter pooled over the cells with several impacts gives the SE
        // where it has more degrees of freedom. Not for samples of several cells, whose spread is
        // not one cell's.
        let mut pooled_note = String::new();
        if scatter == Scatter::PooledGeometry && cells.len() == 1 {
            // `with_pooled_scatter` keeps the cell's own SE unless the pool has more degrees of freedom.
            if let Some(p) = self.pooled_scatter(&get) {
                let own_dof = e.dof;
                e = e.with_pooled_scatter(p.rel_sd, p.dof);
                if e.dof > own_dof {
                    pooled_note = format!(
                        "; SE from the relative scatter {} % pooled over {}, {} of freedom",
                        sig(100.0 * p.rel_sd, 2),
                        plural(p.cells, "cell"),
                        plural(p.dof, "degree")
                    );
                }
            }
        }
        c.value = Some(e.mean);
        c.ours = format!("{} ({}{pooled_note})", show(&e, unit), impacts(e.n));
        c.verdict = judge_cell(&e, paper, band);
        if let Some((lo, hi)) = e.ci95() {
            c.lo = Some(lo);
            c.hi = Some(hi);
        }
        c
    }
}

/// Where rule C's standard error comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scatter {
    /// The cell's own impacts: for counts and what derives from them (yield, ejecta energy,
    /// depth of origin), whose scatter goes with the number of ejecta and so differs from cell to
    /// cell (the energy fraction: ±19 % at N_p = 50, 25 m/s, ±0.9 % at 150 m/s, 89 jobs).
    Own,
    /// The relative scatter of crater geometry pooled over the cells with several impacts
    /// ([`Data::pooled_scatter`]): alike from cell to cell (depth ±0.7 % in both cells at 89 jobs;
    /// the paper quotes one 3–4 % for all [P §2.2]).
    PooledGeometry,
}

/// A relative scatter pooled over cells ([`Data::pooled_scatter`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pooled {
    /// Pooled relative standard deviation s/x̄.
    pub rel_sd: f64,
    /// Cells that contributed (two or more values each).
    pub cells: usize,
    /// Degrees of freedom, Σ (n_cell − 1).
    pub dof: usize,
}

/// The paper's run-to-run scatter of one impact's observables, at its upper end: "3–15 %"
/// [P §2.2]. Rule C's margin for a single run, and the margin of bounds read on one run.
pub const SINGLE_RUN_SCATTER: f64 = 0.15;

/// Rule C on an estimate.
fn judge_cell(e: &Estimate, paper: f64, band: f64) -> Verdict {
    match e.ci95() {
        Some(ci) => Verdict::of(overlap(ci, (paper - band, paper + band))),
        None => Verdict::of((e.mean - paper).abs() <= band.max(SINGLE_RUN_SCATTER * paper.abs())),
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
        fit: None,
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
    let ok = ours.iter().all(|(&size, &n)| counts_agree(n, runs.len(), p(size)));
    let grains: f64 = ours.iter().filter(|(s, _)| **s <= 7).map(|(s, n)| *s as f64 * n).sum();
    let text = ours
        .iter()
        .filter(|(_, n)| **n > 0.0)
        .map(|(s, n)| format!("n{}{}: {}", if *s == 8 { ">" } else { " = " }, if *s == 8 { 7 } else { *s }, sig(*n, 3)))
        .collect::<Vec<_>>()
        .join("; ");
    // The count furthest from the paper's, in σ of both counts' noise: what the verdict turns on.
    let worst = ours
        .iter()
        .map(|(&size, &n)| (size, count_deviation(n, runs.len(), p(size))))
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
    let both = worst.map_or(String::new(), |(size, z)| {
        let name = if size == 8 { "n > 7".to_string() } else { format!("n = {size}") };
        format!("; largest deviation {}σ of both counts' Poisson noise ({name})", sig(z.abs(), 2))
    });
    (Verdict::of(ok), format!("{text} ({} grains in clusters of ≤ 7; {}){both}", sig(grains, 3), impacts(runs.len())))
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

/// Column or shell profile of a run as (lo, hi, compaction) per bin, the compaction being the
/// change of the bin's filling over the bed's mean filling, (φ_after − φ_before)/φ̄ — the paper's
/// "relative density, normalized to the average target density" [P Fig. 3] minus its value
/// before. Where the bed was uniform before, both have the same expectation; but grains that did
/// not move cancel exactly in the difference, so it is free of the initial packing's
/// bin-to-bin scatter (φ_before ranges 0.29–0.41 over the 1 µm bins of the 10 µm column), which
/// the paper's curves carry and a ratio after/before amplifies. Empty without the bed's mean
/// filling (`reference_filling`).
fn compactions(d: &Done, which: &str) -> Vec<(f64, f64, f64)> {
    let Some(mean) = mean_filling(d) else { return Vec::new() };
    profile(d, which).iter().map(|b| (b.0, b.1, (b.3 - b.2) / mean)).collect()
}

/// The bed's mean filling φ̄ before the impact (`analysis.structure.reference_filling`), the
/// normalisation of the density profiles [P Fig. 3].
fn mean_filling(d: &Done) -> Option<f64> {
    d.num("/analysis/structure/reference_filling").filter(|m| *m > 0.0)
}

/// Rule K for a bound the paper states over several of its runs (row 27's "at most one"): a
/// count of ours within the bound's Poisson 2σ, 2√max(bound, 1) [P §4.1].
fn within_counting_noise(ours: f64, paper: f64) -> bool {
    (ours - paper).abs() <= 2.0 * paper.max(1.0).sqrt()
}

/// How many σ apart our mean count over `runs` impacts and the paper's count of one run are,
/// with both counts' Poisson noise: (ours − paper)/√(ours/runs + max(paper, 1)) [P Table 1, §4.1].
fn count_deviation(ours: f64, runs: usize, paper: f64) -> f64 {
    (ours - paper) / (ours / runs.max(1) as f64 + paper.max(1.0)).sqrt()
}

/// Rule K for a count the paper reports from one run (Table 1, row 28b): within 2σ of
/// [`count_deviation`].
fn counts_agree(ours: f64, runs: usize, paper: f64) -> bool {
    count_deviation(ours, runs, paper).abs() <= 2.0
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
                // A value on the band's edge agrees: the margin absorbs the rounding of bin edges
                // (row 9b's layer of ten 1 µm bins against 10–15 µm), nothing more.
                c.verdict = Verdict::of((e.mean - paper).abs() <= band * (1.0 + 1e-9));
                c
            }
        }
    }
}

/// Every comparison of physics.md §10, in order.
pub fn comparisons(d: &Data) -> Vec<Comparison> {
    let mut out = Vec::new();
    setting::rows(d, &mut out);
    exemplary::rows(d, &mut out);
    crater::rows(d, &mut out);
    ejection::rows(d, &mut out);
    ejecta::rows(d, &mut out);
    numerics::rows(d, &mut out);
    out.extend(monomer::monomer_rows(d));
    out
}
