//! Tests of the rows on the exemplary impact's compaction (9–10), the states of its figure,
//! the increase of the depth of origin (35e), the count of reflected grains (27) and net growth (26), on
//! synthetic job rows.

use super::timeline::tests::job;
use super::{Data, Verdict};
use crate::store::JobRow;
use serde_json::json;

/// A run whose column (10 µm wide, 1 µm bins, φ 0.36 before) holds `compaction(k)` in bin k
/// after, with its crater floor at 9.5 µm (bins 10 on are below it).
fn column_run(compaction: impl Fn(usize) -> f64) -> JobRow {
    column_state(400_000, false, compaction)
}

/// As [`column_run`], a run of `steps` (a snapshot or not) whose state is at steps × 50 ps.
fn column_state(steps: i64, snapshot: bool, compaction: impl Fn(usize) -> f64) -> JobRow {
    let bins: Vec<_> = (0..40)
        .map(|k| json!({"lo_m": k as f64 * 1e-6, "hi_m": (k + 1) as f64 * 1e-6, "filling_initial": 0.36, "filling_final": 0.36 * (1.0 + compaction(k))}))
        .collect();
    let structure = json!({"column_profile": bins, "column_width_m": 10e-6, "reference_filling": 0.36});
    let mut r = job(steps, snapshot, "done", json!({"run": {"simulated_s": steps as f64 * 5e-11}, "analysis": {"structure": structure}}));
    r.depth_m = Some(9.5e-6);
    r
}

/// Rows 9a and 9b at a state of 2 µs: a layer of +20 % in the 10 bins below the floor is the
/// paper's "around 20 % [...] 10–15 µm in thickness" — its width of whole bins, 10 µm, on the
/// band's edge, agrees (the rounding of bin edges does not decide); 9 bins do not.
#[test]
fn a_ten_micron_layer_of_twenty_percent_agrees_with_rows_9a_and_9b() {
    let verdicts = |bins: usize| {
        let rows = [column_state(400_000, false, |_| 0.0), column_state(40_000, true, |k| if (10..10 + bins).contains(&k) { 0.2 } else { 0.0 })];
        let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
        let of = |id: &str| all.iter().find(|c| c.id == id).map(|c| (c.verdict, c.value)).unwrap();
        (of("9a"), of("9b"))
    };
    let ((v9a, peak), (v9b, width)) = verdicts(10);
    assert_eq!((v9a, v9b), (Verdict::Agrees, Verdict::Agrees), "{peak:?} {width:?}");
    assert!((peak.unwrap() - 0.2).abs() < 1e-9 && (width.unwrap() - 10e-6).abs() < 1e-12, "{peak:?} {width:?}");
    let ((v9a, _), (v9b, width)) = verdicts(9);
    assert_eq!((v9a, v9b), (Verdict::Agrees, Verdict::Disagrees), "{width:?}");
}

/// Rows 9–10 read the 5 µm running mean below the floor: a layer of +30 % in bins 10–19
/// with a +80 % spike in bin 14, a +4 % tail in bins 20–29, and a +300 % bin above the floor
/// (bin 5, which does not count).
/// - Peak: the windows over the spike hold (4 · 0.3 + 0.8)/5 = 0.40.
/// - Layer at ≥ 0.20: bin 10's window, cut at the floor, holds 0.3; bin 18's (bins 16–20)
///   (4 · 0.3 + 0.04)/5 = 0.248; bin 19's (17–21) (3 · 0.3 + 2 · 0.04)/5 = 0.196 < 0.20:
///   bins 10–18, 9 µm.
/// - Deepest ≥ 2 %: bin 29's window (27–31) holds 3 · 0.04/5 = 0.024, bin 30's 0.016: the
///   bottom of bin 29, 30 µm.
#[test]
fn column_compaction_reads_the_running_mean_below_the_floor() {
    let rows = [column_run(|k| match k {
        5 => 3.0,
        14 => 0.8,
        10..=19 => 0.3,
        20..=29 => 0.04,
        _ => 0.0,
    })];
    let d = Data::new(&rows, &[], &[], 100);
    let (peak, width, deepest) = super::exemplary::column_compaction(&d.done[0]).unwrap();
    assert!((peak - 0.40).abs() < 1e-12, "{peak}");
    assert!((width - 9e-6).abs() < 1e-12, "{width}");
    assert!((deepest - 30e-6).abs() < 1e-12, "{deepest}");
}

