//! The time-resolved rows of the exemplary impact (physics.md §10 #7 and #12, [P §3.1, Figs. 1
//! and 3b]), from the states of one impact at several times: its `[[snapshots]]` runs (the same
//! seed and impact point run to an earlier time; the engine is deterministic, so each is exactly
//! the grid impact at that time) and the grid impact itself (20 µs).

use super::{Comparison, Data, Done, Verdict, cell_name, compactions, not_measured, plural, row};
use crate::identity::GRAIN_RADIUS_M;
use crate::report::stats::{overlap, short, sig, t975};

/// The states of the exemplary impact that has snapshots, by time: (t in s, state). The impact
/// is the one the earliest snapshot replays; its own grid run supplies the 20 µs state.
pub(super) fn series<'d>(d: &'d Data) -> Vec<(f64, &'d Done<'d>)> {
    let states = d.exemplary_states();
    let Some(first) = states.iter().find(|x| x.row.snapshot) else { return Vec::new() };
    let k = super::impact_key(first);
    states.into_iter().filter(|x| super::impact_key(x) == k).map(|x| (x.end_state_s(), x)).collect()
}

/// A row about the exemplary impact (N_p = 50, v = 150 m/s).
fn exemplary_row(id: &str, quantity: &str, paper: &str, rule: &'static str) -> Comparison {
    row(id, quantity, &cell_name(super::EXEMPLARY.0, super::EXEMPLARY.1), paper, rule)
}

/// One state of the exemplary impact for the timeline figure (Fig. 1 of the paper, in numbers).
#[derive(Debug, Clone, PartialEq)]
pub struct TimelinePoint {
    /// Time since launch (s).
    pub t_s: f64,
    /// Crater volume (m³).
    pub volume_m3: Option<f64>,
    /// Crater depth (m).
    pub depth_m: Option<f64>,
    /// Crater radius (m).
    pub radius_m: Option<f64>,
    /// Radius of the shell-compaction maximum (m).
    pub shell_peak_m: Option<f64>,
}

/// The states of the exemplary impact that has snapshot runs, by time (empty without them).
pub fn exemplary_timeline(rows: &[crate::store::JobRow]) -> Vec<TimelinePoint> {
    let d = Data::new(rows, &[], &[], 100);
    series(&d)
        .into_iter()
        .map(|(t, x)| TimelinePoint {
            t_s: t,
            volume_m3: x.row.volume_m3,
            depth_m: x.row.depth_m,
            radius_m: x.row.radius_m,
            shell_peak_m: shell_peak_radius_m(x),
        })
        .collect()
}

/// The paper's time-resolved statements cover its 20 µs runs: the states up to then (longer
/// snapshot runs, for the run-length check #37, are left out of #7 and #12).
pub const PAPER_END_S: f64 = 20.4e-6;

/// The states up to the paper's 20 µs of the impact with snapshots, or row `c` saying why they
/// cannot be used yet: no snapshots ("not measured yet"), snapshots before 20 µs still pending or
/// no 20 µs state of the replayed impact yet ("not yet run"). That state is its reference-mode
/// snapshot at 20 µs where the study has one ([`Data::exemplary_states`] keeps one state per
/// impact and time), else its grid run.
fn states_until_20us<'d>(d: &'d Data, c: &Comparison) -> Result<Vec<(f64, &'d Done<'d>)>, Box<Comparison>> {
    let s: Vec<_> = series(d).into_iter().filter(|(t, _)| *t <= PAPER_END_S).collect();
    let pending = d.exemplary_snapshots_pending_before(0.98 * 20e-6);
    let has_final = s.iter().any(|(t, _)| (*t - 20e-6).abs() <= 0.4e-6);
    let not_yet = |why: String| Err(Box::new(Comparison { ours: why, ..c.clone() }));
    match (s.iter().filter(|(_, x)| x.row.snapshot).count(), pending, has_final) {
        (0, 0, _) => Err(Box::new(not_measured(c.clone(), "needs snapshot runs of the exemplary impact (`[[snapshots]]` in the study file)"))),
        (_, p, _) if p > 0 => not_yet(format!("not yet run ({} of the exemplary impact pending)", plural(p, "snapshot run"))),
        (_, _, false) => not_yet("not yet run (no 20 µs state of the replayed impact: its grid run has not finished)".into()),
        _ => Ok(s),
    }
}

fn volume(x: &Done) -> Option<f64> {
    x.row.volume_m3.filter(|v| v.is_finite())
}

/// The crater volume of the replayed impact's 20 µs state (the reference of the
/// time-resolved rows), if positive.
fn final_volume(s: &[(f64, &Done)]) -> Option<f64> {
    s.iter().rev().find(|(t, _)| (*t - 20e-6).abs() <= 0.4e-6).and_then(|(_, x)| volume(x)).filter(|v| *v > 0.0)
}

