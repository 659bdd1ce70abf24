//! Analysis (issue 4): crater volume, depth and radius on synthetic beds with carved craters of
//! known shape; ejecta counts, clusters, energies and depth of origin; the maximum-likelihood U;
//! structure outputs; `impact analyze` on good and bad input.
//!
//! Synthetic beds: random sequential insertion at φ = 0.36 in a 30 × 30 µm² periodic box, cut
//! flat at z = 20 µm (a cut has the same statistics as a carved crater wall). Craters are
//! centred on the cut plane; their analytic volume is (2/3)πa²c.
//!
//! V is the alpha-shape volume (the paper's OVITO method, reimplemented; it matches OVITO 3.17
//! to 0.1 µm³, results/analysis/ovito_crosscheck.txt). Measured over seeds 1–8, V/(2/3)πa²c is
//! 0.96–1.07 for a ≥ 6 µm. Known biases, stated and tested here:
//! - craters narrower than the probe (a ≤ r_probe = 3 µm) are barely entered: V/(2/3)πa²c is
//!   −0.1–0.8 for a = 2–3 µm (mean ≈ 0.4);
//! - the voxel union-of-probe-balls estimate (physics.md §9 (b), `volume_voxel_m3`) exceeds V
//!   by 4–15 % for a = 6–8 µm: it also removes the spherical caps that the probe cuts below the
//!   facets of the surface tetrahedra, and a crater adds surface.

use std::f64::consts::PI;
use std::process::Command;

use engine::analysis::synthetic::{carve_ellipsoid, cut_above, random_bed, BedSpec};
use engine::analysis::{analyze, spectrum, structure, write_structure_files, Analysis, AnalysisOptions};
use engine::io::dump::{read_dump, write_dump, Snapshot, TYPE_PROJECTILE, TYPE_TARGET};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SIDE: f64 = 30e-6;
const Z_CUT: f64 = 20e-6;
const R: f64 = 0.76e-6;
/// Mean volume per grain at φ = 0.36 (physics.md §1).
const OMEGA: f64 = 5.108e-18;

/// A 30 × 30 × 20 µm³ bed at φ = 0.36 with a flat cut top at z = 20 µm.
fn cut_bed(seed: u64) -> Snapshot {
    cut_above(&random_bed(&BedSpec::silica(SIDE, Z_CUT + 4e-6, seed)).expect("bed"), Z_CUT)
}

fn carved(bed: &Snapshot, a: f64, c: f64) -> Analysis {
    let fin = carve_ellipsoid(bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], a, c).0;
    analyze(bed, &fin, &AnalysisOptions::default()).unwrap()
}

/// Checks one carved crater: V within 10 % of (2/3)πa²c, d and r within one grain diameter of
/// c and a, the voxel estimate within its stated bias band above V.
fn check_crater(seed: u64, a: f64, c: f64) {
    let bed = cut_bed(seed);
    let an = carved(&bed, a, c);
    let (v, analytic) = (an.crater.volume_m3, 2.0 / 3.0 * PI * a * a * c);
    assert!((v / analytic - 1.0).abs() < 0.10, "seed {seed} a {a:e} c {c:e}: V {v:e} vs {analytic:e} (ratio {:.3})", v / analytic);
    assert!((an.crater.depth_m - c).abs() < 2.0 * R, "seed {seed}: depth {:e} vs {c:e}", an.crater.depth_m);
    assert!((an.crater.radius_m - a).abs() < 2.0 * R, "seed {seed}: radius {:e} vs {a:e}", an.crater.radius_m);
    let ell = 2.0 * PI / 3.0 * an.crater.radius_m.powi(2) * an.crater.depth_m;
    assert!((an.crater.ellipsoid_volume_m3 - ell).abs() <= 1e-12 * ell);
    assert!((an.crater.aspect_ratio.unwrap() - an.crater.depth_m / an.crater.radius_m).abs() < 1e-12);
    let voxel = an.crater.volume_voxel_m3 / v;
    assert!(voxel > 1.0 && voxel < 1.2, "seed {seed}: voxel/alpha volume {voxel:.3} outside the stated band (1.0, 1.2)");
}

#[test]
fn hemisphere_crater_volume_depth_radius() {
    // V/(2/3)πa³ over seeds 1–8: 0.99–1.07.
    for seed in [1, 2] {
        check_crater(seed, 8e-6, 8e-6);
    }
}

#[test]
fn deep_half_ellipsoid_crater_volume_depth_radius() {
    // Aspect ratio 10/6 ≈ 1.7, like the paper's exemplary crater (1.62). V/V_analytic over
    // seeds 1–8: 1.01–1.05.
    for seed in [3, 4] {
        check_crater(seed, 6e-6, 10e-6);
    }
}

#[test]
fn shallow_half_ellipsoid_crater_volume_depth_radius() {
    // d < r as for small or slow projectiles [P §3.3]. V/V_analytic over seeds 1–8: 0.97–1.06.
    check_crater(5, 8e-6, 5e-6);
}