/// The figure's states: one per time, the reference-mode snapshot where the grid's run ends
/// at the same time, with φ_after/φ̄ per bin and 1 + the running mean below the floor.
#[test]
fn profiles_take_one_state_per_time_the_snapshot_first() {
    let rows = [column_state(400_000, false, |_| 0.5), column_state(400_000, true, |k| if k >= 10 { 0.2 } else { 0.0 }), column_state(40_000, true, |_| 0.1)];
    let p = super::exemplary_profiles(&rows);
    assert_eq!(p.iter().map(|s| (s.t_s * 1e7).round()).collect::<Vec<_>>(), vec![20.0, 200.0]);
    let late = &p[1];
    assert!((late.column[15].1 - 1.2).abs() < 1e-12 && (late.column[5].1 - 1.0).abs() < 1e-12, "{:?}", late.column[15]);
    // Bins 10–39 lie below the floor (9.5 µm); their running mean is 0.2 throughout.
    assert_eq!(late.column_mean.len(), 30);
    assert!(late.column_mean.iter().all(|q| (q.1 - 1.2).abs() < 1e-12) && (late.column_mean[0].0 - 10.5e-6).abs() < 1e-12);
}

/// Row 35e from per-run depths of origin: at 25 m/s two impacts at ∓0.1 µm (ejecta standard
/// errors 0.09 µm), mean 0 with the impacts' scatter 0.1414/√2 = 0.1 µm (larger than the
/// counting error √2 · 0.09/2 = 0.064); at 150 m/s one at 0.45 ± 0.05 µm. The increase is
/// 0.45 ± 0.1118 µm against 0.43 ± 0.0860: band 1.96 · 0.14107 = 0.2765 µm, agrees; at 0.9 µm
/// it does not.
#[test]
fn origin_depth_increase_combines_both_cells_errors() {
    let run = |v: f64, seed: i64, depth_um: f64, se_um: f64| {
        let mut r = job(400_000, false, "done", json!({"ejecta": {"origin_depth_stderr_m": se_um * 1e-6}}));
        (r.v_m_s, r.seed, r.hash, r.mean_origin_depth_m) = (v, seed, format!("{v}-{seed}"), Some(depth_um * 1e-6));
        r
    };
    let increase = |fast_um: f64| {
        let rows = [run(25.0, 1, -0.1, 0.09), run(25.0, 2, 0.1, 0.09), run(150.0, 1, fast_um, 0.05)];
        super::ejecta::origin_depth_increase(&Data::new(&rows, &[], &[], 100))
    };
    let c = increase(0.45);
    assert_eq!(c.verdict, Verdict::Agrees, "{}", c.ours);
    assert!((c.value.unwrap() - 0.45e-6).abs() < 1e-15 && c.ours.starts_with("0.45 ± 0.112 µm") && c.ours.ends_with("band ±0.276 µm)"), "{}", c.ours);
    assert!((c.hi.unwrap() - c.lo.unwrap() - 2.0 * 1.96 * 0.1e-6f64.hypot(0.05e-6)).abs() < 1e-15);
    assert_eq!(increase(0.9).verdict, Verdict::Disagrees);
}

/// Row 27 judges the reflected grains as a count (≤ 1 + 2√1 = 3 per run) and Y > 100 as
/// stated.
#[test]
fn row_27_counts_reflected_grains_within_poisson_noise() {
    let verdict = |reflected: f64, y: f64| {
        let mut r = job(400_000, false, "done", json!({}));
        (r.v_m_s, r.from_projectile, r.ejecta_yield) = (100.0, Some(reflected), Some(y));
        let rows = [r];
        let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
        all.iter().find(|c| c.id == "27").map(|c| c.verdict).unwrap()
    };
    assert_eq!(verdict(3.0, 150.0), Verdict::Agrees);
    assert_eq!(verdict(4.0, 150.0), Verdict::Disagrees);
    assert_eq!(verdict(0.0, 100.0), Verdict::Disagrees);
}