/// Row 7: the projectile is destroyed by ~0.5 µs (at most half of its original contacts hold,
/// [`engine::analysis::projectile`]); the crater is complete at ~5 µs
/// (its volume first reaches 90 % of the 20 µs volume between 3 and 7.5 µs); small changes to
/// 10 µs and after (every later state within ±10 % of the 20 µs volume).
pub(super) fn timeline(d: &Data) -> Comparison {
    let c = exemplary_row("7", "timeline", "projectile destroyed by ~0.5 µs; crater complete at ~5 µs; small changes to 10 µs [P §3.1]", "Q");
    let s = match states_until_20us(d, &c) {
        Ok(s) => s,
        Err(row) => return *row,
    };
    let Some(v20) = final_volume(&s) else {
        return not_measured(c, "the 20 µs state has no crater volume");
    };
    let at_half = s.iter().find(|(t, _)| (*t - 0.5e-6).abs() <= 0.01e-6).map(|(_, x)| &x.result);
    let fate = |k: &str| at_half.and_then(|r| r.pointer(&format!("/analysis/projectile/{k}"))).and_then(|v| v.as_f64());
    let (Some(holding), Some(largest), Some(largest_initial)) = (fate("holding_fraction"), fate("largest_fragment"), fate("largest_initial"))
    else {
        return not_measured(c, "needs the state at 0.5 µs with the projectile's bonds (`analysis.projectile`)");
    };
    let ratios: Vec<(f64, f64)> = s.iter().filter_map(|(t, x)| Some((*t, volume(x)? / v20))).collect();
    let t90 = ratios.iter().find(|(_, r)| *r >= 0.9).map(|(t, _)| *t);
    let later_ok = t90.is_some_and(|t90| ratios.iter().filter(|(t, _)| *t >= t90).all(|(_, r)| (r - 1.0).abs() <= 0.1));
    let destroyed = holding <= 0.5;
    let complete = t90.is_some_and(|t| (3e-6 * 0.98..=7.5e-6 * 1.02).contains(&t));
    let curve = ratios
        .iter()
        .filter(|(t, _)| *t < 19.6e-6)
        .map(|(t, r)| format!("{} at {} µs", short(*r, 2), short(t * 1e6, 3)))
        .collect::<Vec<_>>()
        .join(", ");
    Comparison {
        ours: format!(
            "at 0.5 µs {} % of the projectile's contacts hold, largest piece {} grains (initially {}): {}; V/V(20 µs) = {curve}: 90 % first at {} µs; {} thereafter (1 impact)",
            short(holding * 100.0, 2),
            largest,
            largest_initial,
            if destroyed { "destroyed" } else { "not destroyed" },
            t90.map_or("—".into(), |t| short(t * 1e6, 3)),
            if later_ok { "within ±10 %" } else { "not within ±10 %" },
        ),
        verdict: Verdict::of(destroyed && complete && later_ok),
        value: t90,
        ..c
    }
}

/// Radius (m) of the shell-compaction maximum of a state: the vertex of the parabola through the
/// peak shell and its neighbours (the shells are 5 µm thick, coarser than the motion). `None`
/// when the maximum is in the first or the last shell: the profile (which ends at the periodic
/// cell's corner, L/√2, or the bed's floor; engines before 2026-12-14 stopped at half the box
/// side: `sweep reanalyze` extends their profiles) does not locate it.
fn shell_peak_radius_m(x: &Done) -> Option<f64> {
    shell_peak(x).ok()
}

/// As [`shell_peak_radius_m`], with the reason when there is none: `Err(true)` for a maximum in
/// the outermost shell, `Err(false)` for no profile or a maximum in the first shell.
fn shell_peak(x: &Done) -> Result<f64, bool> {
    let shells: Vec<(f64, f64)> = compactions(x, "shell_profile").iter().map(|b| (0.5 * (b.0 + b.1), b.2)).collect();
    let k = (0..shells.len()).max_by(|&a, &b| shells[a].1.total_cmp(&shells[b].1)).ok_or(false)?;
    if k == 0 || k + 1 == shells.len() {
        return Err(k + 1 == shells.len() && k > 0);
    }
    let ((x0, y0), (x1, y1), (x2, y2)) = (shells[k - 1], shells[k], shells[k + 1]);
    let h = x1 - x0;
    let curvature = y0 - 2.0 * y1 + y2;
    if (x2 - x1 - h).abs() > 1e-9 * h || curvature >= 0.0 {
        return Ok(x1);
    }
    Ok(x1 + 0.5 * h * (y0 - y2) / curvature)
}

/// Least-squares line y = a + b t: (b, standard error of b); at least three points.
pub fn slope(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    let n = points.len();
    if n < 3 {
        return None;
    }
    let (mt, my) = (points.iter().map(|p| p.0).sum::<f64>() / n as f64, points.iter().map(|p| p.1).sum::<f64>() / n as f64);
    let stt: f64 = points.iter().map(|p| (p.0 - mt) * (p.0 - mt)).sum();
    if stt <= 0.0 {
        return None;
    }
    let b = points.iter().map(|p| (p.0 - mt) * (p.1 - my)).sum::<f64>() / stt;
    let rss: f64 = points.iter().map(|p| (p.1 - my - b * (p.0 - mt)).powi(2)).sum();
    Some((b, (rss / (n - 2) as f64 / stt).sqrt()))
}

/// Whether the located maximum (time-ordered (t, r) points) comes to rest: from the earliest
/// time after which every radius is within 1 µm of the last one, on at least three states, having
/// moved before. (that time, the last radius, the mean speed until then).
fn stopping(points: &[(f64, f64)]) -> Option<(f64, f64, f64)> {
    let &(_, r_end) = points.last()?;
    let k = points.iter().rposition(|(_, r)| (r - r_end).abs() > 1e-6)? + 1;
    if points.len() - k < 3 {
        return None;
    }
    let ((t0, r0), (ts, rs)) = (points[0], points[k]);
    Some((ts, r_end, (rs - r0) / (ts - t0)))
}