#[test]
fn radius_is_measured_at_the_chosen_depth_below_the_surface() {
    // A hemisphere of radius a narrows with depth h below the surface as a√(1 − (h/a)²): at
    // h = 6 µm an 8 µm hemisphere is 5.29 µm wide in radius, against 7.85 µm at the default 2R.
    let (a, h): (f64, f64) = (8e-6, 6e-6);
    let expected = a * (1.0 - (h / a) * (h / a)).sqrt();
    for seed in [1, 2] {
        let bed = cut_bed(seed);
        let fin = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], a, a).0;
        let default = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
        let at = |depth: f64| analyze(&bed, &fin, &AnalysisOptions { radius_depth_m: Some(depth), ..AnalysisOptions::default() }).unwrap();
        // The default is exactly 2R.
        let two_r = at(2.0 * R);
        assert_eq!(two_r.crater.radius_m, default.crater.radius_m);
        assert_eq!(two_r.crater.radius_height_m, default.crater.radius_height_m);
        let deep = at(h);
        assert_eq!(deep.crater.radius_height_m, default.surface.surface_z_m - h);
        assert!((deep.crater.radius_m - expected).abs() < 2.0 * R, "seed {seed}: radius {:e} at {h:e} below z_s vs {expected:e}", deep.crater.radius_m);
        assert!(default.crater.radius_m - deep.crater.radius_m > 1.5e-6, "seed {seed}: {:e} at 2R, {:e} at {h:e}", default.crater.radius_m, deep.crater.radius_m);
        // Only the radius moves: V and the ejecta do not depend on it.
        assert_eq!(deep.crater.volume_m3, default.crater.volume_m3);
        assert_eq!(deep.ejecta.yield_count, default.ejecta.yield_count);
    }
    let bad = AnalysisOptions { radius_depth_m: Some(-1e-6), ..AnalysisOptions::default() };
    let bed = cut_bed(1);
    assert!(matches!(analyze(&bed, &bed, &bad), Err(engine::EngineError::Param(e)) if e.field == "radius_depth_m"));
}

#[test]
fn no_crater_gives_about_zero() {
    // The final bed is the initial one with every grain jiggled by up to ±0.1 µm per axis.
    let bed = cut_bed(6);
    let mut rng = ChaCha8Rng::seed_from_u64(60);
    let mut fin = bed.clone();
    for p in fin.pos.iter_mut() {
        for x in p.iter_mut() {
            *x += (rng.random::<f64>() - 0.5) * 0.2e-6;
        }
    }
    let an = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
    // |V| below 4 grain volumes Ω (a 8 µm hemisphere is ≈ 230 Ω).
    assert!(an.crater.volume_m3.abs() < 4.0 * OMEGA, "V = {:e}", an.crater.volume_m3);
    assert!(an.crater.depth_m.abs() < 2.0 * R, "depth {:e}", an.crater.depth_m);
    assert!(an.crater.radius_m < 2.0 * R, "radius {:e}", an.crater.radius_m);
    assert_eq!(an.ejecta.yield_count, 0);
    // Identical snapshots give exactly zero.
    let same = analyze(&bed, &bed, &AnalysisOptions::default()).unwrap();
    assert_eq!(same.crater.volume_m3, 0.0);
}

