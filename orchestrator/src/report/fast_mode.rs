//! Fast mode's error measured in the study itself (issue 7).
//!
//! A fast-mode impact of the grid has a *reference* when the study also runs the same impact
//! (same target, N_p, v, impact point, seed, Δt, end time, and engine arguments but those of fast
//! mode) as a snapshot run without fast mode. At 50 ps a fast run is bit-identical to that run up
//! to its stop (README, "Fast mode"), so each of its early-stop checks (`run.early_stop_probes`:
//! the state then, free clusters carried ballistically and the bed with its drift to the end
//! time) set against the reference is exactly the error it would have had, had it stopped there;
//! its last check is its result. The bounds: V, d, r within 3 %, Y within 10 % of the
//! reference mode.

use super::paper::{Data, Done, cell_name};
use super::stats::{short, sig};
use crate::identity::{JobParams, parse_job_json};
use crate::store::JobRow;
use serde_json::Value;
use std::fmt::Write as _;

/// Engine arguments that make a run a fast-mode run, with the number of values each takes.
const FAST_ARGS: [(&str, usize); 3] = [("--fast", 0), ("--early-stop", 0), ("--early-stop-options", 1)];

/// The bounds of issue 7 on fast mode's relative error: V, d, r; Y.
const CRATER_BOUND: f64 = 0.03;
const YIELD_BOUND: f64 = 0.10;

/// Whether the arguments run fast mode.
pub(super) fn is_fast(args: &[String]) -> bool {
    without_fast(args).len() != args.len()
}

/// The arguments without those of fast mode.
fn without_fast(args: &[String]) -> Vec<&str> {
    let mut out = Vec::new();
    let mut skip = 0;
    for a in args {
        if skip > 0 {
            skip -= 1;
        } else if let Some((_, values)) = FAST_ARGS.iter().find(|(f, _)| f == a) {
            skip = *values;
        } else {
            out.push(a.as_str());
        }
    }
    out
}

/// Whether `reference` is the same impact as the fast-mode `fast`, run without fast mode.
fn is_reference_of(reference: &JobParams, fast: &JobParams) -> bool {
    is_fast(&fast.extra_args)
        && reference.extra_args.iter().map(String::as_str).eq(without_fast(&fast.extra_args))
        && JobParams { extra_args: fast.extra_args.clone(), ..reference.clone() } == *fast
}

/// Fast-mode grid impacts with a reference snapshot run in the study, finished or not:
/// (fast row, reference row), in queue order of the fast row.
fn planned(rows: &[JobRow]) -> Vec<(&JobRow, &JobRow)> {
    let parsed: Vec<(&JobRow, JobParams)> =
        rows.iter().filter_map(|r| parse_job_json(&r.params_json).ok().map(|(_, p)| (r, p))).collect();
    let mut out = Vec::new();
    for (f, fp) in parsed.iter().filter(|(r, p)| !r.snapshot && is_fast(&p.extra_args)) {
        if let Some((s, _)) = parsed.iter().find(|(r, p)| r.snapshot && is_reference_of(p, fp)) {
            out.push((*f, *s));
        }
    }
    out.sort_by_key(|(f, _)| f.position);
    out
}

/// The finished pairs: (fast run, its reference).
fn finished<'d, 'a>(data: &'d Data<'a>) -> Vec<(&'d Done<'a>, &'d Done<'a>)> {
    let mut out = Vec::new();
    for d in &data.done {
        let Some(p) = &d.params else { continue };
        let reference = data.snapshots.iter().find(|s| s.params.as_ref().is_some_and(|q| is_reference_of(q, p)));
        if let Some(s) = reference {
            out.push((d, s));
        }
    }
    out
}

/// `a / b − 1`, where both are measured and `b` is not zero.
fn rel(a: Option<f64>, b: Option<f64>) -> Option<f64> {
    match (a, b) {
        (Some(a), Some(b)) if b != 0.0 && a.is_finite() && b.is_finite() => Some(a / b - 1.0),
        _ => None,
    }
}