/// Row 28b: the paper's 3 reflected grains are one run's count, so ours (one run) agrees within
/// 2√(ours + 3): 10 (7 ≤ 7.2) does, 11 (8 > 7.5) does not.
#[test]
fn row_28b_compares_two_single_run_counts() {
    let verdict = |reflected: f64| {
        let mut r = job(400_000, false, "done", json!({}));
        (r.np, r.v_m_s, r.from_projectile, r.hash) = (5, 100.0, Some(reflected), "r28".into());
        let rows = [r];
        let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
        all.iter().find(|c| c.id == "28b").map(|c| c.verdict).unwrap()
    };
    assert_eq!((verdict(0.0), verdict(10.0), verdict(11.0)), (Verdict::Agrees, Verdict::Agrees, Verdict::Disagrees));
}

/// Row 9a's counting noise: the peak window (bins 12–16 around the spike, 5 µm of a 10 µm
/// column) holds φ = 0.36·1.40 after: N = 0.504 · 500 µm³ / (4π/3 · 0.76³ µm³) = 137.1
/// grains, σ = 1.40/√N = 0.1196.
#[test]
fn column_peak_counting_noise() {
    let rows = [column_run(|k| match k {
        14 => 0.8,
        10..=19 => 0.3,
        _ => 0.0,
    })];
    let d = Data::new(&rows, &[], &[], 100);
    let (sigma, n) = super::exemplary::column_peak_noise(&d.done[0]).unwrap();
    let grain = 4.0 / 3.0 * std::f64::consts::PI * 0.76e-6f64.powi(3);
    let n_expected = 0.36 * 1.40 * 5e-16 / grain;
    assert!((n - n_expected).abs() < 1e-9 && (n - 137.1).abs() < 0.1, "{n}");
    assert!((sigma - 1.40 / n_expected.sqrt()).abs() < 1e-12 && (sigma - 0.1196).abs() < 1e-3, "{sigma}");
}

/// Row 24: the mean of Y N_p^{1/3} Ω / V over the resolved craters above 2000 Ω, the box-limited
/// one (its V truncated) left out, with the mean at each speed.
#[test]
fn the_yield_volume_ratio_leaves_box_limited_craters_out_and_shows_each_speed() {
    let omega = crate::plot::omega_m3(0.36);
    let volume = 4000.0 * omega;
    let run = |v: f64, ratio: f64, box_limited: bool| {
        let mut r = job(400_000, false, "done", json!({"v": volume}));
        r.v_m_s = v;
        r.ejecta_yield = Some(ratio * volume / (omega * 50f64.cbrt()));
        r.box_limited = box_limited;
        r.hash = format!("{v}-{ratio}-{box_limited}");
        r
    };
    let rows = [run(25.0, 0.2, false), run(150.0, 0.3, false), run(150.0, 5.0, true)];
    let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
    let c = all.iter().find(|c| c.id == "24").unwrap();
    assert!((c.value.unwrap() - 0.25).abs() < 1e-12, "{:?}", c.value);
    assert!(c.ours.starts_with("0.25") && c.ours.contains("(2 runs); by speed (mean, v, runs): 0.20 (25 m/s, 1), 0.30 (150, 1)"), "{}", c.ours);
}

/// Row 21: the resolved crater of smallest E_tot, read against 5 R with row 20a's 15 % scatter:
/// 5.01 R and 5.7 R agree, 5.8 R does not; a smaller impact without a resolved crater is named
/// and does not count.
#[test]
fn the_smallest_resolved_crater_is_a_few_grain_radii_within_the_scatter() {
    let r_grain = 0.76e-6;
    let verdict = |radius_in_r: f64| {
        let run = |energy_j: f64, radius_m: f64, depth_m: f64| {
            let mut r = job(400_000, false, "done", json!({"v": 1e-16}));
            r.impact_energy_j = Some(energy_j);
            r.v_m_s = energy_j * 1e13;
            (r.radius_m, r.depth_m) = (Some(radius_m), Some(depth_m));
            r.hash = format!("{energy_j}");
            r
        };
        let rows = [run(9e-13, radius_in_r * r_grain, 3.4 * r_grain), run(2e-12, 8.0 * r_grain, 4.0 * r_grain), run(4e-13, 0.0, 0.0)];
        let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
        let c = all.iter().find(|c| c.id == "21").unwrap().clone();
        assert!(c.conditions.contains("E_tot = 9.00e-13 J") && c.ours.contains("1 run of smaller E_tot left no resolved crater"), "{c:?}");
        c.verdict
    };
    assert_eq!(verdict(5.01), Verdict::Agrees);
    assert_eq!(verdict(5.7), Verdict::Agrees);
    assert_eq!(verdict(5.8), Verdict::Disagrees);
}

