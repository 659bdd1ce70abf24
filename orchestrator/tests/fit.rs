//! Fits on synthetic data with known exponents and noise: estimates within 0.02 of the truth,
//! 95 % bootstrap intervals that cover it (and do so at about the nominal rate), the joint form
//! in both regimes, the spectrum's U, and deterministic output.

use orchestrator::fit::{Run, compute_fits, fit_joint, fit_single, fit_spectrum_u, local_exponents, ols1, ols2, paper_exponent, speed_floored};
use orchestrator::spec::FitSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr_free::normal;

/// The paper's regimes (split at N_p = 100, speed floor 25 m/s) with a bootstrap and seed.
fn spec(bootstrap: u32, seed: u64) -> FitSpec {
    FitSpec { bootstrap, seed, ..FitSpec::default() }
}

/// A standard normal without another dependency (Box–Muller).
mod rand_distr_free {
    use rand::Rng;
    pub fn normal(rng: &mut impl Rng) -> f64 {
        let u1: f64 = rng.random::<f64>().max(1e-300);
        let u2: f64 = rng.random();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

const VS: [f64; 8] = [5.0, 10.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0];
const NPS: [u32; 11] = [1, 5, 10, 20, 30, 50, 100, 150, 200, 300, 500];

/// The paper's laws (Eqs. 8, 10, 11): V ∝ v^α N_p^(2/3) with α = 1 → 4/3 across N_p = 100,
/// d ∝ v^α′ N_p^(1/3) with α′ = 1/3 → 4/9, Y ∝ v N_p^(1/3); per-run lognormal noise `sigma` and a
/// per-cell offset `cell_sigma` (cells scatter about the law, as real ones do). Every crater is
/// resolved (d ≥ 2R: the smallest, N_p = 1 at 5 m/s, is 3.4 µm deep).
fn synthetic(seed: u64, impacts: usize, sigma: f64, cell_sigma: f64) -> Vec<Run> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut runs = Vec::new();
    for &v in &VS {
        for &np in &NPS {
            let n = f64::from(np);
            let large = np >= 100;
            let cell = [cell_sigma * normal(&mut rng), cell_sigma * normal(&mut rng), cell_sigma * normal(&mut rng)];
            for _ in 0..impacts {
                let e = |k: usize, rng: &mut ChaCha8Rng| (cell[k] + sigma * normal(rng)).exp();
                let volume = 1e-17 * v.powf(if large { 4.0 / 3.0 } else { 1.0 }) * n.powf(2.0 / 3.0) * e(0, &mut rng);
                let depth = 2e-6 * v.powf(if large { 4.0 / 9.0 } else { 1.0 / 3.0 }) * n.cbrt() * e(1, &mut rng);
                let radius = (3.0 * volume / (2.0 * std::f64::consts::PI * depth)).sqrt();
                runs.push(Run {
                    np,
                    v_m_s: v,
                    energy_j: 0.5 * n * 3.68e-15 * v * v,
                    volume_m3: volume,
                    depth_m: depth,
                    radius_m: radius,
                    aspect_ratio: depth / radius,
                    ejecta_yield: 0.5 * v * n.cbrt() * e(2, &mut rng),
                    spectrum: false,
                    energies_j: vec![],
                    mean_origin_depth_m: None,
                    box_limited: false,
                });
            }
        }
    }
    runs
}

fn row<'a>(rows: &'a [orchestrator::store::FitRow], q: &str, against: &str, regime: &str) -> &'a orchestrator::store::FitRow {
    rows.iter()
        .find(|r| r.quantity == q && r.against == against && r.regime == regime)
        .unwrap_or_else(|| panic!("no fit {q} {against} {regime}"))
}

#[test]
fn exact_data_gives_exact_exponents() {
    let x: Vec<f64> = (1..20).map(|i| f64::from(i).ln()).collect();
    let y: Vec<f64> = x.iter().map(|l| 0.3 + 0.75 * l).collect();
    let (a, b, r2) = ols1(&x, &y).unwrap();
    assert!((a - 0.3).abs() < 1e-12 && (b - 0.75).abs() < 1e-12 && (r2 - 1.0).abs() < 1e-12);
    let x1: Vec<f64> = (0..30).map(|i| f64::from(i % 6)).collect();
    let x2: Vec<f64> = (0..30).map(|i| f64::from(i / 6)).collect();
    let y: Vec<f64> = x1.iter().zip(&x2).map(|(p, q)| -2.0 + 1.25 * p + 0.5 * q).collect();
    let (a, b1, b2, _) = ols2(&x1, &x2, &y).unwrap();
    assert!((a + 2.0).abs() < 1e-10 && (b1 - 1.25).abs() < 1e-10 && (b2 - 0.5).abs() < 1e-10);
    // Degenerate designs are refused, not answered with nonsense.
    assert!(ols1(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]).is_none());
    assert!(ols2(&x1, &x1, &y).is_none());
}