fn percent(x: Option<f64>) -> String {
    x.map_or("–".into(), |x| format!("{:+.1} %", 100.0 * x))
}

/// The run-mode row's note: each finished pair as "; fast against its reference run …: V ±x %, d, r, Y".
pub(super) fn summary(data: &Data) -> String {
    let mut out = String::new();
    for (d, s) in finished(data) {
        let Some(p) = &d.params else { continue };
        let (f, r) = (d.row, s.row);
        let _ = write!(
            out,
            "; fast against its reference run in this study ({}, impact {}, stopped at {} µs): V {}, d {}, r {}, Y {}",
            cell_name(p.np, p.v_m_s),
            f.impact_index,
            sig(d.simulated_s() * 1e6, 3),
            percent(rel(f.volume_m3, r.volume_m3)),
            percent(rel(f.depth_m, r.depth_m)),
            percent(rel(f.radius_m, r.radius_m)),
            percent(rel(f.ejecta_yield, r.ejecta_yield))
        );
    }
    out
}

/// One early-stop check of a fast run: step, unsettled kinetic energy (of E_tot), V, d, r, Y
/// of the projected state (None before the kinetic criterion let it measure).
struct Check {
    step: u64,
    kinetic: Option<f64>,
    crater: Option<[f64; 3]>,
    yield_grains: Option<f64>,
}

fn checks(result: &Value) -> Vec<Check> {
    let probes = result
        .pointer("/run/early_stop_probes")
        .or_else(|| result.pointer("/run/early_stop/probes"))
        .and_then(Value::as_array);
    probes
        .into_iter()
        .flatten()
        .filter_map(|p| {
            let crater = p.get("crater").and_then(Value::as_array).and_then(|c| {
                let v: Vec<f64> = c.iter().filter_map(Value::as_f64).collect();
                (v.len() == 3).then(|| [v[0], v[1], v[2]])
            });
            Some(Check {
                step: p.get("step")?.as_u64()?,
                kinetic: p.get("bed_kinetic_fraction").and_then(Value::as_f64),
                crater,
                yield_grains: p.get("yield_grains").and_then(Value::as_f64),
            })
        })
        .collect()
}