/// Row 18: the largest cell mean over every cell decides; the text adds the largest over the cells
/// whose aspect ratio the paper studied (N_p < 100, and N_p ≥ 100 only up to 25 m/s [P §3.3]).
#[test]
fn the_largest_aspect_ratio_also_reads_the_cells_the_paper_studied() {
    let run = |np: i64, v: f64, ratio: f64| {
        let mut r = job(400_000, false, "done", json!({"v": 1e-14}));
        (r.np, r.v_m_s) = (np, v);
        (r.depth_m, r.radius_m, r.aspect_ratio) = (Some(ratio * 1e-5), Some(1e-5), Some(ratio));
        r.hash = format!("{np}-{v}");
        r
    };
    let row_18 = |rows: &[JobRow]| super::comparisons(&Data::new(rows, &[], &[], 100)).into_iter().find(|c| c.id == "18").unwrap();
    let c = row_18(&[run(300, 75.0, 2.01), run(50, 150.0, 1.62), run(500, 25.0, 1.65), run(500, 10.0, 0.8)]);
    assert_eq!(c.verdict, Verdict::Disagrees);
    assert!(c.ours.starts_with("2.01 at N_p = 300, v = 75 m/s (over 4 cells); 1.65 at N_p = 500, v = 25 m/s over the cells whose aspect ratio the paper studied"), "{}", c.ours);
    // Where every cell is one the paper studied, there is nothing to add.
    let c = row_18(&[run(50, 150.0, 1.62), run(500, 25.0, 1.65)]);
    assert_eq!((c.verdict, c.ours.as_str()), (Verdict::Agrees, "1.65 at N_p = 500, v = 25 m/s (over 2 cells)"));
}

/// Row 20b: every cell of N_p = 30–50 at v = 100–200 m/s the study runs must be deep (cell mean
/// d/r > 1); a box-limited crater has no d/r, a pending cell is named, a cell outside the grid is
/// not asked for.
#[test]
fn deep_craters_read_the_largest_fastest_cells_the_paper_studied() {
    let run = |np: i64, v: f64, ratio: f64, state: &str| {
        let mut r = job(400_000, false, state, json!({"v": 1e-14}));
        (r.np, r.v_m_s) = (np, v);
        (r.depth_m, r.radius_m, r.aspect_ratio) = (Some(ratio * 1e-5), Some(1e-5), Some(ratio));
        r.hash = format!("{np}-{v}-{ratio}");
        r
    };
    let row_20b = |rows: &[JobRow]| super::comparisons(&Data::new(rows, &[], &[], 100)).into_iter().find(|c| c.id == "20b").unwrap();
    let mut bottomed = run(30, 150.0, 2.1, "done");
    bottomed.box_limited = true;
    // Two impacts at N_p = 50, 100 m/s: their mean, 1.2, is the smallest.
    let rows = vec![run(30, 100.0, 1.54, "done"), run(50, 150.0, 1.62, "done"), run(50, 100.0, 1.1, "done"), run(50, 100.0, 1.3, "done"), bottomed, run(50, 200.0, 1.0, "pending"), run(500, 200.0, 0.5, "done")];
    let c = row_20b(&rows);
    assert_eq!(c.verdict, Verdict::Agrees, "{}", c.ours);
    assert!((c.value.unwrap() - 1.2).abs() < 1e-12);
    assert_eq!(
        c.ours,
        "smallest d/r 1.20 at N_p = 50, v = 100 m/s over 3 cells (d/r (N_p, v): 1.54 (30, 100), 1.20 (50, 100), 1.62 (50, 150)); \
         no resolved crater at N_p = 30, v = 150 m/s; not yet run (N_p = 50, v = 200 m/s: 1 pending)"
    );
    // One shallow cell among them is enough to disagree.
    let mut shallow = rows.clone();
    shallow[0].aspect_ratio = Some(0.95);
    let c = row_20b(&shallow);
    assert_eq!((c.verdict, c.value), (Verdict::Disagrees, Some(0.95)), "{}", c.ours);
}