#[test]
fn crater_narrower_than_probe_is_underestimated() {
    // Known bias: a 2 µm hemisphere, narrower than the 3 µm probe, is barely entered. Over seeds
    // 1–8, V/(2/3)πa³ = −0.06–0.84 (mean 0.33), and the opening at z_s − 2R is not reached.
    let analytic = 2.0 / 3.0 * PI * 8e-18;
    let mut ratios = Vec::new();
    for seed in [1, 2, 3] {
        let narrow = carved(&cut_bed(seed), 2e-6, 2e-6);
        let ratio = narrow.crater.volume_m3 / analytic;
        assert!(ratio < 0.9, "seed {seed}: narrow crater V/V_analytic = {ratio:.3}, expected an underestimate");
        assert!(narrow.crater.radius_m < 2e-6, "seed {seed}: radius {:e}", narrow.crater.radius_m);
        ratios.push(ratio);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    assert!(mean < 0.6, "mean V/V_analytic = {mean:.3} for narrow craters");
}

#[test]
fn crater_across_the_periodic_corner() {
    // The same hemisphere centred on the box corner (0, 0): the probe, flood fill and dilation
    // wrap in x and y, so nothing changes but the noise.
    let bed = cut_bed(2);
    let fin = carve_ellipsoid(&bed, [0.0, 0.0, Z_CUT], 8e-6, 8e-6).0;
    let opts = AnalysisOptions { impact_xy_m: Some([0.0, 0.0]), ..AnalysisOptions::default() };
    let an = analyze(&bed, &fin, &opts).unwrap();
    let analytic = 2.0 / 3.0 * PI * 512e-18;
    assert!((an.crater.volume_m3 / analytic - 1.0).abs() < 0.10, "corner crater V {:e} vs {analytic:e}", an.crater.volume_m3);
    assert!((an.crater.depth_m - 8e-6).abs() < 2.0 * R);
    assert!((an.crater.radius_m - 8e-6).abs() < 2.0 * R);
}

/// Kinetic energy ½m|v|² with the default grain mass.
fn ke(v: [f64; 3]) -> f64 {
    0.5 * AnalysisOptions::default().grain_mass_kg * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
}

#[test]
fn placed_ejecta_are_counted_exactly() {
    let bed = cut_bed(7);
    let opts = AnalysisOptions { impact_energy_j: Some(2.07e-9), ..AnalysisOptions::default() };
    let z_s = analyze(&bed, &bed, &opts).unwrap().surface.surface_z_m;
    let (crater, removed) = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], 6e-6, 6e-6);
    let base = analyze(&bed, &crater, &opts).unwrap();
    let mut fin = crater.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(70);
    let mut expected: Vec<(u64, f64)> = Vec::new(); // (id, energy)
    let mut origin = Vec::new();
    let mut place = |fin: &mut Snapshot, id: u64, kind: u8, p: [f64; 3], v: [f64; 3]| {
        fin.push(id, kind, p, v, [0.0; 3], R);
        expected.push((id, ke(v)));
    };
    let d = 2.0 * R - 2e-9; // in contact (equilibrium overlap is 0.5 nm)
    let mut k = 0;
    let mut next_carved = |origin: &mut Vec<(f64, f64)>| {
        let i = removed[k];
        k += 1;
        let (dx, dy) = (bed.pos[i][0] - SIDE / 2.0, bed.pos[i][1] - SIDE / 2.0);
        origin.push((z_s - bed.pos[i][2], (dx * dx + dy * dy).sqrt()));
        bed.id[i]
    };
    // 10 target monomers at 4–40 µm above z_s with speeds 0.2–20 m/s.
    for m in 0..10 {
        let id = next_carved(&mut origin);
        let v = [rng.random::<f64>() - 0.5, rng.random::<f64>() - 0.5, 0.2 + 2.0 * m as f64];
        place(&mut fin, id, TYPE_TARGET, [2e-6 + 2.5e-6 * m as f64, 5e-6, z_s + 4e-6 + 4e-6 * m as f64], v);
    }
    // 3 target dimers, one straddling the periodic boundary in x.
    for m in 0..3 {
        let (a, b) = (next_carved(&mut origin), next_carved(&mut origin));
        let x = if m == 0 { 0.1e-6 } else { 8e-6 * m as f64 };
        let p = [x, 20e-6, z_s + 6e-6 + 3e-6 * m as f64];
        let q = [(x - d).rem_euclid(SIDE), 20e-6, p[2]];
        place(&mut fin, a, TYPE_TARGET, p, [0.0, 0.0, 3.0]);
        place(&mut fin, b, TYPE_TARGET, q, [0.0, 0.0, 3.2]);
    }
    // 2 reflected projectile monomers and a mixed dimer (projectile + target), new ids.
    place(&mut fin, 900_001, TYPE_PROJECTILE, [25e-6, 25e-6, z_s + 30e-6], [1.0, 2.0, 40.0]);
    place(&mut fin, 900_002, TYPE_PROJECTILE, [27e-6, 25e-6, z_s + 3.5e-6 + 1e-9], [0.0, 0.0, 0.5]);
    let t = next_carved(&mut origin);
    place(&mut fin, 900_003, TYPE_PROJECTILE, [15e-6, 28e-6, z_s + 50e-6], [0.0, 5.0, 5.0]);
    place(&mut fin, t, TYPE_TARGET, [15e-6, 28e-6 + d, z_s + 50e-6], [0.0, 5.0, 5.0]);
    // Ejecta are removed before the volume: V is exactly that of the bare crater.
    let with_ejecta = analyze(&bed, &fin, &opts).unwrap();
    assert_eq!(with_ejecta.crater.volume_m3, base.crater.volume_m3);
    // A grain 0.1 µm below the ejection height stays in the bed (not ejected).
    fin.push(900_004, TYPE_TARGET, [10e-6, 10e-6, z_s + 3.4e-6], [0.0, 0.0, 9.0], [0.0; 3], R);

    let an = analyze(&bed, &fin, &opts).unwrap();
    let e = &an.ejecta;
    assert_eq!(e.yield_count, 10 + 6 + 4);
    // At the other heights: the grain at 3.4 µm joins at 3 µm; above, the monomers at 4–40 µm,
    // the dimers at 6, 9, 12 µm and the projectile grains at 3.5 µm (+1 nm), 30 and 50 µm drop out
    // as the height passes them.
    let by_cut: Vec<(f64, usize)> = e.yield_by_cut.iter().map(|c| (c.cut_m, c.yield_count)).collect();
    assert_eq!(by_cut, [(3.0e-6, 21), (3.5e-6, 20), (5e-6, 18), (7e-6, 16), (10e-6, 13)]);
    assert_eq!(e.from_projectile, 3);
    assert_eq!(e.from_target, 17);
    assert_eq!(e.cluster_sizes, std::collections::BTreeMap::from([(1, 12), (2, 4)]));
    assert_eq!(e.clusters, 16);
    expected.sort_by_key(|x| x.0);
    assert_eq!(e.ids, expected.iter().map(|x| x.0).collect::<Vec<_>>());
    for (got, want) in e.energies_j.iter().zip(&expected) {
        assert!((got - want.1).abs() <= 1e-12 * want.1, "energy of {} is {got:e}, expected {:e}", want.0, want.1);
    }
    let total: f64 = expected.iter().map(|x| x.1).sum();
    assert!((e.total_energy_j - total).abs() <= 1e-12 * total);
    assert!((e.energy_fraction.unwrap() - total / 2.07e-9).abs() <= 1e-12 * total / 2.07e-9);
    // Depth of origin z_s − z(t₀) of the 17 ejected target grains (all carved from the crater):
    // mean and standard error.
    assert_eq!(e.origin_depths_m.len(), 17);
    let n = origin.len() as f64;
    let mean = origin.iter().map(|o| o.0).sum::<f64>() / n;
    let se = (origin.iter().map(|o| (o.0 - mean).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
    // Their lateral distances from the impact axis (the box centre), as a multiset.
    let sorted = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v
    };
    let (got, want) = (sorted(e.origin_radii_m.clone()), sorted(origin.iter().map(|o| o.1).collect()));
    assert_eq!(got.len(), 17);
    assert!(got.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-15), "{got:?} vs {want:?}");
    assert!(got.iter().all(|&r| r <= 6e-6), "carved from within 6 µm of the axis");
    assert!((e.mean_origin_depth_m.unwrap() - mean).abs() < 1e-15, "mean origin depth {:?} vs {mean:e}", e.mean_origin_depth_m);
    assert!((e.origin_depth_stderr_m.unwrap() - se).abs() < 1e-15);
    assert!(e.spectrum_u_j.unwrap() > 0.0);
    assert_eq!(an.grains.new_in_final, 4);
}

