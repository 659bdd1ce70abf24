//! Why ours differs: the causes of disagreement that a measurement has shown, each with the rows
//! it explains and the committed logs that hold the measurement (issue 9: the report "says
//! plainly where they agree, where they do not, and why").
//!
//! The report prints a cause only while one of its rows disagrees, and lists the disagreeing
//! rows that no measured cause covers, so that an open question is never dressed as an answer.
//! The texts quote the logs' numbers; the logs carry the commands that reproduce them.

use super::paper::{Comparison, Verdict};
use std::fmt::Write as _;

/// One measured cause of disagreement.
#[derive(Debug, Clone, Copy)]
pub struct Cause {
    /// The §10 rows it explains (ids as in the report: "6", "35a").
    pub rows: &'static [&'static str],
    /// What was measured, and what it means for these rows.
    pub text: &'static str,
    /// Committed files, relative to the repository root, that hold the measurement.
    pub evidence: &'static [&'static str],
    /// Whether it explains anything for a study whose runs had these engine arguments.
    pub applies: fn(&[Vec<String>]) -> bool,
}

fn always(_: &[Vec<String>]) -> bool {
    true
}

/// The sliding-limit factor of one run's engine arguments (`--contact-options`'s
/// `sliding_yield_factor`; 1 = Eq. 3 as printed, the engine default).
fn sliding_factor(args: &[String]) -> f64 {
    super::arg_value(args, "--contact-options")
        .and_then(|j| serde_json::from_str::<serde_json::Value>(&j).ok())
        .and_then(|v| v.get("sliding_yield_factor").and_then(serde_json::Value::as_f64))
        .unwrap_or(1.0)
}

/// The reading of Eq. 3 explains a disagreement only where some run read it as printed: a study
/// run entirely with G a²/(2π) that still disagrees needs another cause.
fn some_run_reads_eq3_as_printed(runs: &[Vec<String>]) -> bool {
    runs.iter().any(|a| sliding_factor(a) == 1.0)
}

/// The measured causes, roughly in the order of the rows they explain.
pub const CAUSES: &[Cause] = &[
    Cause {
        rows: &["2"],
        text: "the study's grid is not finished yet (its coverage is listed below); `sweep run` resumes it",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["5"],
        text: "Ω here is the box volume over the grains, which counts the less dense layers at the rough top and against the bottom; \
               the interior's filling factor 0.3600 (target construction, in the model choices below) gives (4/3)πR³/φ = 5.11 µm³, the paper's value",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["6", "17", "23a", "23b", "24", "25a", "26", "36", "40c"],
        text: "the yield and the ejecta's energy are where the reading of the paper's Eq. 3 shows (the study's reading is in the model choices below, \
               contact options). As printed, f_slide = ½Gπa² (physics.md §11 #4), the exemplary impact gives Y = 585, d/r = 1.43 and an energy fraction of 0.81 %; \
               read as G a²/(2π), the typo physics.md suspects (`--contact-options '{\"sliding_yield_factor\": 0.10132118364233778}'`, 1/π²), it gives 338, 1.61 and 0.28 % \
               against the paper's 291, 1.62 and 0.3 %, with a crater volume 14 % smaller; at 25 m/s the yield of N_p = 50 goes from 72 to 51, of N_p = 150 from 131 to 76, \
               against ≈ 48 and ≈ 70 of the paper's Eq. 11 scaled to its 291 (the fitted U does not move closer either way). Brilliantov's damping factor 3/2 (§11 #5) gives 372, 1.54, 0.59 %. \
               On a 30 µm box (N_p = 20, 150 m/s, two impact points) the crater volume hardly moves with any open choice while the yield does: \
               ×0.57 for the G a²/(2π) reading, ×0.61 for the 3/2 damping, ×1.70 for the halved f_adh of `dmt-reduced`",
        evidence: &[
            "results/bench/yield-paper-choices-2026-12-14.log",
            "results/bench/slide-reading-2026-12-22.log",
            "results/bench/yield-sensitivity-2026-12-14.log",
        ],
        applies: some_run_reads_eq3_as_printed,
    },
    Cause {
        rows: &["18"],
        text: "the cells the maximum is taken over. The paper studied the aspect ratio of N_p = 100–500 \"for small impact velocities\" only \
               [P §3.3] (10 and 25 m/s, rows 19a, 19b), so its \"largest aspect ratio was around 1.6\" is a maximum over N_p < 100 at every speed \
               and the large projectiles at v ≤ 25 m/s. Over those cells ours lies inside the row's band (the row's text gives it live; at 89 of 128 \
               jobs 1.66, the exemplary case over its two impacts against the paper's own 1.62, then 1.65 at N_p = 500, 25 m/s). At 89 of 128 jobs \
               every cell above the band's 1.84 is one the paper's aspect ratios leave out: N_p ≥ 200 at v ≥ 50 m/s (1.86–2.12; N_p = 300 at \
               50–100 m/s, 500 at 50–75 m/s, 200 at 100–150 m/s), craters 36–47 µm deep in the 70.7 µm bed",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["23b"],
        text: "the paper's \"< 1 %\" for N_p > 10 cannot hold at its own exemplary case (N_p = 50): with its Y = 291 the fraction Y/(V/Ω) stays below \
               1 % (1.15 % with the rule's margin) only for V ≥ 1.49e-13 m³ (1.29e-13) at its Ω = 5.11 µm³, and a crater of its d/r = 1.62 holding that \
               (V ≈ (2π/3) r² d, which holds but for small craters [P §3.3]) has r ≥ 35.3 µm (33.7 µm): a diameter of 67–71 µm in the 70.7 µm periodic box. \
               Any crater narrower than the box gives more with the paper's own Y and d/r; the row's largest fraction is at our exemplary impact, whose Y \
               and d/r agree with the paper's (rows 6, 17)",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["26"],
        text: "the paper's \"below approximately 25 m/s [...] for N_p larger than around 10\" does not hold at its own edge by its own numbers. Its Eq. 11, \
               Y ∝ v N_p^{1/3}, through its exemplary Y = 291 (N_p = 50, 150 m/s) gives at 25 m/s Y/N_p = 2.84 for N_p = 10, 1.79 for 20, 1.36 for 30 and \
               0.97 for 50, and through its Y = 69 of N_p = 5 at 100 m/s 2.17, 1.37, 1.04 and 0.74: the cells of the row's edge, v = 25 m/s with N_p = 10–50, \
               erode or sit on the boundary by the paper's own law. Its boundary Y = N_p lies at v* = 8.8–11.5 m/s for N_p = 10, 14–18 for 20, 26–34 for 50 \
               and 41–53 for 100 (the two anchorings): it rises as N_p^{2/3}, so \"below 25 m/s\" ensures growth by that law only from N_p ≈ 30–50 on. Our boundary is \
               in the row's text, from the cell means over every speed",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["35a", "35b"],
        text: "the depth of origin is measured below z_s, the mean height of the probe-accessible surface, which lies 0.92 µm below the highest grain centre of the \
               target: many ejecta stood out of that mean surface. Rows 35c and 35d measure it below the highest grain instead (in the study of 2026-12-14, \
               with Eq. 3 as printed, both then agreed with the paper; their verdicts above are this study's), and the yield hardly depends on the choice \
               (541 → 536 at the exemplary case there). Row 35e compares what no surface reference moves, the increase from 25 to 150 m/s",
        evidence: &["results/bench/surface-reading-2026-12-14.log"],
        applies: always,
    },
];