/// Rows 38a–d pool the relative variance over the cells with several impacts, each about its own
/// cell's mean: depths 1.0, 1.2 µm (mean 1.1) and 2.0, 2.0, 2.6 µm (mean 2.2) leave squared
/// relative deviations 2 (1/11)² and 2 (1/11)² + (2/11)², s² = (8/121) / 3 dof, s = 14.85 %; a
/// single-impact cell adds nothing.
#[test]
fn shift_scatter_pools_the_cells_variances() {
    let run = |np: i64, depth_um: f64, y: f64, k: usize| {
        let mut r = job(400_000, false, "done", json!({"v": 1e-14}));
        (r.np, r.v_m_s, r.hash) = (np, 50.0, format!("{np}-{k}"));
        (r.depth_m, r.radius_m, r.ejecta_yield) = (Some(depth_um * 1e-6), Some(1e-5), Some(y));
        r
    };
    let rows = [run(10, 1.0, 100.0, 0), run(10, 1.2, 100.0, 1), run(20, 2.0, 90.0, 0), run(20, 2.0, 100.0, 1), run(20, 2.6, 110.0, 2), run(30, 9.0, 5.0, 0)];
    let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
    let get = |id: &str| all.iter().find(|c| c.id == id).unwrap().clone();
    let depth = get("38a");
    let want = (8.0f64 / 121.0 / 3.0).sqrt();
    assert!((depth.value.unwrap() - want).abs() < 1e-12 && (want - 0.14845).abs() < 1e-4, "{}", depth.ours);
    assert_eq!((depth.verdict, depth.ours.as_str()), (Verdict::Disagrees, "15 % (2 cells, 3 degrees of freedom)"));
    // Yields: 0 in the first cell, ±10 % in the second: s² = 0.02 / 3, 8.2 % against the paper's 15 %.
    let y = get("38d");
    assert!((y.value.unwrap() - (0.02f64 / 3.0).sqrt()).abs() < 1e-12, "{}", y.ours);
    assert_eq!(y.verdict, Verdict::Agrees);
}

/// Rule C takes one cell's SE of crater geometry from the relative scatter pooled over the cells
/// with several impacts: d/r 1.58, 1.66 in the exemplary cell and 1.0, 1.1, 1.2 in another pool
/// s² = (2 (0.04/1.62)² + 2 (0.1/1.1)²)/3 (s = 7.7 %), SE = 1.62 s/√2, t(3 dof) = 3.182, instead of
/// its own t(1 dof) = 12.706 × 0.04. Counts keep their own SE: the yields 290, 310 of the same
/// runs give row 6 its own t(1) interval, 300 ± 12.706 × 10.
#[test]
fn rule_c_pools_the_relative_scatter_of_crater_geometry() {
    let run = |np: i64, v: f64, dr: f64, y: f64, k: usize| {
        let mut r = job(400_000, false, "done", json!({"v": 1e-14}));
        (r.np, r.v_m_s, r.hash, r.ejecta_yield) = (np, v, format!("{np}-{v}-{k}"), Some(y));
        (r.depth_m, r.radius_m, r.aspect_ratio) = (Some(10e-6 * dr), Some(10e-6), Some(dr));
        r
    };
    let mut rows = vec![run(50, 150.0, 1.58, 290.0, 0), run(50, 150.0, 1.66, 310.0, 1)];
    rows.extend([1.0, 1.1, 1.2].iter().enumerate().map(|(k, &dr)| run(10, 50.0, dr, 100.0, k)));
    let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
    let get = |id: &str| all.iter().find(|c| c.id == id).unwrap().clone();
    let c = get("17");
    let s = ((2.0 * (0.04f64 / 1.62).powi(2) + 2.0 * (0.1f64 / 1.1).powi(2)) / 3.0).sqrt();
    let h = 3.182 * 1.62 * s / 2f64.sqrt();
    assert!((c.lo.unwrap() - (1.62 - h)).abs() < 1e-9 && (c.hi.unwrap() - (1.62 + h)).abs() < 1e-9, "{c:?}");
    assert!(c.ours.contains("7.7 % pooled over 2 cells, 3 degrees of freedom"), "{}", c.ours);
    assert_eq!(c.verdict, Verdict::Agrees);
    let y = get("6");
    assert!((y.lo.unwrap() - (300.0 - 12.706 * 10.0)).abs() < 1e-9 && !y.ours.contains("pooled"), "{y:?}");
}