/// Row 12: the speed of the shell-compaction maximum from 2 µs on [P §3.1: "This density maximum
/// travels outward with a speed of roughly 1–1.25 m/s"]: the slope of its radius against time,
/// with a Student-t 95 % interval; agrees if that interval overlaps 1–1.25 m/s.
pub(super) fn wave_speed(d: &Data) -> Comparison {
    let c = exemplary_row("12", "compaction-wave speed", "1–1.25 m/s (strongly subsonic) [P §3.1]", "T");
    let s = match states_until_20us(d, &c) {
        Ok(s) => s,
        Err(row) => return *row,
    };
    let peaks: Vec<(f64, Result<f64, bool>)> = s.iter().filter(|(t, _)| *t >= 1.96e-6).map(|(t, x)| (*t, shell_peak(x))).collect();
    let points: Vec<(f64, f64)> = peaks.iter().filter_map(|(t, p)| Some((*t, p.ok()?))).collect();
    let at_edge: Vec<String> = peaks.iter().filter(|(_, p)| *p == Err(true)).map(|(t, _)| format!("{} µs", short(t * 1e6, 3))).collect();
    let Some((b, se)) = slope(&points) else {
        let seen = points.iter().map(|(t, r)| format!("{} µm at {} µs", short(r * 1e6, 3), short(t * 1e6, 3))).collect::<Vec<_>>().join(", ");
        let edge = if at_edge.is_empty() {
            String::new()
        } else {
            format!("; at {} the maximum is in the outermost shell (the end of the profile), so its motion is not resolved", at_edge.join(", "))
        };
        return not_measured(c, &format!("needs the maximum located at three or more times from 2 µs on (located: {}){edge}", if seen.is_empty() { "none".into() } else { seen }));
    };
    let h = t975(points.len() - 2) * se;
    let track = points.iter().map(|(t, r)| format!("{} µm at {} µs", short(r * 1e6, 3), short(t * 1e6, 3))).collect::<Vec<_>>().join(", ");
    // A maximum that comes to rest is said as such: the fit's slope then averages a motion and a
    // standstill.
    // With the crater's volume then, against the 20 µs state's (the maximum rides the growing
    // crater's wall: results/analysis/directional-compaction-2026-12-14.txt).
    let v20 = final_volume(&s);
    let stop = stopping(&points).map_or(String::new(), |(t_stop, r_end, early)| {
        let v_then = s.iter().find(|(t, _)| (*t - t_stop).abs() <= 0.01 * t_stop).and_then(|(_, x)| volume(x));
        let crater = match (v_then, v20) {
            (Some(v), Some(v20)) => format!(" (when the crater has {} % of its 20 µs volume)", short(v / v20 * 100.0, 2)),
            _ => String::new(),
        };
        format!(
            "; it moves out at {} m/s until {} µs{crater}, then stays within 1 µm of {} µm",
            sig(early, 2),
            short(t_stop * 1e6, 3),
            short(r_end * 1e6, 3)
        )
    });
    Comparison {
        ours: format!(
            "{} m/s, 95 % interval [{}, {}] (maximum at {track}; 1 impact){stop}",
            sig(b, 3),
            sig(b - h, 3),
            sig(b + h, 3)
        ),
        verdict: Verdict::of(overlap((b - h, b + h), (1.0, 1.25))),
        value: Some(b),
        lo: Some(b - h),
        hi: Some(b + h),
        ..c
    }
}

/// Row 13: the displacement field of the slice [P §3.1, Fig. 4] — radial near the impact point
/// (median cosine to the outward direction ≥ cos 45°, `analysis.structure.displacement_pattern`),
/// downward outside the crater (≥ 90 % of the moved grains beyond the crater radius move down; the
/// rest would be a rim's uplift). From the latest state of the exemplary impacts that carries the
/// pattern: a 20 µs run, else the latest snapshot run (said in the text).
pub(super) fn displacement(d: &Data) -> Comparison {
    let c = exemplary_row("13", "displacement pattern", "radial near the crater, purely downward outside it; no rim [P §3.1, Fig. 4]", "Q");
    let states = d.exemplary_states();
    if states.is_empty() && d.exemplary_snapshots_pending() == 0 {
        return Comparison { ours: d.not_run(&[super::EXEMPLARY]), ..c };
    }
    let pattern = |x: &Done| x.result.pointer("/analysis/structure/displacement_pattern").filter(|p| p.is_object()).cloned();
    let Some((t, p)) = states.iter().rev().find_map(|x| Some((x.end_state_s(), pattern(x)?))) else {
        return not_measured(c, "no finished state of the exemplary impacts carries `analysis.structure.displacement_pattern` (engines before 2026-12-14 do not write it)");
    };
    let num = |k: &str| p.get(k).and_then(|v| v.as_f64());
    let (Some(cos), Some(down), Some(near), Some(outside)) =
        (num("near_median_cos_radial"), num("outside_downward_fraction"), num("near_moved"), num("outside_moved"))
    else {
        return not_measured(c, "the displacement pattern has no moved grains near the impact point or outside the crater");
    };
    let radial = cos >= std::f64::consts::FRAC_1_SQRT_2;
    let downward = down >= 0.9;
    Comparison {
        ours: format!(
            "at {} µs: near the impact point median cos(displacement, radial) = {} over {near} moved grains ({}); outside the crater {} % of {outside} moved grains move down ({}; 1 impact)",
            short(t * 1e6, 3),
            short(cos, 2),
            if radial { "radial" } else { "not radial" },
            short(down * 100.0, 3),
            if downward { "no uplift, no rim" } else { "uplift" },
        ),
        verdict: Verdict::of(radial && downward),
        value: Some(down),
        ..c
    }
}