#[test]
fn the_papers_exponents_are_recovered_with_covering_intervals() {
    let runs = synthetic(7, 3, 0.05, 0.02);
    let (rows, _) = compute_fits(&runs, &spec(1000, 2017));
    let truth = [
        ("volume", "v", "joint np<100", 1.0),
        ("volume", "np", "joint np<100", 2.0 / 3.0),
        ("volume", "v", "joint np>=100", 4.0 / 3.0),
        ("volume", "np", "joint np>=100", 2.0 / 3.0),
        ("depth", "v", "joint np<100", 1.0 / 3.0),
        ("depth", "v", "joint np>=100", 4.0 / 9.0),
        ("depth", "np", "joint np<100", 1.0 / 3.0),
        ("depth", "np", "joint np>=100", 1.0 / 3.0),
        ("yield", "v", "joint", 1.0),
        ("yield", "np", "joint", 1.0 / 3.0),
        // Single laws in a balanced grid recover the same exponents.
        ("volume", "v", "np<100", 1.0),
        ("volume", "v", "np>=100", 4.0 / 3.0),
        ("yield", "v", "all", 1.0),
        ("yield", "np", "all", 1.0 / 3.0),
        ("volume", "v", "np=50", 1.0),
        ("volume", "v", "np=300", 4.0 / 3.0),
    ];
    for (q, against, regime, k) in truth {
        let f = row(&rows, q, against, regime);
        let (lo, hi) = (f.ci_lo.unwrap(), f.ci_hi.unwrap());
        assert!((f.exponent - k).abs() < 0.02, "{q} vs {against} ({regime}): {} not within 0.02 of {k}", f.exponent);
        assert!(lo <= k && k <= hi, "{q} vs {against} ({regime}): [{lo}, {hi}] does not cover {k}");
        // Pooled single laws carry the scatter of the other variable; joint and per-series fits
        // must be tight.
        if regime.starts_with("joint") || regime.starts_with("np=") {
            assert!(hi - lo < 0.1, "{q} vs {against} ({regime}): interval [{lo}, {hi}] uselessly wide");
        }
    }
    // V ∝ E^ν: ν = α/2 for fixed N_p, so the pooled energy law lies between; per regime it is
    // sublinear as the paper finds (ν < 1), and the ν = 1 law is excluded by the interval.
    let e_small = row(&rows, "volume", "energy", "np<100");
    assert!(e_small.ci_hi.unwrap() < 1.0 && e_small.exponent > 0.3);
    // Every fit has its points counted: 8 × 6 cells below N_p = 100, 3 impacts each.
    assert_eq!(row(&rows, "volume", "v", "joint np<100").points, 8 * 6 * 3);
    assert_eq!(row(&rows, "volume", "v", "joint np<100").cells, 8 * 6);
    // Joint fits are two rows sharing one prefactor.
    assert_eq!(row(&rows, "yield", "v", "joint").prefactor, row(&rows, "yield", "np", "joint").prefactor);
    assert!((row(&rows, "yield", "v", "joint").prefactor / 0.5 - 1.0).abs() < 0.1);
}

#[test]
fn intervals_cover_the_truth_at_about_the_nominal_rate() {
    // 60 independent synthetic studies (N_p < 100 only): the 95 % interval of α must cover the
    // true α in most of them, and not be so wide that it always does.
    let mut covered = 0;
    let mut widths = Vec::new();
    let trials = 60;
    for seed in 0..trials {
        let runs: Vec<Run> = synthetic(1000 + seed, 3, 0.08, 0.04).into_iter().filter(|r| r.np < 100).collect();
        let mut cells: Vec<Vec<(f64, f64, f64)>> = Vec::new();
        for r in &runs {
            match cells.iter_mut().find(|c| c[0].0 == r.v_m_s && c[0].1 == f64::from(r.np)) {
                Some(c) => c.push((r.v_m_s, f64::from(r.np), r.volume_m3)),
                None => cells.push(vec![(r.v_m_s, f64::from(r.np), r.volume_m3)]),
            }
        }
        let f = fit_joint(&cells, 400, seed).unwrap();
        let (lo, hi) = f.ci95_1.unwrap();
        covered += usize::from(lo <= 1.0 && 1.0 <= hi);
        widths.push(hi - lo);
    }
    let rate = covered as f64 / trials as f64;
    assert!(rate >= 0.85, "coverage {rate} far below the nominal 0.95");
    let mean_width = widths.iter().sum::<f64>() / widths.len() as f64;
    assert!(mean_width < 0.1, "intervals too wide ({mean_width})");
}