#[test]
fn missing_grains_are_counted_not_an_error() {
    let bed = cut_bed(8);
    // Delete seven deep grains from the final snapshot, as codes that lose atoms do.
    let deep: Vec<u64> = bed.id.iter().zip(&bed.pos).filter(|(_, p)| p[2] < 12e-6).map(|(&id, _)| id).take(7).collect();
    let fin = bed.filtered(|i| !deep.contains(&bed.id[i]));
    let an = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
    assert_eq!(an.grains.missing_in_final, 7);
    assert_eq!(an.grains.new_in_final, 0);
    assert_eq!(an.grains.final_, bed.len() - 7);
    // Buried holes are not probe-accessible: no volume change (up to rounding of the sums).
    assert!(an.crater.volume_m3.abs() < 1e-24 && an.crater.volume_voxel_m3 == 0.0, "V = {:e}", an.crater.volume_m3);
}

#[test]
fn unusable_snapshots_are_input_errors() {
    let mut s = Snapshot::empty(0, [0.0; 3], [10e-6, 10e-6, 10e-6]);
    s.push(1, TYPE_TARGET, [1e-6, 1e-6, 1e-6], [0.0; 3], [0.0; 3], R);
    s.push(7, TYPE_TARGET, [2e-6, f64::NAN, 1e-6], [0.0; 3], [0.0; 3], R);
    let reason = |r: Result<Analysis, engine::EngineError>| match r {
        Err(e @ engine::EngineError::Input { .. }) => {
            assert!(e.is_user_error());
            e.to_string()
        }
        other => panic!("expected an input error, got {other:?}"),
    };
    let opts = AnalysisOptions::default();
    assert!(reason(analyze(&s, &s, &opts)).contains("grain 7"));
    // Only projectile grains: no target to analyse.
    let mut p = Snapshot::empty(0, [0.0; 3], [10e-6, 10e-6, 10e-6]);
    p.push(1, TYPE_PROJECTILE, [1e-6, 1e-6, 1e-6], [0.0; 3], [0.0; 3], R);
    assert!(reason(analyze(&p, &p, &opts)).contains("no target grains"));
    // A final box of another period.
    let bed = cut_bed(14);
    let mut other = bed.clone();
    other.box_hi[0] *= 1.01;
    assert!(reason(analyze(&bed, &other, &opts)).contains("periodic box"));
    // Options are validated and name the field.
    let bad = AnalysisOptions { probe_radius_m: -1.0, ..AnalysisOptions::default() };
    assert!(matches!(analyze(&bed, &bed, &bad), Err(engine::EngineError::Param(e)) if e.field == "probe_radius_m"));
}