/// The section "Fast mode's error in this study": for each finished pair, every check of the
/// fast run against the reference; then the pairs still waiting.
pub(super) fn section(rows: &[JobRow], data: &Data) -> String {
    let planned = planned(rows);
    if planned.is_empty() {
        return String::new();
    }
    let mut o = String::new();
    let _ = writeln!(o, "## Fast mode's error in this study\n");
    let _ = writeln!(
        o,
        "A fast-mode run stops once crater and ejecta have settled and carries the free ejecta ballistically, and the bed with its drift, to the end time (issue 7). At 50 ps it is bit-identical to the same impact run in full up to its stop, so each of its checks — the state at that time, projected to the end time (`run.early_stop_probes`) — set against the same impact run without fast mode (a snapshot run of this study) is exactly the error it would have had, had it stopped there; the last check is its result. Bounds of issue 7: V, d, r within {} %, Y within {} %. The checks before the bed's kinetic energy fell below the criterion measured no crater and are left out.\n",
        100.0 * CRATER_BOUND,
        100.0 * YIELD_BOUND
    );
    let done = finished(data);
    for (d, s) in &done {
        let Some(p) = &d.params else { continue };
        let dt = p.dt_s;
        let (r, f) = (s.row, d.row);
        let _ = writeln!(
            o,
            "### {}, impact {}: stopped at {} µs, reference run to {} µs\n",
            cell_name(p.np, p.v_m_s),
            f.impact_index,
            short(d.simulated_s() * 1e6, 3),
            short(s.simulated_s() * 1e6, 3)
        );
        let _ = writeln!(
            o,
            "Reference: V = {} µm³, d = {} µm, r = {} µm, Y = {}.\n",
            r.volume_m3.map_or("–".into(), |v| sig(v * 1e18, 4)),
            r.depth_m.map_or("–".into(), |v| sig(v * 1e6, 4)),
            r.radius_m.map_or("–".into(), |v| sig(v * 1e6, 4)),
            r.ejecta_yield.map_or("–".into(), |v| format!("{v}"))
        );
        let _ = writeln!(o, "| check at (µs) | unsettled kinetic energy (E_tot) | V | d | r | Y | within the bounds |");
        let _ = writeln!(o, "|---|---|---|---|---|---|---|");
        let all = checks(&d.result);
        let stop = d.result.pointer("/run/early_stop/step").and_then(Value::as_u64);
        for c in all.iter().filter(|c| c.crater.is_some()) {
            let [v, depth, radius] = c.crater.expect("filtered");
            let errs = [rel(Some(v), r.volume_m3), rel(Some(depth), r.depth_m), rel(Some(radius), r.radius_m)];
            let y = rel(c.yield_grains, r.ejecta_yield);
            let within = errs.iter().all(|e| e.is_some_and(|e| e.abs() <= CRATER_BOUND)) && y.is_some_and(|y| y.abs() <= YIELD_BOUND);
            let _ = writeln!(
                o,
                "| {}{} | {} | {} | {} | {} | {} | {} |",
                short(c.step as f64 * dt * 1e6, 3),
                if Some(c.step) == stop { " (stop)" } else { "" },
                c.kinetic.map_or("–".into(), |k| format!("{k:.2e}")),
                percent(errs[0]),
                percent(errs[1]),
                percent(errs[2]),
                percent(y),
                if within { "yes" } else { "no" }
            );
        }
        if all.iter().all(|c| c.crater.is_none()) {
            let _ = writeln!(
                o,
                "| {} (end) | – | {} | {} | {} | {} | (no checks recorded) |",
                short(d.simulated_s() * 1e6, 3),
                percent(rel(f.volume_m3, r.volume_m3)),
                percent(rel(f.depth_m, r.depth_m)),
                percent(rel(f.radius_m, r.radius_m)),
                percent(rel(f.ejecta_yield, r.ejecta_yield)),
            );
        }
        o.push('\n');
    }
    let waiting: Vec<String> = planned
        .iter()
        .filter(|(f, s)| f.state != "done" || s.state != "done")
        .map(|(f, s)| {
            let what = match (f.state == "done", s.state == "done") {
                (true, false) => "its reference run is not finished",
                (false, true) => "the fast run is not finished",
                _ => "neither run is finished",
            };
            format!("{}, impact {} ({what})", cell_name(f.np as u32, f.v_m_s), f.impact_index)
        })
        .collect();
    if !waiting.is_empty() {
        let _ = writeln!(o, "Waiting: {}.\n", waiting.join("; "));
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identity::TargetParams;

    fn params(steps: u64, extra: &[&str]) -> JobParams {
        let target = TargetParams { side_m: 7.07e-5, height_m: 7.07e-5, filling: 0.36, seed: 1, extra_args: vec![] };
        let extra_args = extra.iter().map(|s| s.to_string()).collect();
        JobParams { target, np: 50, v_m_s: 25.0, shift_x_m: 0.0, shift_y_m: 0.0, seed: 1, steps, dt_s: 5e-11, extra_args }
    }

    /// The reference is the same impact without the fast-mode arguments (and their values), to
    /// the same end time; other arguments must agree, in order.
    #[test]
    fn a_reference_is_the_same_impact_without_fast_mode() {
        let model = ["--contact-options", "{\"sliding_yield_factor\": 0.1}"];
        let fast = params(400_000, &["--fast", model[0], model[1]]);
        let quick = params(400_000, &["--early-stop-options", "{\"check_every_s\": 5e-7}", model[0], model[1]]);
        assert!(is_reference_of(&params(400_000, &model), &fast));
        assert!(is_reference_of(&params(400_000, &model), &quick), "the option's value goes with it");
        assert!(!is_reference_of(&params(200_000, &model), &fast), "another end time");
        assert!(!is_reference_of(&params(400_000, &[]), &fast), "another model");
        assert!(!is_reference_of(&params(400_000, &model), &params(400_000, &model)), "a reference run has no reference");
        assert!(!is_reference_of(&fast, &fast), "a fast run is no reference");
    }
}