#[test]
fn a_single_power_law_with_noise() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    // V = c·E^(1/2) over four decades, 30 cells × 3 impacts, 10 % noise.
    let cells: Vec<Vec<(f64, f64)>> = (0..30)
        .map(|i| {
            let e = 1e-12 * 10f64.powf(f64::from(i) * 4.0 / 29.0);
            (0..3).map(|_| (e, 2e-10 * e.sqrt() * (0.1 * normal(&mut rng)).exp())).collect()
        })
        .collect();
    let f = fit_single(&cells, 1000, 11).unwrap();
    assert!((f.exponent - 0.5).abs() < 0.02, "{}", f.exponent);
    let (lo, hi) = f.ci95.unwrap();
    assert!(lo <= 0.5 && 0.5 <= hi, "[{lo}, {hi}]");
    assert!((f.prefactor / 2e-10).ln().abs() < 0.5);
    assert_eq!((f.points, f.cells), (90, 30));
}

/// One point per cell: on a bent law (y = 1, 2, 8 at x = 1, 2, 4) the slope is that of the three
/// cell means, 1.5, however many impacts a cell holds; a fit over runs would tilt towards the
/// cell with five (1.58 here). Scatter within a cell moves its point by the mean of ln y only.
#[test]
fn extra_impacts_of_a_cell_do_not_tilt_the_fit() {
    let bent = |impacts_at_4: usize| -> Vec<Vec<(f64, f64)>> { vec![vec![(1.0, 1.0)], vec![(2.0, 2.0)], vec![(4.0, 8.0); impacts_at_4]] };
    let one = fit_single(&bent(1), 200, 1).unwrap();
    let five = fit_single(&bent(5), 200, 1).unwrap();
    assert!((one.exponent - 1.5).abs() < 1e-12 && (five.exponent - 1.5).abs() < 1e-12, "{} {}", one.exponent, five.exponent);
    assert_eq!((five.points, five.cells), (7, 3));
    // Over runs: x̄ = (0 + ln 2 + 5 ln 4)/7, the slope of the 7 points.
    let (xs, ys): (Vec<f64>, Vec<f64>) = bent(5).concat().iter().map(|&(x, y)| (x.ln(), y.ln())).unzip();
    let (_, over_runs, _) = ols1(&xs, &ys).unwrap();
    assert!((over_runs - 1.5).abs() > 0.05, "{over_runs}");
    // Impacts at 8 e^{±0.2} leave the cell's mean of ln y at ln 8.
    let mut spread = bent(1);
    spread[2] = vec![(4.0, 8.0 * 0.2f64.exp()), (4.0, 8.0 * (-0.2f64).exp())];
    assert!((fit_single(&spread, 200, 1).unwrap().exponent - 1.5).abs() < 1e-12);
}

#[test]
fn fits_are_deterministic_and_skip_non_positive_values() {
    let mut runs = synthetic(5, 2, 0.05, 0.0);
    runs[0].ejecta_yield = 0.0;
    runs[1].ejecta_yield = 0.0;
    let (a, _) = compute_fits(&runs, &spec(300, 9));
    let (b, _) = compute_fits(&runs, &spec(300, 9));
    assert_eq!(a, b);
    let y = row(&a, "yield", "v", "all");
    assert_eq!((y.points, y.excluded), (runs.len() as i64 - 2, 2));
    // Another seed moves intervals (those the bootstrap decides, not the t interval), never an
    // estimate.
    let (c, _) = compute_fits(&runs, &spec(300, 10));
    assert_eq!(c.len(), a.len());
    assert!(a.iter().zip(&c).all(|(x, z)| x.exponent == z.exponent));
    assert!(a.iter().zip(&c).any(|(x, z)| (x.ci_lo, x.ci_hi) != (z.ci_lo, z.ci_hi)));
}