#[test]
fn energy_fraction_defaults_to_the_projectile_kinetic_energy() {
    let bed = cut_bed(9);
    let mut initial = bed.clone();
    let v = 150.0;
    for k in 0..5u64 {
        initial.push(800_000 + k, TYPE_PROJECTILE, [15e-6 + 1.6e-6 * k as f64, 15e-6, Z_CUT + 2e-6], [0.0, 0.0, -v], [0.0; 3], R);
    }
    let mut fin = bed.clone();
    fin.push(800_000, TYPE_PROJECTILE, [15e-6, 15e-6, Z_CUT + 30e-6], [0.0, 0.0, 10.0], [0.0; 3], R);
    let an = analyze(&initial, &fin, &AnalysisOptions::default()).unwrap();
    let e_tot = 5.0 * ke([0.0, 0.0, v]);
    assert_eq!(an.ejecta.impact_energy_source, "initial projectile kinetic energy");
    assert!((an.ejecta.impact_energy_j.unwrap() - e_tot).abs() <= 1e-12 * e_tot);
    assert!((an.ejecta.energy_fraction.unwrap() - ke([0.0, 0.0, 10.0]) / e_tot).abs() < 1e-15);
    // The projectile above the initial target is not part of it: same z_s as the bare bed.
    let bare = analyze(&bed, &bed, &AnalysisOptions::default()).unwrap();
    assert_eq!(an.surface.surface_z_m, bare.surface.surface_z_m);
    assert_eq!(an.grains.initial_projectile, 5);
    assert_eq!(an.grains.missing_in_final, 4);
    assert_eq!((an.ejecta.from_projectile, an.ejecta.mean_origin_depth_m), (1, None));
}

#[test]
fn spectrum_fit_recovers_u_within_5_percent() {
    let u = 8.0e-15; // the paper's U at v = 150 m/s, N_p = 50 [P §4.2]
    let mut rng = ChaCha8Rng::seed_from_u64(2017);
    let e: Vec<f64> = (0..2000).map(|_| spectrum::quantile(rng.random(), u)).collect();
    let fit = spectrum::fit_u(&e).unwrap();
    assert!((fit.u_j / u - 1.0).abs() < 0.05, "U = {:e} for true {u:e}", fit.u_j);
    // Fisher information per sample is 1/(2U²): standard error U√(2/N) = 3.2 % at N = 2000.
    let se = u * (2.0f64 / 2000.0).sqrt();
    assert!((fit.stderr_j / se - 1.0).abs() < 0.15, "stderr {:e} vs {se:e}", fit.stderr_j);
    // No bias beyond the noise: the mean of 20 independent fits lies within 2 %.
    let mean = (0..20u64)
        .map(|s| {
            let mut rng = ChaCha8Rng::seed_from_u64(100 + s);
            let e: Vec<f64> = (0..2000).map(|_| spectrum::quantile(rng.random(), u)).collect();
            spectrum::fit_u(&e).unwrap().u_j
        })
        .sum::<f64>()
        / 20.0;
    assert!((mean / u - 1.0).abs() < 0.02, "mean of 20 fits {mean:e}");
}

#[test]
fn coordination_counts_contacts_across_the_boundary() {
    use engine::analysis::geometry::Lateral;
    let lat = Lateral { lo: [0.0, 0.0], len: [10e-6, 10e-6] };
    let d = 2.0 * R - 0.5e-9;
    // A chain of four across x = 0 ≡ 10 µm, and one grain far from all.
    let pos = vec![[10e-6 - 1.5 * d, 5e-6, 3e-6], [10e-6 - 0.5 * d, 5e-6, 3e-6], [0.5 * d, 5e-6, 3e-6], [1.5 * d, 5e-6, 3e-6], [5e-6, 1e-6, 8e-6]];
    let c = structure::coordination(lat, &pos, &[R; 5], [0.0, 5e-6]);
    assert_eq!(c.histogram, std::collections::BTreeMap::from([(0, 1), (1, 2), (2, 2)]));
    assert!((c.mean - 6.0 / 5.0).abs() < 1e-12);
    assert_eq!((c.interior_grains, c.mean_interior), (4, Some(1.5)));
}