/// Row 31 (Table 1, N_p = 500 at 25 m/s): rule K holds each count within 2σ of both counts'
/// Poisson noise, 2√(ours/k + max(paper, 1)) — the paper's counts are of one run, as ours — and
/// names the count furthest off.
#[test]
fn table_one_counts_are_judged_with_both_counts_noise() {
    let run = |clusters: serde_json::Value| {
        let mut r = job(400_000, false, "done", json!({"ejecta": {"cluster_sizes": clusters}}));
        (r.np, r.v_m_s, r.hash) = (500, 25.0, "t1".into());
        r
    };
    let row31 = |clusters| {
        let rows = [run(clusters)];
        super::comparisons(&Data::new(&rows, &[], &[], 100)).into_iter().find(|c| c.id == "31").unwrap()
    };
    // The paper's 76, 11, 1, 2 against 59, 16, 4, 0: n = 3 lies 3 > 2√1 off the paper's count
    // alone, but with both noises the largest is n = 1, 17/√135 = 1.46σ (n = 3: 3/√5 = 1.34σ,
    // n = 4: 2/√2 = 1.41σ): it agrees.
    let c = row31(json!({"1": 59, "2": 16, "3": 4}));
    assert_eq!(c.verdict, Verdict::Agrees, "{}", c.ours);
    assert!(c.ours.ends_with("; largest deviation 1.5σ of both counts' Poisson noise (n = 1)"), "{}", c.ours);
    // n = 1: 50 against 76 is 26/√126 = 2.32σ off.
    let c = row31(json!({"1": 50, "2": 11, "3": 1, "4": 2}));
    assert_eq!(c.verdict, Verdict::Disagrees, "{}", c.ours);
    assert!(c.ours.ends_with("; largest deviation 2.3σ of both counts' Poisson noise (n = 1)"), "{}", c.ours);
}

/// Row 26: a cell grows when its mean Y is below N_p; the ones that do not are named with Y/N_p.
#[test]
fn net_growth_names_the_cells_that_erode() {
    let cell = |np: i64, v: f64, y: f64| {
        let mut r = job(400_000, false, "done", json!({}));
        (r.np, r.v_m_s, r.ejecta_yield, r.hash) = (np, v, Some(y), format!("{np}-{v}"));
        r
    };
    let rows = [cell(10, 25.0, 19.0), cell(50, 25.0, 40.0), cell(20, 10.0, 4.0), cell(5, 25.0, 9.0), cell(50, 150.0, 300.0)];
    let all = super::comparisons(&Data::new(&rows, &[], &[], 100));
    let c = all.iter().find(|c| c.id == "26").unwrap();
    assert_eq!(c.verdict, Verdict::Disagrees);
    assert_eq!(
        c.ours,
        "2 of 3 cells grow; not: N_p = 10, v = 25 m/s: Y = 19 (1.9 N_p); Y = N_p (ln Y interpolated in ln v) at v < 25 m/s (N_p = 10), > 10 (N_p = 20), ≈ 30 (N_p = 50)",
        "N_p = 5 and v = 150 m/s are outside the row; the boundary reads every speed"
    );
    let growing = [cell(50, 25.0, 40.0), cell(20, 10.0, 4.0)];
    let c = super::comparisons(&Data::new(&growing, &[], &[], 100)).into_iter().find(|c| c.id == "26").unwrap();
    assert_eq!((c.verdict, c.ours.as_str()), (Verdict::Agrees, "2 of 2 cells grow; Y = N_p (ln Y interpolated in ln v) at v > 10 m/s (N_p = 20), > 25 (N_p = 50)"));
}

/// The power-law rows read the fits that `fig_exponents` draws ([`crate::fit::headline_exponents`]),
/// in the same order, each with the paper's exponent of its fit.
#[test]
fn exponent_rows_read_the_headline_fits() {
    let all = super::comparisons(&Data::new(&[], &[], &[], 100));
    let rows: Vec<_> = all.iter().filter_map(|c| c.fit.as_ref()).collect();
    let headline = crate::fit::headline_exponents(100);
    assert_eq!(rows.len(), headline.len());
    for (f, (symbol, q, against, regime)) in rows.iter().zip(&headline) {
        assert_eq!((f.quantity.as_str(), f.against.as_str(), f.regime.as_str()), (*q, *against, regime.as_str()), "{symbol}");
        assert_eq!(Some(f.paper), crate::fit::paper_exponent(q, against, regime), "{symbol}");
    }
}