/// A crater below the resolution of physics.md §9 (no opening at z_s − 2R, or a floor above it)
/// leaves the crater fits, counted as excluded, and changes none of their numbers; its yield stays.
#[test]
fn unresolved_craters_leave_the_crater_fits_but_not_the_yield_fits() {
    let runs = synthetic(8, 1, 0.05, 0.0);
    let (clean, _) = compute_fits(&runs, &spec(200, 4));
    let mut with = runs.clone();
    // The N_p = 1, 5 m/s impact of the paper grid: V = 2 Ω, d = 0.30 µm, no opening, Y = 1.
    let flat = Run { volume_m3: 1.1e-17, depth_m: 0.3e-6, radius_m: 0.0, aspect_ratio: f64::NAN, ejecta_yield: 1.0, ..runs[0].clone() };
    // Found an opening but its floor is above z_s − 2R = 1.52 µm: still the rough surface.
    let shallow = Run { depth_m: 1.4e-6, radius_m: 4e-6, aspect_ratio: 0.35, ejecta_yield: 2.0, ..runs[0].clone() };
    assert!(!flat.crater_resolved() && !shallow.crater_resolved() && runs.iter().all(Run::crater_resolved));
    assert!(flat.quantity("volume").is_nan() && flat.quantity("yield") == 1.0);
    with.push(flat);
    with.push(shallow);
    let (fits, _) = compute_fits(&with, &spec(200, 4));
    for q in ["volume", "depth", "radius", "aspect_ratio"] {
        for (against, regime) in [("energy", "np<100"), ("v", "joint np<100"), ("np", "joint"), ("v", "np=1")] {
            let (a, b) = (row(&clean, q, against, regime), row(&fits, q, against, regime));
            assert_eq!((b.exponent, b.ci_lo, b.ci_hi, b.points), (a.exponent, a.ci_lo, a.ci_hi, a.points), "{q} {against} {regime}");
            assert_eq!(b.excluded, a.excluded + 2, "{q} {against} {regime}");
        }
    }
    let (y0, y1) = (row(&clean, "yield", "v", "joint"), row(&fits, "yield", "v", "joint"));
    assert_eq!((y1.points, y1.excluded), (y0.points + 2, y0.excluded));
    assert_ne!(y1.exponent, y0.exponent);
}

#[test]
fn the_spectrum_fit_recovers_u() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let u = 2.0e-15;
    // Inverse CDF of p(E) = 2U·E/(E+U)³: F(E) = (E/(E+U))².
    let energies: Vec<f64> = (0..20_000)
        .map(|_| {
            let s = rng.random::<f64>().sqrt();
            u * s / (1.0 - s)
        })
        .collect();
    let fit = fit_spectrum_u(&energies).unwrap();
    assert!((fit / u - 1.0).abs() < 0.03, "U = {fit:e}");
    // Pooled over the impacts of a flagged cell, with an interval around the truth.
    let runs: Vec<Run> = (0..4)
        .map(|k| Run {
            np: 50,
            v_m_s: 25.0,
            energy_j: 1.0,
            volume_m3: 1.0,
            depth_m: 1.0,
            radius_m: 1.0,
            aspect_ratio: 1.0,
            ejecta_yield: 1.0,
            spectrum: true,
            energies_j: energies[k * 500..(k + 1) * 500].to_vec(),
            mean_origin_depth_m: None,
            box_limited: false,
        })
        .collect();
    let (_, spectra) = compute_fits(&runs, &spec(400, 1));
    assert_eq!(spectra.len(), 1);
    let s = &spectra[0];
    assert_eq!((s.np, s.ejecta, s.impacts), (50, 2000, 4));
    assert!(s.u_ci95_j[0].unwrap() <= u && u <= s.u_ci95_j[1].unwrap(), "{s:?}");
}