#[test]
fn structure_profiles_and_displacement_field() {
    let bed = cut_bed(10);
    // Final: every target grain moved by a known field u = (0.1 µm, 0, −0.05 µm · z/20 µm).
    let mut fin = bed.clone();
    for p in fin.pos.iter_mut() {
        let dz = -0.05e-6 * p[2] / 20e-6;
        p[0] += 0.1e-6;
        p[2] += dz;
    }
    let dir = tempfile::tempdir().unwrap();
    // In the bed frame the field is measured relative to the bed's bottom (the drift).
    let bed_frame = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
    let drift = bed_frame.frames.as_ref().expect("frames").bed_drift_m;
    assert!((drift[0] - 0.1e-6).abs() < 1e-15 && drift[2] < 0.0 && drift[2] > -0.05e-6 * 5e-6 / 20e-6);
    for d in &bed_frame.structure.displacement_slice {
        assert!(d.displacement_m[0].abs() < 1e-15);
        assert!((d.displacement_m[2] + drift[2] + 0.05e-6 * d.initial_m[2] / 20e-6).abs() < 1e-15);
    }
    // The lab frame: the field itself.
    let an = analyze(&bed, &fin, &AnalysisOptions { bed_frame: false, ..AnalysisOptions::default() }).unwrap();
    let s = &an.structure;
    let in_slice = bed.pos.iter().filter(|p| (p[1] - SIDE / 2.0).abs() <= 5e-6).count();
    assert_eq!(s.displacement_slice.len(), in_slice);
    for d in &s.displacement_slice {
        assert!((d.displacement_m[0] - 0.1e-6).abs() < 1e-15 && d.displacement_m[1].abs() < 1e-15);
        assert!((d.displacement_m[2] + 0.05e-6 * d.initial_m[2] / 20e-6).abs() < 1e-15);
    }
    // Reference filling: the RSA bulk is φ ≈ 0.36–0.375 (denser than the cut top layer).
    assert!(s.reference_filling > 0.35 && s.reference_filling < 0.385, "φ_ref {}", s.reference_filling);
    // Column profile of the unchanged initial bed averages to 1 in the bulk (depth 3–15 µm).
    let bulk: Vec<f64> = s.column_profile.iter().filter(|b| b.lo_m >= 3e-6 && b.hi_m <= 15e-6).map(|b| b.relative_initial).collect();
    let mean = bulk.iter().sum::<f64>() / bulk.len() as f64;
    assert!((mean - 1.0).abs() < 0.08, "column relative density {mean}");
    // Shells: the first full shell below the surface holds bulk density within 10 %.
    assert!(s.shell_profile.len() >= 2);
    assert!((s.shell_profile[1].relative_initial - 1.0).abs() < 0.10, "shell 5–10 µm: {}", s.shell_profile[1].relative_initial);
    write_structure_files(dir.path(), &an).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("displacement_slice.csv")).unwrap();
    assert_eq!(csv.lines().count(), in_slice + 1);
    let col = std::fs::read_to_string(dir.path().join("column_profile.csv")).unwrap();
    assert_eq!(col.lines().count(), s.column_profile.len() + 1);
    for f in ["shell_profile.csv", "coordination.csv", "energy_spectrum.csv"] {
        assert!(dir.path().join(f).exists(), "{f}");
    }
}

/// On a box narrower than the bed is deep, the shells reach past half the box side (to L/√2 or
/// the floor), and the truncated ones are per the volume they sample: bulk density still (per
/// nominal half-shell they would read low by their sampled fraction).
#[test]
fn shells_past_half_the_box_side_sample_the_cell() {
    let side = 24e-6;
    let bed = cut_above(&random_bed(&BedSpec::silica(side, Z_CUT + 4e-6, 3)).expect("bed"), Z_CUT);
    let s = analyze(&bed, &bed, &AnalysisOptions::default()).unwrap().structure;
    let truncated: Vec<_> = s.shell_profile.iter().filter(|b| b.sampled_fraction < 0.99).collect();
    assert!(s.shell_profile.last().unwrap().hi_m > side / 2.0 && !truncated.is_empty(), "{:?}", s.shell_profile);
    for b in &truncated {
        assert!(b.sampled_fraction > 0.3, "{b:?}");
        assert!((b.relative_initial - 1.0).abs() < 0.10, "truncated shell {b:?}");
    }
    assert!(s.shell_profile.iter().all(|b| b.sampled_fraction > 0.0 && b.sampled_fraction <= 1.0));
}

#[test]
fn json_keys_match_result_json() {
    let bed = cut_bed(11);
    let mut fin = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], 5e-6, 5e-6).0;
    fin.push(999_999, TYPE_TARGET, [5e-6, 5e-6, 40e-6], [0.0, 0.0, 1.0], [0.0; 3], R);
    fin.push(999_998, TYPE_TARGET, [9e-6, 5e-6, 40e-6], [0.0, 0.0, 2.0], [0.0; 3], R);
    let an = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
    let v = serde_json::to_value(&an).unwrap();
    for k in ["volume_m3", "depth_m", "radius_m", "aspect_ratio", "ellipsoid_volume_m3"] {
        assert!(v["crater"][k].is_number(), "crater.{k} = {}", v["crater"][k]);
    }
    for k in ["yield", "from_projectile", "from_target", "spectrum_u_j", "energy_fraction", "mean_origin_depth_m"] {
        assert!(v["ejecta"].get(k).is_some(), "ejecta.{k} missing");
    }
    assert_eq!(v["ejecta"]["yield"], 2);
    assert_eq!(v["ejecta"]["cluster_sizes"], serde_json::json!({"1": 2}));
    assert_eq!(v["ejecta"]["energies_j"].as_array().unwrap().len(), 2);
    assert!(v["surface"]["surface_definition"].as_str().unwrap().contains("probe radius"));
}