/// Width of the rings in which row 32b counts the ejecta's origins (m): about a grain diameter.
const ORIGIN_RING_M: f64 = 2e-6;

/// Row 32b: where on the surface the ejecta come from [P §4.2: "The ejecta originate from an
/// annular region surrounding the projectile impact point", Fig. 11; §3.1: "Most ejection occurs
/// from the crater side walls and around the crater rim", in the energetic phase of Fig. 1c, while
/// the crater grows]: the lateral distance ρ of the initial position of every ejected target grain
/// (`ejecta.origin_radii_m`), pooled over the exemplary states at 20 µs, as origins per unit
/// surface area in rings of [`ORIGIN_RING_M`]. Agrees if they form an annulus around the impact
/// point: the densest ring lies outside the projectile's radius R_p = R (N_p/φ)^{1/3} (the N_p
/// grains cut from a bed of filling φ [P §2.1]), and the disk ρ < R_p under the projectile holds
/// less than half its density. Until 2026-12-24 the rule compared the ring 0.5–1.5 r with the
/// disk < 0.5 r, r the final crater radius; but the ejecta leave the growing crater, and their
/// ring lies at about 0.45 r (8–10 µm of r = 19.4 µm at the exemplary case, with none from under
/// the projectile).
pub(super) fn ejecta_origin(d: &Data) -> Comparison {
    let c = exemplary_row("32b", "ejecta origin: an annulus around the impact point (densest 2 µm ring of origins outside R_p; the disk under the projectile below half its density)", "annulus, walls and rim [P §3.1, §4.2, Fig. 11]", "Q");
    let runs = match d.exemplary_at(20e-6) {
        Ok(r) => r,
        Err(why) => return Comparison { ours: why, ..c },
    };
    let mut origins: Vec<f64> = Vec::new();
    let mut radii: Vec<f64> = Vec::new();
    let mut used = 0;
    for x in &runs {
        let Some(list) = crate::frame::ejecta_list(&x.result, "origin_radii_m").and_then(|v| v.as_array()) else {
            continue;
        };
        used += 1;
        origins.extend(list.iter().filter_map(|v| v.as_f64()));
        radii.extend(x.row.radius_m);
    }
    if origins.len() < 20 {
        return not_measured(c, "needs ≥ 20 ejected target grains with `ejecta.origin_radii_m` in the 20 µs states (engines before 2026-12-14 do not write it)");
    }
    let filling = runs.iter().find_map(|x| x.params.as_ref().map(|p| p.target.filling)).unwrap_or(0.36);
    let r_p = GRAIN_RADIUS_M * (runs[0].row.np as f64 / filling).cbrt();
    let rings = (origins.iter().fold(0.0, |m: f64, &o| m.max(o)) / ORIGIN_RING_M).floor() as usize + 1;
    let mut count = vec![0usize; rings];
    for &o in &origins {
        count[(o / ORIGIN_RING_M) as usize] += 1;
    }
    let area = |lo: f64, hi: f64| std::f64::consts::PI * (hi * hi - lo * lo);
    let density: Vec<f64> = (0..rings).map(|k| count[k] as f64 / area(k as f64 * ORIGIN_RING_M, (k + 1) as f64 * ORIGIN_RING_M)).collect();
    let k = (0..rings).max_by(|&a, &b| density[a].total_cmp(&density[b])).unwrap_or(0);
    let (lo, hi) = (k as f64 * ORIGIN_RING_M, (k + 1) as f64 * ORIGIN_RING_M);
    let under = origins.iter().filter(|&&o| o < r_p).count();
    let ratio = under as f64 / area(0.0, r_p) / density[k];
    let annulus = lo >= r_p && ratio < 0.5;
    origins.sort_by(f64::total_cmp);
    let median = origins[origins.len() / 2];
    let r = radii.iter().sum::<f64>() / radii.len().max(1) as f64;
    let in_r = |x: f64| if r > 0.0 { short(x / r, 2) } else { "?".into() };
    Comparison {
        ours: format!(
            "densest ring ρ = {}–{} µm ({}–{} R_p, {}–{} r): {} origins per 100 µm² (states pooled); under the projectile (ρ < R_p = {} µm) {} of {} ejected target grains, {} × that density; median ρ = {} µm ({} r; {})",
            short(lo * 1e6, 2),
            short(hi * 1e6, 2),
            short(lo / r_p, 2),
            short(hi / r_p, 2),
            in_r(lo),
            in_r(hi),
            short(density[k] * 1e-10, 2),
            short(r_p * 1e6, 2),
            under,
            origins.len(),
            short(ratio, 2),
            short(median * 1e6, 2),
            in_r(median),
            plural(used, "state")
        ),
        verdict: Verdict::of(annulus),
        value: Some(ratio),
        ..c
    }
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::store::JobRow;
    use serde_json::json;

    /// The parameters of impact 0 of the exemplary cell (seed 1, centre) run `steps` steps.
    fn params_json(steps: i64, extra: &[&str]) -> String {
        use crate::identity::{JobParams, TargetParams};
        let target = TargetParams { side_m: 7.07e-5, height_m: 7.07e-5, filling: 0.36, seed: 1, extra_args: vec![] };
        let extra_args = extra.iter().map(|s| s.to_string()).collect();
        let p = JobParams { target, np: 50, v_m_s: 150.0, shift_x_m: 0.0, shift_y_m: 0.0, seed: 1, steps: steps as u64, dt_s: 5e-11, extra_args };
        p.canonical_json(1)
    }

    /// A job of that impact (the columns from its parameters) with a result.
    pub(in crate::report::paper) fn job(steps: i64, snapshot: bool, state: &str, result: serde_json::Value) -> JobRow {
        let (np, v_m_s, shift_x_m, shift_y_m, seed, dt_s) = (50, 150.0, 0.0, 0.0, 1, 5e-11);
        JobRow {
            hash: format!("{steps}-{snapshot}"),
            params_json: params_json(steps, &[]),
            np,
            v_m_s,
            shift_x_m,
            shift_y_m,
            seed,
            steps,
            dt_s,
            state: state.into(),
            attempt: 1,
            failures: 0,
            last_error: None,
            position: steps,
            impact_index: 0,
            spectrum: false,
            snapshot,
            impact_energy_j: Some(2e-11),
            volume_m3: result["v"].as_f64(),
            depth_m: Some(1e-5),
            radius_m: Some(1e-5),
            aspect_ratio: Some(1.0),
            ellipsoid_volume_m3: None,
            ejecta_yield: Some(100.0),
            from_projectile: None,
            from_target: None,
            spectrum_u_j: None,
            mean_origin_depth_m: None,
            energy_fraction: None,
            target_grains: None,
            target_filling_factor: None,
            target_mean_coordination: None,
            surface_z_m: None,
            wall_s: None,
            particle_steps_per_s: None,
            engine_version: None,
            ingestions: Some(1),
            result_json: (state == "done").then(|| result.to_string()),
            box_limited: false,
        }
    }

    /// A state at `t_s`: crater volume `ratio` × 1e-15 m³, a fraction `fragment` of the
    /// projectile's bonds holding, shell compaction a parabola 0.25 − 1e9 (r − r_peak)² peaking at
    /// r_peak = 15 µm + speed × (t − 2 µs).
    fn state(t_s: f64, ratio: f64, fragment: f64, speed_m_s: f64) -> serde_json::Value {
        state_peaked(t_s, ratio, fragment, 15e-6 + speed_m_s * (t_s - 2e-6))
    }

    /// As [`state`], with the compaction maximum at `peak` (m).
    fn state_peaked(t_s: f64, ratio: f64, fragment: f64, peak: f64) -> serde_json::Value {
        let shells: Vec<_> = (0..16)
            .map(|k| {
                let (lo, hi) = (k as f64 * 5e-6, (k + 1) as f64 * 5e-6);
                let c = (0.25 - 1e9 * (0.5 * (lo + hi) - peak).powi(2)).max(-0.1);
                json!({"lo_m": lo, "hi_m": hi, "filling_initial": 0.36, "filling_final": 0.36 * (1.0 + c)})
            })
            .collect();
        let pattern = json!({"near_median_cos_radial": 0.8, "outside_downward_fraction": 0.95 - t_s * 1e3, "near_moved": 300, "outside_moved": 900});
        json!({"v": ratio * 1e-15, "run": {"simulated_s": t_s},
               "analysis": {"structure": {"shell_profile": shells, "reference_filling": 0.36, "displacement_pattern": pattern},
                            "projectile": {"holding_fraction": fragment, "largest_fragment": 7, "largest_initial": 40}}})
    }

    /// Row 37 from snapshot runs: the 4e5- and 1e6-step runs without fast mode form the pair;
    /// the shorter snapshots and the fast-mode grid impact (other arguments) do not.
    #[test]
    fn longer_runs_pair_the_long_snapshots() {
        let at = |steps: i64, snapshot: bool, extra: &[&str], depth: f64, volume: f64, y: f64| {
            let mut r = job(steps, snapshot, "done", json!({"v": volume, "run": {"simulated_s": steps as f64 * 5e-11}}));
            (r.params_json, r.depth_m, r.radius_m, r.ejecta_yield) = (params_json(steps, extra), Some(depth), Some(1e-5), Some(y));
            r
        };
        let rows = |long_volume: f64| {
            vec![
                at(400_000, false, &["--fast"], 1.2e-5, 2e-15, 300.0),
                at(10_000, true, &[], 0.2e-5, 0.1e-15, 10.0),
                at(400_000, true, &[], 1e-5, 1e-15, 100.0),
                at(1_000_000, true, &[], 1.05e-5, long_volume, 106.0),
            ]
        };
        let good = rows(1.01e-15);
        let c = super::super::numerics::longer_runs(&Data::new(&good, &[], &[], 100));
        let values: Vec<f64> = c.iter().map(|x| x.value.unwrap()).collect();
        for (v, want) in values.iter().zip([0.05, 0.01, 0.06]) {
            assert!((v - want).abs() < 1e-9, "{values:?}");
        }
        assert!(c.iter().all(|x| x.verdict == Verdict::Agrees && x.ours.ends_with("(1 pair)")), "{c:?}");
        let grown = rows(1.05e-15);
        assert_eq!(super::super::numerics::longer_runs(&Data::new(&grown, &[], &[], 100))[1].verdict, Verdict::Disagrees, "V +5 % > 2 × 2 %");
    }

    /// Row 12 when the maximum comes to rest (here at 33 µm from 5 µs on): the fit's verdict
    /// stands, and the text gives the speed until it stopped.
    #[test]
    fn a_maximum_that_stops_is_described() {
        let peak = |t_us: f64| (15.0 + 6.0 * (t_us - 2.0)).min(33.0) * 1e-6;
        let mut rows = vec![job(400_000, false, "done", state_peaked(20e-6, 1.0, 0.2, peak(20.0)))];
        for (&t, &r) in TIMES_US.iter().zip(&GROWTH) {
            rows.push(job((t * 2e4) as i64, true, "done", state_peaked(t * 1e-6, r, 0.2, peak(t))));
        }
        let w = wave_speed(&Data::new(&rows, &[], &[], 100));
        assert!(w.ours.ends_with("; it moves out at 6.0 m/s until 5 µs (when the crater has 93 % of its 20 µs volume), then stays within 1 µm of 33 µm"), "{}", w.ours);
        assert_eq!(stopping(&[(2e-6, 15e-6), (3e-6, 21e-6), (5e-6, 33e-6), (7.5e-6, 33.5e-6)]), None, "two states at rest are not enough");
        assert_eq!(stopping(&[(2e-6, 15e-6), (3e-6, 15.5e-6), (5e-6, 15.2e-6)]), None, "never moved");
    }

    /// Row 39: the mean over runs with Y ≥ 20 of the largest relative change of Y with the cut.
    #[test]
    fn cut_sensitivity_from_yields_by_cut() {
        let run = |y: [f64; 5]| {
            let cuts: Vec<_> = [3.0e-6, 3.5e-6, 5e-6, 7e-6, 10e-6].iter().zip(y).map(|(c, y)| json!({"cut_m": c, "yield": y})).collect();
            let mut r = job(400_000, false, "done", json!({"v": 1e-15, "analysis": {"ejecta": {"yield_by_cut": cuts}}}));
            r.hash = format!("{y:?}");
            r
        };
        // 4 % and 8 % largest changes; a run with Y = 10 at 3.5 µm does not count.
        let mut rows = vec![run([104.0, 100.0, 99.0, 98.0, 97.0]), run([205.0, 200.0, 196.0, 190.0, 184.0]), run([15.0, 10.0, 5.0, 2.0, 1.0])];
        // Three impacts of the cell; the second is seed 1 at the centre, the one snapshots replay.
        (rows[0].seed, rows[2].seed) = (2, 3);
        let c = super::super::numerics::cut_sensitivity(&Data::new(&rows, &[], &[], 100));
        assert!((c.value.unwrap() - 0.06).abs() < 1e-12, "{}", c.ours);
        assert_eq!(c.verdict, Verdict::Agrees);
        // The mean signed change per height: 3 µm +3.25 %, 5 µm −1.5 %, 7 µm −3.5 %, 10 µm −5.5 %.
        for part in ["2 runs", "3 µm +3.", "5 µm -1.5 %", "7 µm -3.5 %", "10 µm -5.5 %"] {
            assert!(c.ours.contains(part), "{part}: {}", c.ours);
        }
        let big = vec![run([130.0, 100.0, 99.0, 98.0, 97.0])];
        assert_eq!(super::super::numerics::cut_sensitivity(&Data::new(&big, &[], &[], 100)).verdict, Verdict::Disagrees);
        // A snapshot run of the exemplary impact to 50 µs (not a grid run: it does not enter the
        // mean) is compared with the 20 µs state: 2 % there against 8 % at 20 µs.
        let mut long = rows.clone();
        let cuts: Vec<_> = [3.0e-6, 3.5e-6, 5e-6, 7e-6, 10e-6].iter().zip([204.0, 200.0, 199.0, 198.0, 196.0]).map(|(c, y)| json!({"cut_m": c, "yield": y})).collect();
        long.push(job(1_000_000, true, "done", json!({"v": 1e-15, "run": {"simulated_s": 50e-6}, "analysis": {"ejecta": {"yield_by_cut": cuts}}})));
        let c = super::super::numerics::cut_sensitivity(&Data::new(&long, &[], &[], 100));
        assert!((c.value.unwrap() - 0.06).abs() < 1e-12, "{}", c.ours);
        assert!(c.ours.ends_with("; the exemplary impact run on to 50 µs: largest change 2 % there against 8 % at 20 µs"), "{}", c.ours);
        // A run measured in the bed's frame whose fixed-frame Y differs but whose engine did not
        // count the fixed frame's cuts measures another surface: left out of the mean, and said.
        let mut bed = run([300.0, 100.0, 90.0, 80.0, 70.0]);
        let mut result: serde_json::Value = serde_json::from_str(bed.result_json.as_deref().unwrap()).unwrap();
        result["ejecta"] = json!({"yield": 100});
        result["analysis"]["frames"] = json!({"measured_in": "bed", "other": {"frame": "lab", "yield": 90}});
        bed.result_json = Some(result.to_string());
        let mut mixed = rows.clone();
        mixed.push(bed);
        let c = super::super::numerics::cut_sensitivity(&Data::new(&mixed, &[], &[], 100));
        assert!((c.value.unwrap() - 0.06).abs() < 1e-12, "the bed-frame run left out: {}", c.ours);
        assert!(c.ours.contains("; 1 run whose counts are the bed frame's left out"), "{}", c.ours);
    }

    /// Row 32b: origins in a ring around the projectile's footprint agree, a plume from under it
    /// does not. N_p = 50 in a bed of φ = 0.36: R_p = 0.76 µm · (50/0.36)^{1/3} = 3.94 µm.
    /// - 40 origins evenly over 6–10 µm and 2 at 0.5 and 1.5 µm: the ring 6–8 µm holds 20 on
    ///   π(64 − 36) µm², 0.2274 per µm², the densest; the disk under the projectile 2 on
    ///   π 3.94² µm², 0.0410 per µm²: 0.180 × the ring, an annulus.
    /// - The same with 20 more within 3 µm: the ring 0–2 µm is the densest, no annulus.
    #[test]
    fn ejecta_origin_ring_against_centre() {
        let with = |radii: Vec<f64>| {
            let mut r = job(400_000, false, "done", json!({"v": 1e-15, "run": {"simulated_s": 20e-6}, "analysis": {"ejecta": {"origin_radii_m": radii}}}));
            r.radius_m = Some(19e-6);
            vec![r]
        };
        let ring: Vec<f64> = (0..40).map(|k| 6e-6 + (k as f64 + 0.5) * 0.1e-6).chain([0.5e-6, 1.5e-6]).collect();
        let c = ejecta_origin(&Data::new(&with(ring.clone()), &[], &[], 100));
        assert_eq!(c.verdict, Verdict::Agrees, "{}", c.ours);
        let r_p = 0.76e-6 * (50.0f64 / 0.36).cbrt();
        let expected = (2.0 / (std::f64::consts::PI * r_p * r_p)) / (20.0 / (std::f64::consts::PI * 28e-12));
        assert!((c.value.unwrap() - expected).abs() < 1e-9 && (expected - 0.180).abs() < 1e-3, "{} {expected}", c.ours);
        assert!(c.ours.starts_with("densest ring ρ = 6–8 µm"), "{}", c.ours);
        let plume: Vec<f64> = ring.into_iter().chain((0..20).map(|k| k as f64 * 0.15e-6)).collect();
        assert_eq!(ejecta_origin(&Data::new(&with(plume), &[], &[], 100)).verdict, Verdict::Disagrees);
    }

    const TIMES_US: [f64; 7] = [0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0];

    fn rows(ratios: [f64; 7], fragment: f64, speed: f64, last: &str) -> Vec<JobRow> {
        let mut rows = vec![job(400_000, false, "done", state(20e-6, 1.0, fragment, speed))];
        for (k, (&t, &r)) in TIMES_US.iter().zip(&ratios).enumerate() {
            let done = if k + 1 == TIMES_US.len() { last } else { "done" };
            rows.push(job((t * 2e4) as i64, true, done, state(t * 1e-6, r, fragment, speed)));
        }
        rows
    }

    const GROWTH: [f64; 7] = [0.05, 0.2, 0.5, 0.75, 0.93, 0.98, 1.01];

    /// The timeline and the wave speed from snapshot states of known shape; each statement of
    /// the timeline fails on its own when its number is off; pending snapshots say so.
    #[test]
    fn time_resolved_rows_from_snapshots() {
        let judge = |rows: &[JobRow]| {
            let d = Data::new(rows, &[], &[], 100);
            (timeline(&d), wave_speed(&d))
        };
        let good = rows(GROWTH, 0.2, 1.1, "done");
        let (t, w) = judge(&good);
        assert_eq!(t.verdict, Verdict::Agrees, "{}", t.ours);
        assert!((t.value.unwrap() - 5e-6).abs() < 1e-15, "90 % first reached at 5 µs");
        assert!(t.ours.starts_with("at 0.5 µs 20 % of the projectile's contacts hold, largest piece 7 grains (initially 40): destroyed"), "{}", t.ours);
        assert_eq!(w.verdict, Verdict::Agrees, "{}", w.ours);
        assert!((w.value.unwrap() - 1.1).abs() < 1e-9, "{}", w.ours);
        // The snapshots are not impacts of the cell.
        assert_eq!(Data::new(&good, &[], &[], 100).cell(50, 150.0).len(), 1);

        assert_eq!(judge(&rows(GROWTH, 0.8, 1.1, "done")).0.verdict, Verdict::Disagrees, "projectile intact");
        let late = [0.05, 0.2, 0.3, 0.4, 0.6, 0.8, 0.95];
        assert_eq!(judge(&rows(late, 0.2, 1.1, "done")).0.verdict, Verdict::Disagrees, "crater complete at 10 µs");
        let wobbly = [0.05, 0.2, 0.5, 0.95, 0.8, 0.98, 1.01];
        assert_eq!(judge(&rows(wobbly, 0.2, 1.1, "done")).0.verdict, Verdict::Disagrees, "not within ±10 % after t90");
        // At 5 m/s the maximum leaves the 80 µm profile before 20 µs: that state is not located
        // (its outermost shell) and drops out of the fit.
        let (_, beyond) = judge(&rows(GROWTH, 0.2, 5.0, "done"));
        assert!((beyond.value.unwrap() - 5.0).abs() < 1e-9 && !beyond.ours.contains("at 20 µs"), "{}", beyond.ours);
        let (_, fast) = judge(&rows(GROWTH, 0.2, 3.0, "done"));
        assert_eq!(fast.verdict, Verdict::Disagrees, "{}", fast.ours);
        assert!((fast.value.unwrap() - 3.0).abs() < 1e-9);

        // The displacement pattern of the latest state (20 µs: 0.93 move down) agrees; from the
        // 10 µs snapshot alone (0.94) too; a 20 µs state with 0.85 does not.
        let m = displacement(&Data::new(&good, &[], &[], 100));
        assert_eq!(m.verdict, Verdict::Agrees, "{}", m.ours);
        assert!(m.ours.starts_with("at 20 µs:") && (m.value.unwrap() - 0.93).abs() < 1e-12, "{}", m.ours);
        let early = displacement(&Data::new(&good[1..], &[], &[], 100));
        assert!(early.ours.starts_with("at 10 µs:"), "{}", early.ours);
        let mut uplift = good.clone();
        let mut raised = state(20e-6, 1.0, 0.2, 1.1);
        raised["analysis"]["structure"]["displacement_pattern"]["outside_downward_fraction"] = json!(0.85);
        uplift[0].result_json = Some(raised.to_string());
        assert_eq!(displacement(&Data::new(&uplift, &[], &[], 100)).verdict, Verdict::Disagrees);

        // A pending run-length snapshot (50 µs) does not hold the rows back, nor enter them.
        let mut long = good.clone();
        long.push(job(1_000_000, true, "pending", json!({})));
        let (t, w) = judge(&long);
        assert_eq!((t.verdict, w.verdict), (Verdict::Agrees, Verdict::Agrees), "{} / {}", t.ours, w.ours);
        long.pop();
        long.push(job(1_000_000, true, "done", state(50e-6, 1.5, 0.2, 3.0)));
        let (t, w) = judge(&long);
        assert_eq!((t.verdict, w.verdict), (Verdict::Agrees, Verdict::Agrees), "{} / {}", t.ours, w.ours);
        assert!((w.value.unwrap() - 1.1).abs() < 1e-9 && !t.ours.contains("50 µs"));

        let (t, w) = judge(&rows(GROWTH, 0.2, 1.1, "pending"));
        assert_eq!(t.verdict, Verdict::NotMeasured);
        assert!(t.ours.starts_with("not yet run (1 snapshot run of"), "{}", t.ours);
        assert_eq!(w.verdict, Verdict::NotMeasured);
    }

    /// A fast-mode grid run and the reference snapshot of the same impact both stand for 20 µs:
    /// one impact, the snapshot's state kept; a second impact (another seed and point) is another.
    #[test]
    fn a_fast_run_and_its_reference_snapshot_are_one_impact() {
        let fast = json!({"run": {"simulated_s": 12e-6, "early_stop": {"projected_to_s": 20e-6}}});
        let reference = json!({"run": {"simulated_s": 20e-6}});
        let mut second = job(400_000, false, "done", fast.clone());
        (second.hash, second.seed, second.shift_x_m) = ("impact-1".into(), 2, 3e-6);
        // The fast run listed first: the order of the rows does not decide which state is kept.
        let rows = [job(400_000, false, "done", fast), job(400_000, true, "done", reference), second];
        let d = Data::new(&rows, &[], &[], 100);
        let at = d.exemplary_at(20e-6).unwrap();
        let kept: Vec<(&str, bool)> = at.iter().map(|x| (x.row.hash.as_str(), x.row.snapshot)).collect();
        assert_eq!(kept, [("400000-true", true), ("impact-1", false)]);
        // The time series of the impact the snapshots replay: one 20 µs state, the simulated one.
        let s = series(&d);
        assert_eq!(s.iter().map(|(t, x)| (*t, x.row.hash.as_str())).collect::<Vec<_>>(), [(20e-6, "400000-true")]);
    }

    /// The slope and its standard error on points with known scatter: a perfect line has zero
    /// error; one outlier gives the textbook value.
    #[test]
    fn slope_of_a_line_and_its_error() {
        let line: Vec<(f64, f64)> = (0..5).map(|k| (k as f64, 2.0 + 0.5 * k as f64)).collect();
        let (b, se) = slope(&line).unwrap();
        assert!((b - 0.5).abs() < 1e-15 && se < 1e-15);
        // y = 0, 0, 1 at t = 0, 1, 2: b = 0.5, residuals 1/6, -1/3, 1/6 → RSS 1/6, se = sqrt(1/6 / 1 / 2).
        let (b, se) = slope(&[(0.0, 0.0), (1.0, 0.0), (2.0, 1.0)]).unwrap();
        assert!((b - 0.5).abs() < 1e-15);
        assert!((se - (1.0f64 / 12.0).sqrt()).abs() < 1e-15, "{se}");
        assert!(slope(&[(0.0, 0.0), (1.0, 1.0)]).is_none());
    }
}