/// With few cells the cell bootstrap is far too narrow (its resamples repeat the same few
/// points); the reported interval is widened to the least-squares t interval and withheld with
/// fewer than two residual degrees of freedom. Four cells like those of the paper grid on
/// 2026-12-24 (N_p, v, V): a joint fit there has one degree of freedom and so no interval; with a fifth cell
/// the interval is at least the t interval on two.
#[test]
fn few_cells_give_no_interval_or_at_least_the_t_interval() {
    let paper_grid = [(10.0, 25.0, 1.1e-15), (50.0, 25.0, 3.6e-15), (150.0, 25.0, 9.1e-15), (50.0, 150.0, 2.29e-14)];
    let cells: Vec<Vec<(f64, f64, f64)>> = paper_grid.iter().map(|&(np, v, vol)| vec![(v, np, vol)]).collect();
    let f = fit_joint(&cells, 1000, 2017).unwrap();
    assert!(f.exponent2.is_finite() && f.ci95_1.is_none() && f.ci95_2.is_none(), "{f:?}");

    // Five cells near V ∝ v N_p^(2/3) with a few per cent of scatter: two degrees of freedom.
    let five = [(10.0, 25.0, 1.03), (50.0, 25.0, 0.97), (150.0, 25.0, 1.02), (50.0, 150.0, 0.98), (10.0, 100.0, 1.01)];
    let cells: Vec<Vec<(f64, f64, f64)>> = five.iter().map(|&(np, v, k)| vec![(v, np, k * 1e-17 * v * f64::powf(np, 2.0 / 3.0))]).collect();
    let f = fit_joint(&cells, 1000, 2017).unwrap();
    // The t interval by hand: residuals of the fit, σ² = SSR/2, var(b) from the centred design.
    let pts: Vec<(f64, f64, f64)> = cells.iter().map(|c| (c[0].0.ln(), c[0].1.ln(), c[0].2.ln())).collect();
    let (a, b1, b2, _) = ols2(&pts.iter().map(|p| p.0).collect::<Vec<_>>(), &pts.iter().map(|p| p.1).collect::<Vec<_>>(), &pts.iter().map(|p| p.2).collect::<Vec<_>>()).unwrap();
    assert_eq!(b1, f.exponent1);
    let n = pts.len() as f64;
    let (m1, m2) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let s11: f64 = pts.iter().map(|p| (p.0 - m1).powi(2)).sum();
    let s22: f64 = pts.iter().map(|p| (p.1 - m2).powi(2)).sum();
    let s12: f64 = pts.iter().map(|p| (p.0 - m1) * (p.1 - m2)).sum();
    let ssr: f64 = pts.iter().map(|p| (p.2 - a - b1 * p.0 - b2 * p.1).powi(2)).sum();
    let half_1 = 4.303 * (ssr / 2.0 * s22 / (s11 * s22 - s12 * s12)).sqrt();
    let (lo, hi) = f.ci95_1.expect("two degrees of freedom give an interval");
    assert!(lo <= b1 - half_1 + 1e-12 && hi >= b1 + half_1 - 1e-12, "[{lo}, {hi}] narrower than {b1} ± {half_1}");
    assert!(lo <= 1.0 && 1.0 <= hi);
}

/// The laws bend at low v in the paper grid (REPORT.md's local exponents); the fits over
/// v ≥ the speed floor see only the faster impacts. A depth law that is v^(1/3) from 25 m/s up
/// and steeper below (v^1.2, continuous at 25 m/s): the floored joint fit recovers 1/3 exactly
/// and whatever the slow impacts do leaves it unchanged, while the fit over every speed is pulled up.
#[test]
fn fits_above_the_speed_floor_see_only_the_faster_impacts() {
    let bend = |runs: &mut Vec<Run>, slow_exponent: f64| {
        for r in runs.iter_mut() {
            let n = f64::from(r.np);
            let above = 2e-6 * r.v_m_s.cbrt() * n.cbrt();
            let at_floor = 2e-6 * 25f64.cbrt() * n.cbrt();
            r.depth_m = if r.v_m_s >= 25.0 { above } else { at_floor * (r.v_m_s / 25.0).powf(slow_exponent) };
        }
    };
    let mut runs = synthetic(3, 1, 0.0, 0.0);
    bend(&mut runs, 1.2);
    let (fits, _) = compute_fits(&runs, &spec(200, 1));
    for regime in ["joint v>=25", "joint v>=25 np<100", "joint v>=25 np>=100"] {
        let f = row(&fits, "depth", "v", regime);
        assert!((f.exponent - 1.0 / 3.0).abs() < 1e-9, "{regime}: {}", f.exponent);
        assert_eq!(f.points, (6 * NPS.iter().filter(|&&n| regime.contains("np<") == (n < 100) || !regime.contains("np")).count()) as i64);
    }
    assert!(row(&fits, "depth", "v", "joint").exponent > 0.5);
    let mut steeper = runs.clone();
    bend(&mut steeper, 2.0);
    let (other, _) = compute_fits(&steeper, &spec(200, 1));
    for (q, against, regime) in [("depth", "v", "joint v>=25"), ("depth", "np", "joint v>=25 np>=100"), ("volume", "energy", "v>=25 np<100")] {
        let (a, b) = (row(&fits, q, against, regime), row(&other, q, against, regime));
        assert_eq!((a.exponent, a.ci_lo, a.ci_hi), (b.exponent, b.ci_lo, b.ci_hi), "{q} {against} {regime}");
    }
    assert_ne!(row(&fits, "depth", "v", "joint").exponent, row(&other, "depth", "v", "joint").exponent);
    // The floored regimes carry the paper's exponents of their unfloored ones.
    for (q, against, regime) in [("depth", "v", "joint np<100"), ("volume", "energy", "np>=100"), ("yield", "np", "joint"), ("volume", "energy", "all")] {
        let floored = speed_floored(regime, 25.0);
        assert_eq!(paper_exponent(q, against, &floored), paper_exponent(q, against, regime), "{floored}");
    }
    assert_eq!(speed_floored("joint np<100", 25.0), "joint v>=25 np<100");
    assert_eq!(speed_floored("np>=100", 12.5), "v>=12.5 np>=100");
}