#[test]
fn dump_round_trip_gives_identical_analysis() {
    let bed = cut_bed(12);
    let mut fin = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], 7e-6, 7e-6).0;
    fin.push(999_999, TYPE_PROJECTILE, [5e-6, 5e-6, 40e-6], [0.1, -0.2, 1.3], [1e3, 0.0, -2e3], R);
    let dir = tempfile::tempdir().unwrap();
    let (pi, pf) = (dir.path().join("initial.dump"), dir.path().join("final.dump"));
    write_dump(&pi, &bed).unwrap();
    write_dump(&pf, &fin).unwrap();
    let (ri, rf) = (read_dump(&pi).unwrap(), read_dump(&pf).unwrap());
    assert_eq!((&ri, &rf), (&bed, &fin), "bit-exact snapshots after write and read");
    let opts = AnalysisOptions::default();
    let direct = serde_json::to_string(&analyze(&bed, &fin, &opts).unwrap()).unwrap();
    let via_files = serde_json::to_string(&analyze(&ri, &rf, &opts).unwrap()).unwrap();
    assert_eq!(direct, via_files);
}

fn impact(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_impact")).args(args).output().expect("run impact")
}

#[test]
fn impact_analyze_cli_good_and_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let bed = cut_bed(13);
    let fin = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], 6e-6, 6e-6).0;
    let (pi, pf) = (dir.path().join("initial.dump"), dir.path().join("final.dump"));
    write_dump(&pi, &bed).unwrap();
    write_dump(&pf, &fin).unwrap();
    let (si, sf) = (pi.to_str().unwrap(), pf.to_str().unwrap());

    let out = impact(&["analyze", "--initial", si, "--final", sf, "--json"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let lib = analyze(&bed, &fin, &AnalysisOptions::default()).unwrap();
    assert_eq!(v["crater"]["volume_m3"].as_f64().unwrap(), lib.crater.volume_m3, "CLI and library agree exactly");
    assert_eq!(v["ejecta"]["yield"], 0);

    // Bad input: malformed dump, missing file, bad option values. Exit 2, one line on stderr.
    let bad = dir.path().join("bad.dump");
    let text = std::fs::read_to_string(&pf).unwrap().replacen("ITEM: ATOMS id type x y z", "ITEM: ATOMS id type x y q", 1);
    std::fs::write(&bad, text).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["analyze", "--initial", si, "--final", bad.to_str().unwrap()], "line 9"),
        (vec!["analyze", "--initial", "/nonexistent/initial.dump", "--final", sf], "cannot read"),
        (vec!["analyze", "--initial", si, "--final", sf, "--probe-radius", "-3e-6"], "--probe-radius"),
        (vec!["analyze", "--initial", si, "--final", sf, "--voxel", "nan"], "--voxel"),
        (vec!["analyze", "--initial", si, "--final", sf, "--impact-energy", "0"], "--impact-energy"),
        (vec!["analyze", "--initial", si, "--final", sf, "--np-type", "0"], "--np-type"),
    ];
    for (args, what) in cases {
        let out = impact(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: stderr {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line expected, got {err}");
        assert!(err.contains(what), "{args:?}: '{err}' should mention '{what}'");
        assert!(out.stdout.is_empty(), "{args:?}: nothing on stdout");
    }
}

/// Issue 9: a bed that drifts rigidly (the free bottom takes up the projectile's momentum)
/// biases the fixed-slab crater volume by ≈ A·Δz and moves grains across the fixed yield cut; the
/// bed-frame values recover the undrifted crater and yield.
#[test]
fn a_rigidly_drifting_bed_is_measured_in_its_own_frame() {
    let bed = cut_bed(3);
    let opts = AnalysisOptions::default();
    let z_s = analyze(&bed, &bed, &opts).unwrap().surface.surface_z_m;
    let (mut still, removed) = carve_ellipsoid(&bed, [SIDE / 2.0, SIDE / 2.0, Z_CUT], 6e-6, 6e-6);
    // Five carved grains 1 µm above the yield cut, flying up.
    for (m, &i) in removed.iter().take(5).enumerate() {
        still.push(bed.id[i], TYPE_TARGET, [3e-6 + 4e-6 * m as f64, 7e-6, z_s + 4.5e-6], [0.0, 0.0, 2.0], [0.0; 3], R);
    }
    let base = analyze(&bed, &still, &opts).unwrap();
    assert_eq!(base.ejecta.yield_count, 5);
    let drift = [0.3e-6, -0.2e-6, -1.5e-6];
    let mut drifted = still.clone();
    for p in drifted.pos.iter_mut() {
        for k in 0..3 {
            p[k] += drift[k];
        }
        p[0] = p[0].rem_euclid(SIDE);
        p[1] = p[1].rem_euclid(SIDE);
    }
    // The lab frame (physics.md §9 literally): V grows by the slab's cross-section times the
    // drop; the five grains fell below the fixed cut.
    let lab = analyze(&bed, &drifted, &AnalysisOptions { bed_frame: false, ..opts.clone() }).unwrap();
    let area = SIDE * SIDE;
    let excess = lab.crater.volume_m3 - base.crater.volume_m3;
    assert!((excess / (area * 1.5e-6) - 1.0).abs() < 0.1, "lab-frame excess {excess:e} vs A·Δz {:e}", area * 1.5e-6);
    assert_eq!(lab.ejecta.yield_count, 0);
    // The bed frame (default): the undrifted values, and the lab values beside them.
    let an = analyze(&bed, &drifted, &opts).unwrap();
    let f = an.frames.clone().expect("grains below the slab define the drift");
    assert_eq!(f.measured_in, "bed");
    for (k, (got, want)) in f.bed_drift_m.iter().zip(drift.iter()).enumerate() {
        assert!((got - want).abs() < 1e-12, "axis {k}: drift {got:e} vs {want:e}");
    }
    assert!(f.drift_reference_grains > 500, "{} reference grains", f.drift_reference_grains);
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(rel(an.crater.volume_m3, base.crater.volume_m3) < 1e-3, "V {:e} vs {:e}", an.crater.volume_m3, base.crater.volume_m3);
    assert!(rel(an.crater.volume_voxel_m3, base.crater.volume_voxel_m3) < 1e-3);
    assert!((an.crater.depth_m - base.crater.depth_m).abs() < 1e-9 && (an.crater.radius_m - base.crater.radius_m).abs() < 1e-9);
    assert_eq!(an.ejecta.yield_count, 5);
    assert_eq!(an.ejecta.ids, base.ejecta.ids);
    assert!(rel(an.ejecta.mean_origin_depth_m.unwrap(), base.ejecta.mean_origin_depth_m.unwrap()) < 1e-12);
    let other = f.other.as_ref().expect("the other frame");
    assert_eq!(other.frame, "lab");
    assert_eq!((other.volume_m3, other.depth_m, other.yield_count), (lab.crater.volume_m3, lab.crater.depth_m, 0));
    // Other grains than the measured frame's: the other frame lists its own (here none).
    let listed = other.ejecta.as_ref().expect("the lab frame's ejecta differ from the bed's");
    assert!(listed.ids.is_empty() && listed.energies_j.is_empty());
    assert!(listed.cluster_sizes.is_empty() && listed.origin_depths_m.is_empty() && listed.origin_radii_m.is_empty());
    assert_eq!((listed.from_projectile, listed.from_target), (0, 0));
    // The cut's sensitivity against the fixed surface: the lab frame's own counts, each cut's.
    let cuts = |y: &[engine::analysis::ejecta::CutYield]| y.iter().map(|c| (c.cut_m, c.yield_count)).collect::<Vec<_>>();
    assert_eq!(cuts(&other.yield_by_cut), cuts(&lab.ejecta.yield_by_cut));
    assert_eq!(other.yield_by_cut.iter().find(|c| c.cut_m == 3.5e-6).map(|c| c.yield_count), Some(0));
    let back = lab.frames.expect("frames").other.expect("the other frame");
    assert_eq!(back.frame, "bed");
    assert_eq!((back.volume_m3, back.yield_count), (an.crater.volume_m3, 5));
    let listed = back.ejecta.as_ref().expect("the bed frame's ejecta differ from the lab's");
    assert_eq!((&listed.ids, &listed.energies_j), (&an.ejecta.ids, &an.ejecta.energies_j), "the bed frame's grains, as measured there");
    assert_eq!((&listed.cluster_sizes, &listed.origin_depths_m, &listed.origin_radii_m), (&an.ejecta.cluster_sizes, &an.ejecta.origin_depths_m, &an.ejecta.origin_radii_m));
    assert_eq!((listed.from_projectile, listed.from_target), (an.ejecta.from_projectile, an.ejecta.from_target));
    assert_eq!(cuts(&back.yield_by_cut), cuts(&an.ejecta.yield_by_cut));
    // Without drift both frames agree.
    let f0 = base.frames.expect("frames");
    assert!(f0.bed_drift_m.iter().all(|d| d.abs() < 1e-15));
    let other0 = f0.other.expect("the other frame");
    assert_eq!((other0.volume_m3, other0.depth_m, other0.yield_count), (base.crater.volume_m3, base.crater.depth_m, 5));
    assert!(other0.ejecta.is_none(), "the same grains: not listed again");
    // Without the other frame only the drift is recorded.
    let only = analyze(&bed, &drifted, &AnalysisOptions { other_frame: false, ..opts.clone() }).unwrap();
    assert!(only.frames.expect("frames").other.is_none());
    assert_eq!(only.crater.volume_m3, an.crater.volume_m3);
}