/// Measured leads: what a measurement has shown about a disagreement without explaining it. A lead
/// is printed while one of its rows disagrees, and its rows stay on the list of rows without a
/// measured cause.
pub const LEADS: &[Cause] = &[
    Cause {
        rows: &["39"],
        text: "the grains a higher cut misses are slow ejecta still in flight at 20 µs. In the fixed frame's final dumps of 18 grid runs with Y ≥ 20, \
               the 10 µm cut counts 18 % fewer grains than the 3.5 µm one; of the 382 grains between the two heights 86 % still rise and 68 % would pass \
               10 µm within another 20 µs at their speed (there is no gravity in the model), and the exemplary impact run on to 50 µs changes by 1.9 % \
               (row 39's text). So the sensitivity measures how many ejecta are slow, the excess the fitted U shows (the lead for rows 33a–40b below), not \
               grains the cut decides about",
        evidence: &["results/bench/cut_band.py", "results/bench/cut-band-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["14a", "14b", "15a", "15b", "16a", "16b", "25a", "25b"],
        text: "the laws bend at low speed, so an exponent depends on the speeds it is fitted over (the local exponents, `fig_local_exponents`, and \
               the fits over v ≥ 25 m/s under Power laws; the paper draws its exponents as lines \"to guide the eye\" [P Figs. 5, 6] and names no range). \
               At 73 of 128 jobs the slope of ln d against ln v falls from 1.3–1.5 between 5 and 10 m/s and 0.75–0.79 between 10 and 25 m/s to \
               0.3–0.5 above 25 m/s (but for the single grain, N_p = 1), that of ln Y from 1.9–2.2 between 10 and 25 m/s to 0.7–1.3 above 50 m/s, that \
               of ln V from 1.4–1.6 between 5 and 10 m/s to 0.8–1.2 above 25 m/s. Fitted over v ≥ 25 m/s, α′ is 0.40 [0.35, 0.46] and 0.41 [0.39, 0.45] \
               for N_p below and above 100 (the paper's 1/3, just outside, and 4/9, inside), α for N_p < 100 1.11 (the paper's 1, inside) and ε 1.13 \
               instead of 1.48; but ν and α for N_p ≥ 100 fall further from the paper's (0.48 and 0.92 against 2/3 and 4/3) and ζ rises to 0.52. The \
               range accounts for most of the depth's and the yield's velocity exponents, not for the volume's steepening with N_p that the paper \
               reports nor for ζ",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["15c", "25b"],
        text: "the size dependence is not one power law: small and large projectiles follow different ones, and the large follow the paper's. \
               Fitted jointly on each side of N_p = 100 (the table of size exponents under Power laws), at 75 of 128 jobs β is 1.01 [0.83, 1.15] \
               for N_p < 100 and 0.74 [0.65, 0.83] for N_p ≥ 100, 0.69 [0.67, 0.71] over v ≥ 25 m/s (the paper's 2/3), and ζ over v ≥ 25 m/s \
               0.57 [0.52, 0.62] and 0.35 [0.28, 0.42] (the paper's 1/3 inside for the large), while β′ stays at 0.30–0.33 on both sides (the \
               paper's 1/3). Per speed, the slope of ln V against ln N_p of the large projectiles falls from 0.79 ± 0.04 and 0.77 ± 0.01 at 5 and \
               10 m/s to 0.67–0.70 at 25–75 m/s — the paper's 2/3, \"closer to one\" for large, slow projectiles [P §3.2] — while that of the \
               small lies at 0.92–1.30 from 10 to 75 m/s; ln Y's is 0.27–0.39 for the large and 0.60–0.61 for the small at 25–75 m/s. The fits \
               over all sizes average the two: what differs from the paper is the small projectiles' V ∝ N_p and Y ∝ N_p^0.6",
        evidence: &["results/bench/size_exponents.py", "results/bench/size-exponents-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["24"],
        text: "Eq. 12 is Eq. 11 over Eq. 8 with ε = α (\"assuming α = 1\" [P §4.1]) and ζ = β − 1/3, so Y N_p^{1/3}/(V/Ω) goes as \
               v^(ε−α) N_p^(ζ−β+1/3). At 75 of 128 jobs 14 of the row's then 17 runs were of N_p ≥ 100, all of them at v ≥ 25 m/s; fitted there, \
               ζ − β + 1/3 = 0.345 − 0.690 + 0.333 = −0.01 (the size dependence cancels, as the paper has it) but ε − α = 1.05 − 0.92 = 0.13 \
               (ε the paper's 1, inside [0.99, 1.13]; α 0.92 [0.90, 0.95] against its 4/3): the ratio rises with speed, ≈ 0.2 at 25 m/s, the \
               paper's constant, and ≈ 0.25 above 50 m/s (the row's text by speed), and its mean over runs depends on the speeds the craters \
               above 2000 Ω come from. With the paper's own α = 4/3 for N_p ≥ 100 and ε = 1 the ratio would fall as v^(−1/3) instead",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["12"],
        text: "the compaction-wave speed depends on the times it is taken between, which the paper does not give (\"travels outward with a speed of roughly \
               1–1.25 m/s, while it loses intensity\"). The exemplary impact's shell maximum (row 12's track: 24.8 µm at 2 µs, 33 µm at 5 µs, 33.6 µm at \
               10 µs, 33.6 µm at 20 µs in its reference-mode run) moves at 2.8 m/s from 2 to 5 µs, at 1.1 m/s between 2 and 10 µs (the times of the paper's Fig. 2) and at 0.5 m/s \
               between 2 and 20 µs; the fit over every state, which the verdict uses, gives less than half a metre per second (the row's text) because the maximum stops with the crater",
        evidence: &[],
        applies: always,
    },
    Cause {
        rows: &["9a", "10a", "11"],
        text: "where the bed is compacted. At 2 µs a map of the compaction (φ_after − φ_before)/φ̄ in rings of 5 µm around the axis and layers of 5 µm \
               below z_s holds +21 to +30 % in the side walls (15–20 µm from the axis, 5–25 µm deep) and +43 % under the floor (within 5 µm of the \
               axis, 25–30 µm deep) of a crater 23.2 µm deep and 14.5 µm in radius: the walls are compacted as much as the paper's shells (25 %), the floor \
               twice its column (20 %). The excess of rows 9a and 10a lies below the floor, on the axis. Spherical shells around the surface point cut \
               through this elongated crater's cavity and walls at once and read 17 % (row 11)",
        evidence: &["results/bench/compaction-map-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["35c", "35d"],
        text: "one depth shift, common to both speeds. Below the highest grain centre our ejecta start 0.30 ± 0.08 µm (N_p = 50 at 25 m/s: \
               201 target ejecta of 5 impacts; the error combines both standard errors) and 0.16 ± 0.06 µm (150 m/s: 1624 ejecta of 5 impacts) \
               shallower than the paper's, 3.6σ and 2.9σ off but within 1.4σ of each other; one common shift, −0.20 ± 0.05 µm (χ² 1.95 for one \
               degree of freedom), brings both to the paper (1.00 and 1.57 µm), and their increase agrees (row 35e). Where the shift comes from \
               is not settled: the paper counts the depth from \"the original surface\" without saying how it places it (its reference would lie \
               ≈ 0.2 µm, 0.3 R, above our highest grain centre), and the model's sliding limit moves the depth as much — with Eq. 3 as printed \
               the exemplary impact's ejecta started 1.69 µm below the highest grain (Y 541), 0.35 µm deeper than with the study's reading. \
               Both cells complete (5 impacts each); with three impacts per cell the rows' Student-t intervals still reached the paper's",
        evidence: &["results/bench/origin_offset.py", "results/bench/origin-offset-2026-12-25-113jobs.log", "results/bench/surface-reading-2026-12-14.log"],
        applies: always,
    },
    Cause {
        rows: &["19a", "20a"],
        text: "where r is measured. The paper takes r from \"the diameter of the crater top opening\" [P §3.3] and names no height; the study \
               measures the opening 2R below z_s, under the surface roughness (physics.md §9 [R]). A bowl narrows with depth, so a shallow crater's \
               d/r depends on that height and a deep one's hardly. Re-measured on the kept final dumps (`impact analyze --radius-depth`), with r \
               taken 1R below z_s or extrapolated to z_s along the walls (a line through r at 1.5R–4R): N_p = 100–500 at 10 m/s (5 runs, d = \
               13–18 R) gives d/r 0.816 and 0.816 against the study's 0.885 (the paper's ≈ 0.8), N_p = 10 at 25 m/s 1.12 and 1.06 against 1.21 \
               (hemispheric: ≤ 1.15), but N_p = 100–500 at 25 m/s (4 runs, d = 24–39 R) 1.43 against 1.49, further from the paper's ≈ 1.6 (row \
               19b, at 81 of 128 jobs, agreed then), and the exemplary crater (its 50 µs run) 1.57 against 1.60. At z_s itself the opening runs into the rough \
               top's dips (r 1.0–1.8 times that at 2R). Read at the top opening rows 19a and 20a would agree and 19b move away: the height accounts \
               for the shallow craters' excess; the study keeps one height, physics.md's 2R, for every crater",
        evidence: &["results/bench/radius_depth.py", "results/bench/radius-depth-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["19b"],
        text: "d/r of the large projectiles at 25 m/s still grows with their size, because r does not keep up with d. The paper found d/r \
               \"not to change further\" over N_p = 100–500, \"fixed at values of around [...] 1.6\" [P §3.3]; the row pools those cells. With \
               every impact of those cells finished ours rises from 1.36 (N_p = 100) through 1.42 (150, 5 impacts), 1.48 (200, 3 impacts) and 1.52 (300) \
               to 1.65 (500): d ln(d/r) / d ln N_p = 0.115 ± 0.011 over the 5 cells, so the pool's 1.46 lies below the paper's value, which ours reaches only at \
               N_p = 500. The depth scales with the projectile, d ∝ N_p^0.303±0.011 (the paper's 1/3, row 16c), d = 3.5–3.7 r_p with r_p = R \
               (N_p/φ)^{1/3}; the radius grows as N_p^0.187±0.016, as r_p plus a reach of 8.6–10.0 µm that hardly depends on size. A fixed d/r \
               needs r ∝ N_p^{1/3} as well. The same holds at 50 and 75 m/s (d ∝ N_p^0.31, N_p^0.26; r ∝ N_p^0.15, N_p^0.14; reach 11–15 µm), so \
               d/r grows with the size at every speed from 25 m/s (slope 0.11–0.15). At 10 m/s ours is fixed, as the paper has it (0.84–0.94, slope \
               −0.03 ± 0.05; d and r grow alike, as N_p^0.23 and N_p^0.26; row 19a's excess is the height where r is measured, the lead above). \
               Nor is it the sliding limit's reading: with Eq. 3 as printed (the grid's first jobs, results/paper-printed-slide-2026-12-22/) \
               d/r at 25 m/s rises over N_p = 50–200 as steeply (slope 0.148 against the study's 0.139 over the same cells), the reach 0.1–1.2 µm \
               wider. Nor is it the aggregate breaking up, nor the probe: rigid spheres dig craters with the same reach. The grid's monomer of \
               radius 3R (row 40) makes r = 9.87 and 11.87 µm at 20 and 30 m/s; one of 5R at 30 m/s (reference mode, the grid's target and model) \
               makes r = 13.87 µm, one of 7R at 20 m/s 14.05 µm: the 3R's plus the 2R and 4R by which they are wider (13.39 and 12.91 µm), not \
               the 3R's scaled with the radius (19.78 and 23.03 µm; they lie 0.07 and 0.11 of the way there). The depth follows neither rule \
               alone: d = 31.07 µm for 5R at 30 m/s, the 3R's 18.45 µm scaled by 5/3 to within 1 %, but 53.83 µm for 7R at 20 m/s, 1.68 times \
               the 3R's 13.72 µm scaled by 7/3. The opening is set first, 93–95 % of its final width at 5 µs, while the 7R's depth grows until \
               11 µs (their 1 µs frames). Re-measured with probe spheres of 1.5 and 4.5 µm instead of 3 µm, r of those craters and of the \
               kept aggregate craters at 25 m/s with r ≥ 11 µm moves by −0.8 to +2.5 µm: the reach stays. So the reach is a length of the \
               bed's, the same under rigid spheres as under the breaking aggregates; what sets it (the bed's cohesion, the width of its \
               sheared zone) is not measured yet",
        evidence: &["results/bench/aspect_by_size.py", "results/bench/aspect-by-size-2026-12-25-113jobs.log", "results/bench/aspect-by-size-printed-slide-2026-12-25.log",
                    "results/bench/monomer_reach.py", "results/bench/monomer-reach-2026-12-25.log"],
        applies: always,
    },
    Cause {
        rows: &["8", "9a", "10a", "18", "20a", "23a", "25a", "34c"],
        text: "the target's construction. The study's target grows by sticky insertion (physics.md §8, algorithm S); the paper fills \
               \"grains homogeneously into a box\" [P §2.1], which algorithm T reads literally (`impact target --construction aggregation`: uniform \
               centres, de-overlap, adhesive aggregation). Tuned to the same interior φ and ⟨C⟩ (0.361 and 2.72 at paper size against S's 0.360 and \
               2.76), T has as many dangling grains (78 % of the interior in the 2-core, S 79 %) but a tenth of S's triangles (0.018 per grain against \
               0.158). The exemplary impact on a T target gives at 2 µs the same depth (23.25 against 23.22 µm, row 8) and a column compaction of \
               +32 % against +41 % (within the ±12 points of counting noise; row 9a), and at 20 µs Y = 404 against 325, d/r 1.55 against 1.62, V −21 %, \
               the column's compaction +51 % against +27 % (row 10a) and U ×0.83 (row 34c). On the 30 µm stand-in (two realisations each) T \
               lowers d/r by ×0.88–0.93 (rows 18, 20a), leaves U within ×1.05 and its single grain at 100 m/s still ejects 17–47 target grains \
               (row 23a), and the yield's rise from 25 to 150 m/s (N_p = 20) is steeper: ln(Y₁₅₀/Y₂₅)/ln 6 = 1.89 against 1.60 (row 25a). \
               No row but the aspect ratios comes closer to the paper on T; the study keeps S",
        evidence: &["results/bench/exemplary-on-t-2026-12-24.log", "results/bench/target-construction-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["14b", "15b", "24", "25a", "25b"],
        text: "the frame of the yield and of the volume. The free bottom lets the bed drift down with the projectile's momentum, and the engine measures in \
               the frame of the bed, shifted back by the drift of its bottom. The study counts the ejecta against the original surface fixed \
               in space, as the paper does (\"removed by at least 3.5 µm above the original surface\" [P §4.1]; `frames.other` of every \
               result, `orchestrator/src/frame.rs`): the bed does not drift as a rigid body. By the final dump the bottom of the bed sank \
               8.6 µm after N_p = 500 at 75 m/s while its top layer far from the crater sank 6.5 µm (22 and 8.2 µm at 150 m/s, where the \
               compression reaches the free bottom), so the bed frame lifts the surface layer over the cut and grains at rest count as \
               ejecta: Y 709 against 385, 8689 against 774 in the fixed frame; where the drift stays below 1 µm the frames agree to a few \
               grains. Counted in the bed frame, row 24 read 0.56 ± 0.26 (that one run; 0.236 ± 0.008 in the fixed frame, the paper's 0.2) \
               and Eq. 11 ε = 1.55, ζ = 0.55 over the first 49 jobs (1.44, 0.46 in the fixed frame): neither frame gives the paper's 1 and \
               1/3. At N_p = 500, 150 m/s the crater's floor reaches the volume slab's lower face, so its crater is box-limited and left out. \
               A third frame, the final state shifted back by the drift of the top layer far from the crater, puts Y between the two \
               (449 at N_p = 500, 75 m/s; 624 at N_p = 200, 150 m/s, against 500 fixed and 811 bed) and V at ×0.91–1.15 of the bed frame's \
               over the 7 runs whose bed drifted ≥ 1 µm and whose crater is not box-limited. Plain least-squares fits over the first 49 jobs move little with it: ε = 1.46, \
               ζ = 0.47 (fixed frame 1.44, 0.45); for N_p ≥ 100, ν = 0.562 and α = 1.117 against 0.554 and 1.102 in the bed frame. No \
               frame brings Eqs. 7, 8 or 11 to the paper's exponents",
        evidence: &["results/bench/yield-frame-2026-12-24.log", "results/bench/bed-rigidity-2026-12-24.log", "results/bench/bed-frame-volume-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["25a", "25b"],
        text: "the fit's weights. The joint fit of Eq. 11 weighs every cell alike in ln Y (one point per cell), and the eight runs at 5 m/s with Y > 0 count \
               1–7 ejecta, whose ln Y scatters by 38–100 % from counting alone. Over the 99 grid runs of 113 of 128 jobs (the yield in the fixed frame, as the \
               report counts it; every run a point), ordinary least squares gives ε = 1.43, ζ = 0.48; without 5 m/s ε = 1.36, ζ = 0.50; weighted by \
               σ² = 1/Y + 0.15² (counting noise and the paper's 15 % scatter) ε = 1.23, ζ = 0.48; Poisson maximum likelihood of the counts (Y = 0 kept) \
               ε = 1.17, ζ = 0.45 (over the first 43 jobs 1.42/0.49, 1.21/0.56, 1.29/0.55 and 1.28/0.60). No estimator gives the paper's ε = 1 or \
               ζ = 1/3: the yield rises faster than linearly with v and faster than N_p^{1/3} whichever way the runs are weighed, though the \
               weights that follow the counting noise bring ε down by 0.2–0.3",
        evidence: &["results/bench/yield-exponent-2026-12-25-113jobs.log", "results/bench/yield-exponent-2026-12-24.log"],
        applies: always,
    },
    Cause {
        rows: &["23a", "29"],
        text: "a single grain ejects target grains in this model. On the 30 µm stand-in N_p = 1 ejects 10–19 target grains at 75 m/s and 26–30 at \
               100 m/s (three impact points each; the grain itself is reflected in 3 of the 6 runs), where the paper's single grain at 100 m/s is \
               reflected with no target grain (row 29). The grid's N_p = 1 at 75 m/s (1 reflected, 13 target grains, in a crater of 103 µm³ by the \
               alpha shape, 270 µm³ by the voxel route and by (2π/3) r² d) gives row 23a's largest fraction. The paper's own numbers do not make the single \
               grain an exception: its Eq. 11 (Y ∝ N_p^{1/3}) from its N_p = 5 at 100 m/s (Y = 69, 3 of them projectile grains [P §4.1]) predicts \
               69/5^{1/3} ≈ 40 ejecta for N_p = 1, and its statement rests on one run. A target built by the paper's homogeneous filling (algorithm T, \
               the target-construction lead) does not stop the ejection either: 17–47 target grains at 100 m/s on the stand-in. Nor does one open \
               model choice of physics.md §6/§11 (same three points at 100 m/s): Eq. 3's sliding limit as printed ejects 47–62 target grains and \
               reflects the grain every time, the clamped repulsion 23–25, and the Brilliantov damping factor 3/2, the most dissipative, still \
               6–15 (the grain reflected once)",
        evidence: &[
            "results/bench/single-grain-2026-12-24.log",
            "results/bench/target-construction-2026-12-24.log",
            "results/bench/single-grain-choices-2026-12-24.log",
        ],
        applies: always,
    },
    Cause {
        rows: &["33b"],
        text: "the spectra's tail is lighter than Eq. 13's, not only steeper than its E⁻² limit. Eq. 13 puts 1 − (10/11)² = 17.4 % of the ejecta \
               above 10 U, and the row's estimator reads α = 1.93 on its tail (E⁻² is reached only asymptotically). At 113 of 128 jobs, every spectrum cell \
               complete (5 impacts each), the exemplary cell has 11.5 ± 1.0 % of its ejecta above 10 U (6.1σ below the law) with α = 2.25 ± 0.09 \
               (3.4σ above 1.93), N_p = 150 at 25 m/s 7.0 ± 2.0 % (5.2σ below) with α = 3.61 ± 0.51 (3.3σ above; 26 ejecta above 10 U), and \
               N_p = 50 at 25 m/s, with too few ejecta above 10 U for a slope (17), 8.4 ± 2.7 % (3.4σ below): fewer fast ejecta than Eq. 13 with \
               our own U, in every cell, and more clearly so with every impact pooled (at 88 jobs, two impacts: 11.5 ± 1.5 %, α = 2.37 ± 0.16). \
               With one impact the exemplary cell's tail (37 ejecta) still met 2",
        evidence: &["results/bench/spectrum_tail.py", "results/bench/spectrum-tail-2026-12-25-113jobs.log"],
        applies: always,
    },
    Cause {
        rows: &["33a", "34a", "34b", "34c", "39", "40b"],
        text: "the fitted U. The paper does not say how it fitted Eq. 13. In every spectrum cell and at the monomer its U is 1.7–2.4 times our \
               maximum-likelihood U (physics.md §9's fit): 1.69 (N_p = 50, 25 m/s), 2.36 (50, 150 m/s), 2.09 (150, 25 m/s), each with its 5 impacts \
               pooled, and 2.20 (monomer, 30 m/s, 1 run); with one impact per cell the factor was 2.16–2.34. No other fit method on the same \
               energies gives the paper's U in every cell: least squares on log-binned densities gives 0.30–0.98× our U, on log-binned counts \
               (E·f(E) taken for f(E)) 4.8–8.2×, twice the highest log bin 2.6–14×, each varying from cell to cell. A different energy \
               definition would scale U alike in every cell: with the ejecta's rotational energy ½Iω² added, U rises ×1.22 at the exemplary case (rotation carries 25 % of the \
               ejecta's energy there); m|v|² without the ½ would double it — but the ejecta energy fraction (row 36), a sum of the same energies, agrees with \
               the paper's 0.3 % as we define E. A low U means many slow ejecta, and the slow ejecta are the ones a higher ejection cut misses (row 39): \
               at the exemplary case the 26 grains that a 10 µm cut would not count have a median energy of 8.0e-16 J against 9.5e-15 J for the rest; \
               Eq. 13 puts 13 % of the ejecta of N_p = 50 at 25 m/s below 8.0e-16 J with the paper's U, 24 % with ours, and a 10 µm cut lost 35 % of them \
               in that cell's first impact. \
               The slow ejecta are not the target's loosely bound surface grains (23 % of the grains in its top 2 µm hang by one contact): by the ejecta's \
               contacts before the impact (1, 2, ≥ 3) U is 1.87, 2.13, 2.01e-15 J at N_p = 50, 100 m/s and 1.26, 1.21, 1.18e-15 J at N_p = 200, 150 m/s. \
               Nor does an open model choice produce the factor: on a 30 µm stand-in (N_p = 20, 150 m/s, two impact points) the choices of physics.md §6 \
               and §11 change U by ×0.77–1.27 (Eq. 3 as printed ×1.27, with the yield ×1.87), and even half of Eq. 1's damping only by ×1.32 (yield ×1.87)",
        evidence: &[
            "results/bench/spectrum-fit-method-2026-12-25-113jobs.log",
            "results/bench/spectrum-fit-method-2026-12-24.log",
            "results/bench/ejecta-coordination-2026-12-24.log",
            "results/bench/spectrum-sensitivity-2026-12-24.log",
        ],
        applies: always,
    },
];

/// Each cause or lead of `list` that applies to a study whose finished runs had the engine
/// arguments `runs`, with those of its rows that disagree (a cause or lead without one is left out).
fn shown(list: &'static [Cause], rows: &[Comparison], runs: &[Vec<String>]) -> Vec<(&'static Cause, Vec<&'static str>)> {
    let disagrees = |id: &str| rows.iter().any(|c| c.id == id && c.verdict == Verdict::Disagrees);
    list.iter()
        .filter(|c| (c.applies)(runs))
        .map(|c| (c, c.rows.iter().copied().filter(|id| disagrees(id)).collect::<Vec<&str>>()))
        .filter(|(_, ids)| !ids.is_empty())
        .collect()
}

/// The disagreeing rows, sorted by what is known of them, each list in table order.
#[derive(Debug, Default, PartialEq)]
pub struct Tally {
    /// Rows with a measured cause.
    pub explained: Vec<String>,
    /// Rows without a cause but with a measured lead.
    pub led: Vec<String>,
    /// Rows with neither.
    pub open: Vec<String>,
}

/// The disagreeing rows of `rows` by cause, lead or neither, for a study whose finished runs had
/// the engine arguments `runs`.
pub fn tally(rows: &[Comparison], runs: &[Vec<String>]) -> Tally {
    let explained: Vec<&str> = shown(CAUSES, rows, runs).into_iter().flat_map(|(_, ids)| ids).collect();
    let led: Vec<&str> = shown(LEADS, rows, runs).into_iter().flat_map(|(_, ids)| ids).collect();
    let mut t = Tally::default();
    for c in rows.iter().filter(|c| c.verdict == Verdict::Disagrees) {
        let id = c.id.clone();
        if explained.contains(&c.id.as_str()) {
            t.explained.push(id);
        } else if led.contains(&c.id.as_str()) {
            t.led.push(id);
        } else {
            t.open.push(id);
        }
    }
    t
}

/// The summary's sentence on the disagreeing rows ("" when none disagrees).
pub fn summary(rows: &[Comparison], runs: &[Vec<String>]) -> String {
    let t = tally(rows, runs);
    let n = t.explained.len() + t.led.len() + t.open.len();
    if n == 0 {
        return String::new();
    }
    let part = |ids: &[String], what: &str| match ids.len() {
        0 => format!("none {what}"),
        1 => format!("1 {what} (row {})", ids[0]),
        k => format!("{k} {what} (rows {})", ids.join(", ")),
    };
    format!(
        "Of the {n} that disagree, {}, {} and {}; see \"Why ours differs\".",
        part(&t.explained, "with a measured cause"),
        part(&t.led, "with a measured lead but no cause yet"),
        part(&t.open, "with neither")
    )
}

/// The section "Why ours differs" for the rows of the table, of a study whose finished runs had
/// the engine arguments `runs`.
pub fn section(rows: &[Comparison], runs: &[Vec<String>]) -> String {
    let mut o = String::from("## Why ours differs (measured causes)\n\n");
    for (cause, ids) in shown(CAUSES, rows, runs) {
        o.push_str(&bullet(cause, &ids));
    }
    let leads: String = shown(LEADS, rows, runs).into_iter().map(|(lead, ids)| bullet(lead, &ids)).collect();
    let t = tally(rows, runs);
    let open: Vec<&str> = rows
        .iter()
        .filter(|c| c.verdict == Verdict::Disagrees && !t.explained.contains(&c.id))
        .map(|c| c.id.as_str())
        .collect();
    if t.explained.is_empty() && open.is_empty() {
        o.push_str("No row disagrees.\n");
    } else if open.is_empty() {
        o.push_str("\nEvery disagreeing row has a measured cause above.\n");
    } else {
        let gap = if t.explained.is_empty() { "" } else { "\n" };
        let what = if open.len() == 1 { "row" } else { "rows" };
        let _ = writeln!(
            o,
            "{gap}No cause measured yet for {what} {} (rows whose fits or counts rest on part of the grid may still move as it fills; see the coverage below).",
            open.join(", ")
        );
    }
    if !leads.is_empty() {
        o.push_str("\nMeasured, but not (yet) a cause:\n\n");
        o.push_str(&leads);
    }
    o.push('\n');
    o
}

/// One cause's or lead's line for the rows `ids`, with its committed logs.
fn bullet(cause: &Cause, ids: &[&str]) -> String {
    let what = if ids.len() == 1 { "Row" } else { "Rows" };
    let evidence = if cause.evidence.is_empty() {
        String::new()
    } else {
        format!(" Measured in {}.", cause.evidence.iter().map(|e| format!("`{e}`")).collect::<Vec<_>>().join(", "))
    };
    format!("- **{what} {}**: {}.{evidence}\n", ids.join(", "), cause.text)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn comparison(id: &str, verdict: Verdict) -> Comparison {
        Comparison::stub(id, verdict, "")
    }

    #[test]
    fn every_cited_log_is_committed() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        for cause in CAUSES.iter().chain(LEADS) {
            for e in cause.evidence {
                assert!(root.join(e).is_file(), "{e} is cited but not in the repository");
            }
        }
    }

    #[test]
    fn a_cause_is_shown_only_for_disagreeing_rows_and_the_rest_are_listed_as_open() {
        let rows = [
            comparison("5", Verdict::Agrees),
            comparison("6", Verdict::Disagrees),
            comparison("36", Verdict::Disagrees),
            comparison("35a", Verdict::NotMeasured),
            comparison("12", Verdict::Disagrees),
        ];
        let printed = [vec!["--fast".to_string()]];
        let s = section(&rows, &printed);
        assert!(s.contains("- **Rows 6, 36**: the yield"), "{s}");
        assert!(!s.contains("Ω here is") && !s.contains("depth of origin is measured"), "{s}");
        assert!(s.contains("No cause measured yet for row 12 ("), "{s}");
        let none = section(&[comparison("6", Verdict::Agrees)], &printed);
        assert!(none.contains("No row disagrees."), "{none}");
        // A study run with f_slide = G a²/(2π) throughout: its yield disagreement is not explained by that reading.
        let read = [vec!["--contact-options".to_string(), "{\"sliding_yield_factor\": 0.10132118364233778}".to_string()]];
        let s = section(&rows, &read);
        assert!(!s.contains("the yield and the ejecta") && s.contains("No cause measured yet for rows 6, 36, 12 ("), "{s}");
    }

    #[test]
    fn a_lead_is_shown_for_its_disagreeing_rows_and_leaves_them_open() {
        let rows = [comparison("34a", Verdict::Disagrees), comparison("34b", Verdict::Agrees), comparison("34c", Verdict::Disagrees)];
        let s = section(&rows, &[]);
        assert!(s.contains("No cause measured yet for rows 34a, 34c ("), "{s}");
        let lead = s.split("Measured, but not (yet) a cause:").nth(1).expect("a leads paragraph");
        assert!(lead.contains("- **Rows 34a, 34c**: the fitted U.") && lead.contains("spectrum-fit-method-2026-12-24.log"), "{s}");
        let none = section(&[comparison("34a", Verdict::Agrees)], &[]);
        assert!(!none.contains("Measured, but not"), "{none}");
    }

    /// The summary sorts the disagreeing rows into those with a cause, those with only a lead and
    /// those with neither, in table order; agreeing rows and rows not measured are not counted.
    #[test]
    fn the_summary_tallies_causes_leads_and_open_rows() {
        let rows = [
            comparison("5", Verdict::Disagrees),
            comparison("26", Verdict::Agrees),
            comparison("34a", Verdict::Disagrees),
            comparison("35a", Verdict::NotMeasured),
            comparison("35b", Verdict::Disagrees),
            comparison("21", Verdict::Disagrees),
        ];
        let t = tally(&rows, &[]);
        assert_eq!((t.explained, t.led, t.open), (vec!["5".to_string(), "35b".into()], vec!["34a".to_string()], vec!["21".to_string()]));
        assert_eq!(
            summary(&rows, &[]),
            "Of the 4 that disagree, 2 with a measured cause (rows 5, 35b), 1 with a measured lead but no cause yet (row 34a) and 1 with neither (row 21); see \"Why ours differs\"."
        );
        assert_eq!(summary(&[comparison("5", Verdict::Agrees)], &[]), "");
    }
}