/// The local exponents: a depth that goes as v^1.2 up to 10 m/s and as v^(1/3) from there, a
/// volume ∝ v and a yield ∝ v² give those slopes in each window, in both regimes; a cell enters
/// with the mean of its impacts (two impacts at 1.5× and 0.5× the law average to it), and an
/// unresolved crater (d < 2R) or a box-limited one leaves V and d but not Y.
#[test]
fn local_exponents_are_the_slopes_between_adjacent_speeds() {
    let run = |np: u32, v: f64, factor: f64| {
        let n = f64::from(np);
        let depth = if v <= 10.0 { 1e-6 * n.cbrt() * (v / 5.0).powf(1.2) } else { 1e-6 * n.cbrt() * 2f64.powf(1.2) * (v / 10.0).cbrt() };
        Run {
            np,
            v_m_s: v,
            energy_j: 0.5 * n * 3.68e-15 * v * v,
            volume_m3: 1e-17 * v * n * factor,
            depth_m: depth * factor,
            radius_m: 5e-6,
            aspect_ratio: depth / 5e-6,
            ejecta_yield: v * v * n.cbrt() * factor,
            spectrum: false,
            energies_j: vec![],
            mean_origin_depth_m: None,
            box_limited: false,
        }
    };
    let mut runs = Vec::new();
    for np in [10, 50, 200, 500] {
        for v in [5.0, 10.0, 25.0, 50.0] {
            if (np, v) != (50, 25.0) {
                runs.push(run(np, v, 1.0));
            }
        }
    }
    runs.extend([run(50, 25.0, 1.5), run(50, 25.0, 0.5)]);
    // N_p = 20 only at 10 and 25 m/s: a dent (d < 2R) at 10 m/s, a box-limited crater at 25 m/s.
    runs.push(Run { depth_m: 1.0e-6, ..run(20, 10.0, 1.0) });
    runs.push(Run { box_limited: true, ..run(20, 25.0, 1.0) });
    let windows = local_exponents(&runs, 100);
    assert_eq!(windows.iter().map(|w| (w.lo_m_s, w.hi_m_s)).collect::<Vec<_>>(), [(5.0, 10.0), (10.0, 25.0), (25.0, 50.0)]);
    for (w, depth_slope) in windows.iter().zip([1.2, 1.0 / 3.0, 1.0 / 3.0]) {
        for regime in 0..2 {
            let [v, d, y] = [0, 1, 2].map(|q| &w.slopes[q][regime]);
            assert!(v.iter().all(|k| (k - 1.0).abs() < 1e-9) && y.iter().all(|k| (k - 2.0).abs() < 1e-9), "{w:?}");
            assert!(d.iter().all(|k| (k - depth_slope).abs() < 1e-9), "{w:?}");
            // Sizes 10 and 50 (and 20 for Y between 10 and 25 m/s) below 100; 200 and 500 above.
            let yield_sizes = if regime == 0 && w.lo_m_s == 10.0 { 3 } else { 2 };
            assert_eq!((v.len(), d.len(), y.len()), (2, 2, yield_sizes), "{w:?}");
        }
    }
}
