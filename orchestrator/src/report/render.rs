//! REPORT.md and the CSV exports, as text. Everything here is a pure function of the
//! [`Input`](super::Input): no clock, no environment, so the same database gives the same bytes.

use super::paper::{
    Comparison, Data, Done, EXEMPLARY, RULES, TABLE1, Verdict, cell_name, mean_clusters, plural, table1_verdict,
};
use super::stats::{Estimate, pm, short, sig, utc};
use super::two_grain::{
    COR_DT_ALLOWANCE, COR_SPEEDS_M_S, COR_TOLERANCE, EXPERIMENT_V_STICK_M_S, PRESETS, STICK_TOLERANCE_M_S,
    STICK_TOLERANCE_REL, predictions,
};
use super::{Input, TwoGrain, arg_value};
use crate::fit::paper_exponent;
use crate::identity::{GRAIN_RADIUS_M, parse_target_json};
use crate::store::FitRow;
use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// Escapes a table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// Shortest round-trip text of a number, empty for none.
fn csv_num(x: Option<f64>) -> String {
    x.map(|x| {
        let a = x.abs();
        if a == 0.0 || (1e-3..1e7).contains(&a) { format!("{x}") } else { format!("{x:e}") }
    })
    .unwrap_or_default()
}

/// The comparison table as CSV.
pub fn comparison_csv(rows: &[Comparison]) -> String {
    let mut out = String::from("id,quantity,conditions,paper,ours,value,ci95_lo,ci95_hi,verdict,rule\n");
    for c in rows {
        let f = [
            csv_field(&c.id),
            csv_field(&c.quantity),
            csv_field(&c.conditions),
            csv_field(&c.paper),
            csv_field(&c.ours),
            csv_num(c.value),
            csv_num(c.lo),
            csv_num(c.hi),
            c.verdict.word().into(),
            c.rule.into(),
        ];
        out += &(f.join(",") + "\n");
    }
    out
}

/// The fits as CSV (every fit of `sweep fit`, with the paper's exponent where it states one).
pub fn fits_csv(input: &Input) -> String {
    let mut out = String::from(
        "quantity,against,regime,form,exponent,ci95_lo,ci95_hi,prefactor,points,cells,excluded,r2,paper_exponent\n",
    );
    for f in input.fits {
        let row = [
            csv_field(&f.quantity),
            csv_field(&f.against),
            csv_field(&f.regime),
            csv_field(&f.form),
            csv_num(Some(f.exponent)),
            csv_num(f.ci_lo),
            csv_num(f.ci_hi),
            csv_num(Some(f.prefactor)),
            f.points.to_string(),
            f.cells.to_string(),
            f.excluded.to_string(),
            csv_num(f.r2),
            csv_num(paper_exponent(&f.quantity, &f.against, &f.regime)),
        ];
        out += &(row.join(",") + "\n");
    }
    out
}

/// The spectrum fits as CSV.
pub fn spectra_csv(input: &Input) -> String {
    let mut out = String::from("np,v_m_s,u_j,ci95_lo_j,ci95_hi_j,ejecta,impacts\n");
    for s in input.spectra {
        let _ = writeln!(
            out,
            "{},{},{},{},{},{},{}",
            s.np,
            csv_num(Some(s.v_m_s)),
            csv_num(Some(s.u_j)),
            csv_num(s.u_ci95_j[0]),
            csv_num(s.u_ci95_j[1]),
            s.ejecta,
            s.impacts
        );
    }
    out
}

/// The two-grain collisions and sticking velocities as CSV (empty tables if none).
pub fn two_grain_csv(input: &Input) -> String {
    let mut out =
        String::from("kind,adhesion,dt_s,v_m_s,cor,stuck,v_out_m_s,contact_time_s,engine_version,compat_version\n");
    if let TwoGrain::Measured { collisions, sticking, .. } = &input.two_grain {
        for s in sticking {
            let _ = writeln!(
                out,
                "v_stick,{},{},{},,,,,{},{}",
                csv_field(&s.adhesion),
                csv_num(Some(s.dt_s)),
                csv_num(Some(s.v_stick_m_s)),
                csv_field(&s.engine_version),
                s.compat_version
            );
        }
        for c in collisions {
            let _ = writeln!(
                out,
                "collision,{},{},{},{},{},{},{},{},{}",
                csv_field(&c.adhesion),
                csv_num(Some(c.dt_s)),
                csv_num(Some(c.v_m_s)),
                csv_num(Some(c.cor)),
                c.stuck,
                csv_num(Some(c.v_out_m_s)),
                csv_num(c.contact_time_s),
                csv_field(&c.engine_version),
                c.compat_version
            );
        }
    }
    out
}

fn verdict_counts(rows: &[Comparison]) -> String {
    let n = |v: Verdict| rows.iter().filter(|c| c.verdict == v).count();
    let head = format!("{} rows: {} agree, {} disagree", rows.len(), n(Verdict::Agrees), n(Verdict::Disagrees));
    match n(Verdict::NotMeasured) {
        0 => format!("{head}, every row measured"),
        open => format!(
            "{head}, {open} not measured yet ({} of them because their cells are not yet run)",
            rows.iter().filter(|c| c.ours.starts_with("not yet run")).count()
        ),
    }
}

/// REPORT.md.
pub fn report_md(input: &Input, rows: &[Comparison]) -> String {
    let data = Data::new(input.rows, input.fits, input.spectra, input.fit_spec.np_split);
    let mut o = String::new();
    let sweep = &input.sweep;
    let _ = writeln!(o, "# Reproduction report: sweep `{}`\n", sweep.name);
    let _ = writeln!(
        o,
        "*Generated by `sweep report` from the database alone; do not edit by hand. Regenerate with*\n\n    sweep report --db {} --out {}\n",
        input.db_display, input.out_display
    );
    let _ = writeln!(
        o,
        "- Database: `{}`, sweep `{}` (study file `{}`{})",
        input.db_display,
        sweep.name,
        sweep.spec_path,
        input.spec_sha256.as_deref().map_or(String::new(), |h| format!(", SHA-256 {}", &h[..h.len().min(16)]))
    );
    let mut engines: BTreeSet<String> = BTreeSet::new();
    for d in &data.done {
        let compat = d.result.pointer("/run/compat_version").and_then(Value::as_i64).unwrap_or(sweep.compat_version);
        engines.insert(format!("{} (compat {compat})", d.row.engine_version.as_deref().unwrap_or("unknown")));
    }
    let _ = writeln!(
        o,
        "- Engine: {} for the finished runs; the sweep was last registered with {} (compat {})",
        if engines.is_empty() { "none yet".into() } else { engines.into_iter().collect::<Vec<_>>().join(", ") },
        sweep.engine_version,
        sweep.compat_version
    );
    let _ = writeln!(
        o,
        "- Code: `sweep` {}{}",
        input.sweep_version,
        input
            .commit
            .as_deref()
            .map_or(", commit unknown (the database is not in a git work tree)".to_string(), |c| format!(
                ", commit `{c}` of the work tree holding the database"
            ))
    );
    let counts = state_counts(input);
    // The work left, from the finished jobs' cost (`sweep status` prints the same).
    let left = input.work_left.as_ref().filter(|f| f.unfinished > 0).map_or(String::new(), |f| {
        format!(
            "; work left ≈ {} h of one worker ({} unfinished jobs, each costed as the nearest of the {} finished ones: `orchestrator/src/forecast.rs`)",
            sig(f.worker_s_left / 3600.0, 2),
            f.unfinished,
            f.basis
        )
    });
    let _ = writeln!(
        o,
        "- Jobs: {}{}{left}",
        counts,
        input.last_ingested_ms.map_or(String::new(), |t| format!("; newest result ingested {}", utc(t)))
    );
    let _ = writeln!(
        o,
        "- Physics: `shared/spec/physics.md`; paper: Planes, Millán, Urbassek & Bringa 2017, A&A (cited [P §x]).\n"
    );

    // Summary. The engine arguments of every finished run (grid impacts, snapshots and monomer
    // runs) decide which measured causes apply.
    let run_args: Vec<Vec<String>> = [&data.done, &data.snapshots, &data.monomers]
        .into_iter()
        .flatten()
        .filter_map(|d| d.params.as_ref().map(|p| p.extra_args.clone()))
        .collect();
    let known = super::causes::summary(rows, &run_args);
    let _ = writeln!(o, "## Summary\n\n{}.{}\n", verdict_counts(rows), if known.is_empty() { String::new() } else { format!(" {known}") });

    // The rules.
    let _ = writeln!(o, "## How the verdicts are computed\n");
    let _ = writeln!(
        o,
        "Each row of physics.md §10 is compared by the rule in its last column; a row whose (N_p, v) cells have no finished job says *not yet run*, and a row this pipeline cannot measure from the database says *not measured yet* and what it needs. Both have the verdict *not measured yet*.\n"
    );
    for (k, text) in RULES {
        let _ = writeln!(o, "- **{k}** — {text}.");
    }
    o.push('\n');
    resolved_craters(&mut o, input);

    // The table.
    let _ = writeln!(o, "## The paper's results and ours (physics.md §10)\n");
    let _ = writeln!(o, "| # | quantity | conditions | paper | ours | verdict | rule |");
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for c in rows {
        let _ = writeln!(
            o,
            "| {} | {} | {} | {} | {} | {} | {} |",
            c.id,
            cell(&c.quantity),
            cell(&c.conditions),
            cell(&c.paper),
            cell(&c.ours),
            c.verdict.word(),
            c.rule
        );
    }
    o.push('\n');
    o.push_str(&super::causes::section(rows, &run_args));

    exemplary(&mut o, &data, rows);
    exponents(&mut o, input, &data, rows);
    clusters(&mut o, &data);
    spectra(&mut o, input, rows);
    two_grain(&mut o, input);
    model_choices(&mut o, input, &data);
    o.push_str(&super::fast_mode::section(input.rows, &data));
    o.push_str(&super::coverage::section(input.rows));
    figures(&mut o, input);
    o
}

fn state_counts(input: &Input) -> String {
    let mut by: BTreeMap<&str, usize> = BTreeMap::new();
    for r in input.rows {
        *by.entry(r.state.as_str()).or_default() += 1;
    }
    let parts: Vec<String> = ["done", "running", "pending", "failed"]
        .iter()
        .map(|s| format!("{} {s}", by.get(s).copied().unwrap_or(0)))
        .collect();
    let snapshots = input.rows.iter().filter(|r| r.snapshot).count();
    let of_which = if snapshots > 0 { format!(" ({snapshots} of them snapshot runs)") } else { String::new() };
    format!("{} in the sweep{of_which}: {}", input.rows.len(), parts.join(", "))
}

fn find<'a>(rows: &'a [Comparison], id: &str) -> Option<&'a Comparison> {
    rows.iter().find(|c| c.id == id)
}

/// The rule for small craters and the grid runs it leaves out ([`crate::fit::crater_resolved`]).
fn resolved_craters(o: &mut String, input: &Input) {
    let _ = writeln!(
        o,
        "Crater quantities (V, d, r, d/r) enter the fits and rows 14–23 only where the crater is resolved: its top opening was found at the height where r is measured, z_s − 2R, and its floor lies at or below it (d ≥ 2R). A shallower dent is part of the rough surface, not a crater; the paper's laws likewise hold \"except small craters\" [P §3.3]. Such a run's yield still counts (rows 24–29, `yield` fits).\n"
    );
    let flat: Vec<String> = input
        .rows
        .iter()
        .filter(|r| r.state == "done" && r.is_grid_impact() && !r.crater_resolved() && !r.box_limited)
        .map(|r| {
            let (d, rad) = (r.depth_m.unwrap_or(f64::NAN), r.radius_m.unwrap_or(f64::NAN));
            let opening = if rad > 0.0 { format!("r = {} R", sig(rad / GRAIN_RADIUS_M, 3)) } else { "no opening".into() };
            format!("{} (d = {} R, {opening}, Y = {})", cell_name(r.np as u32, r.v_m_s), sig(d / GRAIN_RADIUS_M, 2), r.ejecta_yield.unwrap_or(f64::NAN))
        })
        .collect();
    let limited: Vec<String> = input
        .rows
        .iter()
        .filter(|r| r.state == "done" && r.is_grid_impact() && r.box_limited)
        .map(|r| {
            let at = r.result_json.as_deref().and_then(|t| serde_json::from_str::<Value>(t).ok()).and_then(|v| crate::frame::choice(&v)?.floor_and_slab_m);
            let at = at.map_or(String::new(), |(floor, lo)| format!(": floor at z = {} µm, the slab's lower face at {} µm", sig(floor * 1e6, 3), sig(lo * 1e6, 3)));
            format!("{}{at}", cell_name(r.np as u32, r.v_m_s))
        })
        .collect();
    if flat.is_empty() {
        let _ = writeln!(o, "Every finished grid run left a resolved crater.\n");
    } else {
        let _ = writeln!(o, "Left out of the crater quantities: {}.\n", flat.join("; "));
    }
    if !limited.is_empty() {
        let _ = writeln!(
            o,
            "Box-limited craters, whose floor (in the fixed frame) reaches the volume slab's lower face z_bottom + 10 µm (physics.md §9): there the crater reaches the grains that define the bed's drift and leaves the slab, so V is truncated and no frame measures it; left out of the crater quantities too, their yield (fixed frame) counts (`orchestrator/src/frame.rs`): {}.\n",
            limited.join("; ")
        );
    }
}

/// The exemplary case: each impact, the mean, and the paper.
fn exemplary(o: &mut String, data: &Data, rows: &[Comparison]) {
    let (np, v) = EXEMPLARY;
    let _ = writeln!(o, "## The exemplary case ({}) [P §3.1]\n", cell_name(np, v));
    let runs = data.cell(np, v);
    if runs.is_empty() {
        let _ = writeln!(o, "{}.\n", data.not_run(&[EXEMPLARY]));
    } else {
        let _ = writeln!(
            o,
            "| impact | shift (µm) | seed | yield Y | d/r | energy fraction | mean depth of origin | V (µm³) | d (µm) | r (µm) |"
        );
        let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|");
        let f = |x: Option<f64>, scale: f64, suffix: &str| {
            x.map_or("–".to_string(), |x| format!("{}{suffix}", sig(x * scale, 3)))
        };
        for d in &runs {
            let r = d.row;
            let _ = writeln!(
                o,
                "| {} | ({}, {}) | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.impact_index,
                sig(r.shift_x_m * 1e6, 3),
                sig(r.shift_y_m * 1e6, 3),
                r.seed,
                f(r.ejecta_yield, 1.0, ""),
                f(r.aspect_ratio, 1.0, ""),
                f(r.energy_fraction, 100.0, " %"),
                f(r.mean_origin_depth_m, 1e6, " µm"),
                f(r.volume_m3, 1e18, ""),
                f(r.depth_m, 1e6, ""),
                f(r.radius_m, 1e6, "")
            );
        }
        let m = |get: &dyn Fn(&Done) -> Option<f64>, scale: f64, suffix: &str| -> String {
            Estimate::of(&runs.iter().filter_map(|d| get(d)).collect::<Vec<_>>())
                .map_or("–".into(), |e| format!("{}{suffix}", pm(e.mean * scale, e.se.map(|s| s * scale))))
        };
        let _ = writeln!(
            o,
            "| **mean ± SE** | | | {} | {} | {} | {} | {} | {} | {} |",
            m(&|d| d.row.ejecta_yield, 1.0, ""),
            m(&|d| d.row.aspect_ratio, 1.0, ""),
            m(&|d| d.row.energy_fraction, 100.0, " %"),
            m(&|d| d.row.mean_origin_depth_m, 1e6, " µm"),
            m(&|d| d.row.volume_m3, 1e18, ""),
            m(&|d| d.row.depth_m, 1e6, ""),
            m(&|d| d.row.radius_m, 1e6, "")
        );
        let _ = writeln!(o, "| **paper** | | | 291 | 1.62 | 0.3 % | 1.53 ± 0.05 µm | | ≈ 20 at 2 µs | |\n");
    }
    let v: Vec<String> = ["6", "17", "36", "35b"]
        .iter()
        .filter_map(|id| find(rows, id))
        .map(|c| format!("{} (#{}): {}", c.quantity, c.id, c.verdict.word()))
        .collect();
    let _ = writeln!(o, "Verdicts: {}.\n", v.join("; "));
}

/// The main exponents (over every speed and over the impacts at or above the study's speed
/// floor), the local exponents between adjacent speeds, and the per-series α(N_p).
fn exponents(o: &mut String, input: &Input, data: &Data, rows: &[Comparison]) {
    let floor = input.fit_spec.speed_floor_m_s;
    let _ = writeln!(o, "## Power laws (Eqs. 7, 8, 10, 11)\n");
    let _ = writeln!(
        o,
        "Each law fitted over every speed (the verdict of the comparison table) and again over the impacts at v ≥ {floor} m/s \
         (`fit.speed_floor_m_s`; the paper's boundary between growth and erosion [P §4.1, Fig. 9b, §5]): the laws bend at low v \
         (the local exponents below), and the paper, which draws its exponents as lines \"to guide the eye\" [P Figs. 5, 6], \
         does not say over which speeds it read them. Figure `fig_exponents` shows the table.\n"
    );
    let _ = writeln!(o, "| Eq. | exponent | ours, every speed [95 % interval] | paper | verdict | ours, v ≥ {floor} m/s [95 % interval] | verdict |");
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for id in ["14a", "14b", "15a", "15b", "15c", "16a", "16b", "16c", "25a", "25b"] {
        if let Some(c) = find(rows, id) {
            let fast = data.over_fast_impacts(c, floor);
            let _ = writeln!(
                o,
                "| {} | {} | {} | {} | {} | {} | {} |",
                cell(&c.quantity),
                cell(&c.conditions),
                cell(&c.ours),
                cell(&c.paper),
                c.verdict.word(),
                fast.as_ref().map_or("–".into(), |f| cell(&f.ours)),
                fast.as_ref().map_or("", |f| f.verdict.word())
            );
        }
    }
    o.push('\n');
    local_exponents(o, data);
    let series: Vec<_> = input
        .fits
        .iter()
        .filter(|f| {
            (f.quantity == "volume" || f.quantity == "depth") && f.against == "v" && f.regime.starts_with("np=")
        })
        .collect();
    if !series.is_empty() {
        let _ =
            writeln!(o, "Per projectile size (the paper's α grows from 1 to 4/3 with N_p, and α′ from 1/3 to 4/9):\n");
        let _ = writeln!(o, "| N_p | α of V ∝ v^α [95 %] | α′ of d ∝ v^α′ [95 %] |");
        let _ = writeln!(o, "|---|---|---|");
        let mut nps: Vec<i64> = series.iter().filter_map(|f| f.regime.trim_start_matches("np=").parse().ok()).collect();
        nps.sort_unstable();
        nps.dedup();
        for np in nps {
            let show = |q: &str| data.fit(q, "v", &format!("np={np}")).map_or("–".into(), exponent_cell);
            let _ = writeln!(o, "| {np} | {} | {} |", show("volume"), show("depth"));
        }
        o.push('\n');
    }
    size_exponents(o, input, data);
    let _ = writeln!(
        o,
        "Every fit (single laws against E_tot, v and N_p in each regime and series, joint forms) is in [`fits.csv`](fits.csv).\n"
    );
}

/// The exponents of N_p (β, β′, ζ of Eqs. 8, 10, 11) of the joint fits over all projectile sizes
/// and over each side of the size split, over every speed and over v ≥ the floor: the paper gives
/// one value for all sizes (β "does not change with velocity" [P §3.2]), so a regime whose
/// exponent differs from the other's shows where the joint fit over all sizes mixes two laws.
fn size_exponents(o: &mut String, input: &Input, data: &Data) {
    let (floor, np_split) = (input.fit_spec.speed_floor_m_s, data.np_split);
    let regimes = ["joint".to_string(), format!("joint np<{np_split}"), format!("joint np>={np_split}")];
    let fit = |q: &str, regime: &str| data.fit(q, "np", regime).map(exponent_cell);
    if !regimes.iter().any(|r| fit("volume", r).is_some() || fit("yield", r).is_some()) {
        return;
    }
    let _ = writeln!(
        o,
        "The size exponents over all projectile sizes and on each side of N_p = {np_split} (joint fits; the paper gives one value for all sizes):\n"
    );
    let _ = writeln!(
        o,
        "| exponent | paper | all N_p | N_p < {np_split} | N_p ≥ {np_split} | all N_p, v ≥ {floor} m/s | N_p < {np_split}, v ≥ {floor} m/s | N_p ≥ {np_split}, v ≥ {floor} m/s |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|");
    for (q, name, paper) in [
        ("volume", "β of V ∝ v^α N_p^β (Eq. 8)", "2/3 (→ 1 for large, slow projectiles)"),
        ("depth", "β′ of d ∝ v^α′ N_p^β′ (Eq. 10)", "1/3"),
        ("yield", "ζ of Y ∝ v^ε N_p^ζ (Eq. 11)", "1/3"),
    ] {
        let cells: Vec<String> = regimes
            .iter()
            .cloned()
            .chain(regimes.iter().map(|r| crate::fit::speed_floored(r, floor)))
            .map(|r| fit(q, &r).unwrap_or_else(|| "–".into()))
            .collect();
        let _ = writeln!(o, "| {name} | {paper} | {} |", cells.join(" | "));
    }
    o.push('\n');
}

/// A fitted exponent with its 95 % interval where it has one: "0.690 [0.673, 0.708]".
fn exponent_cell(f: &FitRow) -> String {
    match (f.ci_lo, f.ci_hi) {
        (Some(lo), Some(hi)) => format!("{:.3} [{lo:.3}, {hi:.3}]", f.exponent),
        _ => format!("{:.3}", f.exponent),
    }
}

/// The slopes of ln q against ln v between adjacent speeds ([`crate::fit::local_exponents`]),
/// over the same runs as the fits.
fn local_exponents(o: &mut String, data: &Data) {
    use crate::fit::LOCAL_QUANTITIES;
    let windows = crate::fit::local_exponents(&crate::fit::runs_from_rows(data.rows), data.np_split);
    if windows.is_empty() {
        return;
    }
    let regimes = [format!("N_p < {}", data.np_split), format!("N_p ≥ {}", data.np_split)];
    let _ = writeln!(
        o,
        "Local exponents: the slope d ln q / d ln v between adjacent speeds, for each projectile size with a finished impact at both \
         (cell means), then mean ± standard error over the sizes (their number in parentheses); figure `fig_local_exponents`. \
         A power law has the same slope in every window.\n"
    );
    let mut head = String::from("| v (m/s) |");
    let mut rule = String::from("|---|");
    let mut paper = String::from("| paper |");
    for (_, symbol, exponents) in LOCAL_QUANTITIES {
        for (regime, exponent) in regimes.iter().zip(exponents) {
            let _ = write!(head, " {symbol}, {regime} |");
            let _ = write!(paper, " {exponent} |");
            rule.push_str("---|");
        }
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for w in &windows {
        let mut line = format!("| {}–{} |", w.lo_m_s, w.hi_m_s);
        for per_q in &w.slopes {
            for sizes in per_q {
                let text = Estimate::of(sizes).map_or("–".to_string(), |e| match e.se {
                    Some(se) => format!("{:.2} ± {se:.2} ({})", e.mean, e.n),
                    None => format!("{:.2} (1)", e.mean),
                });
                let _ = write!(line, " {text} |");
            }
        }
        let _ = writeln!(o, "{line}");
    }
    let _ = writeln!(o, "{paper}\n");
}

/// Table 1 side by side.
fn clusters(o: &mut String, data: &Data) {
    let _ = writeln!(o, "## Ejecta clusters (Table 1)\n");
    let _ = writeln!(
        o,
        "Clusters of n grains per impact (contact graph d ≤ 2R among the ejecta); ours are means over the cell's impacts.\n"
    );
    let _ = writeln!(
        o,
        "| projectile | source | n = 1 | n = 2 | n = 3 | n = 4 | n = 5 | n = 6 | n = 7 | n > 7 | verdict |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (cellk, paper) in TABLE1 {
        let name = cell_name(cellk.0, cellk.1);
        let p = |s: u64| paper.iter().find(|x| x.0 == s).map_or("–".to_string(), |x| short(x.1, 3));
        let _ = writeln!(
            o,
            "| {name} | paper | {} | {} | {} | {} | {} | {} | {} | – | |",
            p(1),
            p(2),
            p(3),
            p(4),
            p(5),
            p(6),
            p(7)
        );
        let runs = data.cell(cellk.0, cellk.1);
        if runs.is_empty() {
            let _ =
                writeln!(o, "| {name} | ours | {} | | | | | | | | not measured yet |", cell(&data.not_run(&[cellk])));
        } else {
            let m = mean_clusters(&runs);
            let g = |s: u64| m.get(&s).copied().filter(|x| *x > 0.0).map_or("–".to_string(), |x| short(x, 3));
            let (v, _) = table1_verdict(&runs, paper);
            let _ = writeln!(
                o,
                "| {name} | ours ({} impact{}) | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                runs.len(),
                if runs.len() == 1 { "" } else { "s" },
                g(1),
                g(2),
                g(3),
                g(4),
                g(5),
                g(6),
                g(7),
                g(8),
                v.word()
            );
        }
    }
    o.push('\n');
}

/// The U fits.
fn spectra(o: &mut String, input: &Input, rows: &[Comparison]) {
    let _ = writeln!(o, "## Ejecta energy spectra: fitted U (Eq. 13)\n");
    let _ = writeln!(
        o,
        "Maximum-likelihood fits of p(E) = 2U·E/(E+U)³ to the pooled ejecta energies of each spectrum cell, with 95 % bootstrap intervals (`sweep fit`).\n"
    );
    if input.spectra.is_empty() {
        let _ = writeln!(o, "No spectrum fit yet (no spectrum cell with at least 20 pooled ejecta).\n");
    } else {
        let _ = writeln!(o, "| cell | U (J) | 95 % interval (J) | E_max = U/2 (J) | ejecta | impacts | paper U (J) |");
        let _ = writeln!(o, "|---|---|---|---|---|---|---|");
        let paper = [((50, 25.0), "1.4e-15"), ((150, 25.0), "2.0e-15"), ((50, 150.0), "8.0e-15")];
        for s in input.spectra {
            let p = paper.iter().find(|((np, v), _)| i64::from(*np) == s.np && *v == s.v_m_s).map_or("–", |x| x.1);
            let ci = match (s.u_ci95_j[0], s.u_ci95_j[1]) {
                (Some(lo), Some(hi)) => format!("[{}, {}]", sig(lo, 3), sig(hi, 3)),
                _ => "–".into(),
            };
            let _ = writeln!(
                o,
                "| {} | {} | {ci} | {} | {} | {} | {p} |",
                cell_name(s.np as u32, s.v_m_s),
                sig(s.u_j, 3),
                sig(s.u_j / 2.0, 3),
                s.ejecta,
                s.impacts
            );
        }
        o.push('\n');
    }
    let v: Vec<String> = ["34a", "34b", "34c", "33a"]
        .iter()
        .filter_map(|id| find(rows, id))
        .map(|c| format!("#{}: {}", c.id, c.verdict.word()))
        .collect();
    let _ = writeln!(
        o,
        "Verdicts: {}. The paper's U = 1.4e-15 J gives E_max = 0.7e-15 J, itself below its quoted (1–10)e-15 J range.\n",
        v.join("; ")
    );
}

/// Two-grain collisions.
fn two_grain(o: &mut String, input: &Input) {
    let _ = writeln!(o, "## Two-grain collisions (physics.md §6, §7)\n");
    let TwoGrain::Measured { engine_version, compat_version, dt_s, collisions, sticking, note } = &input.two_grain
    else {
        if let TwoGrain::Missing(why) = &input.two_grain {
            let _ = writeln!(o, "Not measured yet: {why}.\n");
        }
        return;
    };
    let _ = writeln!(
        o,
        "Head-on collisions of two free grains, `impact collide --v V --adhesion P --dt {} --json`, engine {engine_version} (compat {compat_version}), Δt = {} ps (the study's); stored in the database (tables `two_grain_collisions`, `two_grain_sticking`){}.\n",
        short(*dt_s, 3),
        short(dt_s * 1e12, 3),
        if note.is_empty() { String::new() } else { format!("; {note}") }
    );
    let _ = writeln!(
        o,
        "The sticking velocity is bisected between a speed that sticks and one that bounces until the bracket is at most {} m/s wide (v_stick = its midpoint ± {} m/s). Verdicts: against the experiment (Poppe et al. 2000, ≈ {EXPERIMENT_V_STICK_M_S} m/s, quoted in physics.md §7 from memory) the rule is agreement within 25 %; against the model prediction of physics.md §7 (Δt = 1–2 ps) within ±{} % for v_stick and ±{} in COR (the §7 tolerance {COR_TOLERANCE} plus {COR_DT_ALLOWANCE} for the first-order Δt error at 50 ps).\n",
        STICK_TOLERANCE_M_S,
        STICK_TOLERANCE_M_S / 2.0,
        STICK_TOLERANCE_REL * 100.0,
        COR_TOLERANCE + COR_DT_ALLOWANCE
    );
    let _ = writeln!(
        o,
        "| adhesion preset | f_adh (N) | v_stick (m/s) | physics.md §7 prediction | verdict | experiment | verdict |"
    );
    let _ = writeln!(o, "|---|---|---|---|---|---|---|");
    for p in PRESETS {
        let f_adh = super::adhesion_force_n(p).map_or("–".into(), |f| sig(f, 4));
        let s = sticking.iter().find(|s| s.adhesion == p);
        let pred = predictions(p).map(|x| x.1);
        match s {
            None => {
                let _ = writeln!(
                    o,
                    "| `{p}` | {f_adh} | not measured yet | {} | not measured yet | {EXPERIMENT_V_STICK_M_S} | not measured yet |",
                    pred.map_or("–".into(), |x| x.to_string())
                );
            }
            Some(s) => {
                let vs = s.v_stick_m_s;
                let model = pred.map(|x| ((vs - x).abs() <= STICK_TOLERANCE_REL * x, x));
                let exp_ok = (vs - EXPERIMENT_V_STICK_M_S).abs() <= 0.25 * EXPERIMENT_V_STICK_M_S;
                let _ = writeln!(
                    o,
                    "| `{p}` | {f_adh} | {:.4} ± {} ({} collisions) | {} | {} | {EXPERIMENT_V_STICK_M_S} | {} ({}× lower) |",
                    vs,
                    STICK_TOLERANCE_M_S / 2.0,
                    s.collisions,
                    model.map_or("–".into(), |m| m.1.to_string()),
                    model.map_or("not measured yet", |m| if m.0 { "agrees" } else { "disagrees" }),
                    if exp_ok { "agrees" } else { "disagrees" },
                    sig(EXPERIMENT_V_STICK_M_S / vs, 2)
                );
            }
        }
    }
    o.push('\n');
    let _ = writeln!(
        o,
        "Coefficients of restitution (outgoing / incoming relative normal speed; 0 when stuck), ours and the physics.md §7 prediction:\n"
    );
    let mut head = String::from("| preset |");
    let mut rule = String::from("|---|");
    for v in COR_SPEEDS_M_S {
        let _ = write!(head, " {v} m/s |");
        rule.push_str("---|");
    }
    let _ = writeln!(o, "{head}\n{rule}");
    for p in PRESETS {
        let pred = predictions(p).map(|x| x.0);
        let mut line = format!("| `{p}` |");
        for (i, v) in COR_SPEEDS_M_S.iter().enumerate() {
            let c = collisions.iter().find(|c| c.adhesion == p && c.v_m_s == *v);
            let txt = match (c, pred) {
                (None, _) => "–".to_string(),
                (Some(c), Some(pr)) => {
                    let ours = if c.stuck { "stuck".to_string() } else { format!("{:.3}", c.cor) };
                    let ok = !c.stuck && (c.cor - pr[i]).abs() <= COR_TOLERANCE + COR_DT_ALLOWANCE;
                    format!("{ours} ({:.3}: {})", pr[i], if ok { "agrees" } else { "disagrees" })
                }
                (Some(c), None) => format!("{:.3}", c.cor),
            };
            let _ = write!(line, " {txt} |");
        }
        let _ = writeln!(o, "{line}");
    }
    let _ = writeln!(
        o,
        "\nWith A = 0.5 ns this model sticks well below the experimental ≈ 1.2 m/s (physics.md §7 conclusion); the paper's parameters are kept anyway, since the goal is to reproduce Planes et al. 2017. Eq. 2 (`eq2`, the default) gives the higher sticking velocity. The physical break energy is the well depth E_well = (3/5) f_adh δ_eq ({} J for `eq2`, {} J for `dmt-reduced`); the paper's E_break = 2.66e-17 J is quoted as a literature number only (physics.md §6).\n",
        super::well_depth_j("eq2").map_or("–".into(), |e| sig(e, 3)),
        super::well_depth_j("dmt-reduced").map_or("–".into(), |e| sig(e, 3))
    );
}

fn distinct<'a>(it: impl Iterator<Item = String> + 'a) -> String {
    let set: BTreeSet<String> = it.collect();
    if set.is_empty() { "–".into() } else { set.into_iter().collect::<Vec<_>>().join("; ") }
}

/// Model choices (physics.md §6, §11) as recorded in the database.
/// The frame the crater and ejecta were measured in, the bed's drift and what the fixed frame
/// would have given (engine `analysis::Frames`).
fn frame_row(o: &mut String, data: &Data) {
    let frames: Vec<&Value> = data.done.iter().filter_map(|d| d.result.pointer("/analysis/frames")).collect();
    let measured = distinct(data.done.iter().map(|d| {
        d.result
            .pointer("/analysis/frames/measured_in")
            .and_then(Value::as_str)
            .map_or("lab (no bed drift recorded: engine before the bed frame)".to_string(), str::to_string)
    }));
    let drift: Vec<f64> = frames.iter().filter_map(|f| f.pointer("/bed_drift_m/2")?.as_f64()).collect();
    // Relative change of V and change of d from the measured frame to the other one.
    let dv: Vec<f64> = data
        .done
        .iter()
        .filter_map(|d| {
            let v = d.result.pointer("/crater/volume_m3")?.as_f64()?;
            let other = d.result.pointer("/analysis/frames/other/volume_m3")?.as_f64()?;
            (v.abs() > 0.0).then(|| other / v - 1.0)
        })
        .collect();
    let note = match (Estimate::of(&drift), Estimate::of(&dv)) {
        (Some(z), Some(v)) => {
            let lo = drift.iter().copied().fold(f64::INFINITY, f64::min);
            format!(
                "; bed drift Δz by the end time: mean {} µm, largest {} µm; the other frame's V differs by {} % on average",
                sig(z.mean * 1e6, 3),
                sig(lo * 1e6, 3),
                sig(v.mean * 100.0, 3)
            )
        }
        _ => String::new(),
    };
    let _ = writeln!(
        o,
        "| frame of V, d, r (§9) | measured in: {measured}{note} | `analysis.frames` of the results | a slab fixed in space; the study departs: the free bottom lets the bed drift, and A·Δz is no crater (README, physics choices); a box-limited crater is taken in the fixed frame and left out |"
    );
    // Results whose per-grain lists stay the bed's grains though the lab frame counts others.
    let kind = |d: &Done| {
        if d.row.snapshot {
            format!("snapshot run to {} µs", sig(d.simulated_s() * 1e6, 3))
        } else if d.row.monomer_radius_factor().is_some() {
            "monomer".to_string()
        } else {
            format!("impact {}", d.row.impact_index + 1)
        }
    };
    let in_bed: Vec<String> = [&data.done, &data.snapshots, &data.monomers]
        .into_iter()
        .flatten()
        .filter(|d| crate::frame::lists_in_bed(&d.result))
        .map(|d| format!("N_p = {}, v = {} m/s, {}", d.row.np, d.row.v_m_s, kind(d)))
        .collect();
    let lists = match in_bed.len() {
        0 => "every finished run's from the lab frame's grains".to_string(),
        n => format!(
            "from the lab frame's grains, except in {} whose engine recorded only the bed frame's grains though the lab frame counts another Y ({}; `sweep reanalyze` mends a run whose directory is kept)",
            plural(n, "run"),
            in_bed.join("; ")
        ),
    };
    let _ = writeln!(
        o,
        "| frame of Y, its depth of origin, energy fraction, U; of the spectra, clusters, origin maps and cut sensitivity (§9, [P §4.1]) | fixed (lab): `analysis.frames.other` where the engine measured in the bed's frame; the per-grain lists (`frames.other.ejecta`, `frames.other.yield_by_cut`) {lists} | `analysis.frames.other` of the results | the original surface, fixed in space, as the paper (`orchestrator/src/frame.rs`) |"
    );
}

fn model_choices(o: &mut String, input: &Input, data: &Data) {
    let _ = writeln!(o, "## Model choices (physics.md §6, §11), as the database records them\n");
    let _ = writeln!(o, "| choice | used in this study | source in the database | physics.md recommendation |");
    let _ = writeln!(o, "|---|---|---|---|");
    let extra: Vec<Vec<String>> =
        data.done.iter().filter_map(|d| d.params.as_ref().map(|p| p.extra_args.clone())).collect();
    let adhesion = distinct(extra.iter().map(|a| arg_value(a, "--adhesion").unwrap_or_else(|| "eq2".into())));
    let f_adh = distinct(adhesion.split("; ").map(|p| {
        super::adhesion_force_n(p).map_or(format!("{p}: unknown preset"), |f| {
            format!(
                "f_adh = {} N, δ_eq = {} Å, E_well = {} J",
                sig(f, 4),
                sig(super::equilibrium_overlap_m(f) * 1e10, 3),
                sig(super::well_depth_j(p).unwrap_or(0.0), 3)
            )
        })
    }));
    let _ = writeln!(
        o,
        "| adhesion preset (§6, §11 #1) | `{adhesion}` ({f_adh}) | `--adhesion` in the jobs' engine arguments (`jobs.params_json`; none = the engine default `eq2`) | Eq. 2 as printed (`eq2`); report both two-grain tests |"
    );
    let opts = distinct(extra.iter().map(|a| arg_value(a, "--contact-options").unwrap_or_else(|| "{}".into())));
    let lever = distinct(extra.iter().map(|a| {
        arg_value(a, "--contact-options")
            .and_then(|j| serde_json::from_str::<Value>(&j).ok())
            .and_then(|v| v.get("sliding_lever_arm").and_then(Value::as_str).map(str::to_string))
            .unwrap_or_else(|| "half-distance (engine default)".into())
    }));
    let _ = writeln!(
        o,
        "| contact options (§11 #2–#8) | `{}` | `--contact-options` in the jobs' engine arguments | Eq. 1 literally, no clamp, no tangential dashpots |",
        cell(&opts)
    );
    let _ = writeln!(
        o,
        "| lever arm of the sliding torque (§11 #6) | {lever}: d/2 = R − δ/2 | `sliding_lever_arm` of the contact options | R (the engine departs: angular momentum conserved to round-off, README) |"
    );
    let zs = distinct(data.done.iter().filter_map(|d| {
        d.result.pointer("/analysis/surface/surface_definition").and_then(Value::as_str).map(str::to_string)
    }));
    let offsets: Vec<f64> = data
        .done
        .iter()
        .filter_map(|d| {
            Some(
                d.result.pointer("/analysis/surface/surface_z_m")?.as_f64()?
                    - d.result.pointer("/analysis/surface/surface_z_grain_top_m")?.as_f64()?,
            )
        })
        .collect();
    let zs_note = Estimate::of(&offsets).map_or(String::new(), |e| {
        format!("; on average it lies {} µm above the simpler grain-top variant (mean over 2×2 µm² bins of the highest centre)", sig(e.mean * 1e6, 3))
    });
    let _ = writeln!(
        o,
        "| original surface z_s (§9, §11 #11) | {}{zs_note} | `analysis.surface.surface_definition` of the results | mean height of the probe-exterior boundary of the initial target; report it |",
        cell(&zs)
    );
    let method = distinct(
        data.done
            .iter()
            .filter_map(|d| d.result.pointer("/analysis/crater/method").and_then(Value::as_str).map(str::to_string)),
    );
    let probe = distinct(data.done.iter().filter_map(|d| {
        d.result
            .pointer("/analysis/crater/probe_radius_m")
            .and_then(Value::as_f64)
            .map(|p| format!("{} µm", sig(p * 1e6, 3)))
    }));
    let _ = writeln!(
        o,
        "| crater volume (§9, §11 #12) | {}; probe radius {probe} | `analysis.crater.method` | alpha shape with a 3 µm probe, as OVITO |",
        cell(&method)
    );
    let rh = distinct(data.done.iter().filter_map(|d| {
        let zs = d.result.pointer("/analysis/surface/surface_z_m")?.as_f64()?;
        let h = d.result.pointer("/analysis/crater/radius_height_m")?.as_f64()?;
        Some(format!("z_s − {} R", sig((zs - h) / GRAIN_RADIUS_M, 3)))
    }));
    let _ =
        writeln!(o, "| height of the r measurement (§11 #13) | {rh} | `analysis.crater.radius_height_m` | z_s − 2R |");
    let cut = distinct(data.done.iter().filter_map(|d| {
        let zs = d.result.pointer("/analysis/surface/surface_z_m")?.as_f64()?;
        let cut = d.result.pointer("/analysis/ejecta/cut_z_m")?.as_f64()?;
        Some(format!("z_s + {} µm", sig((cut - zs) * 1e6, 3)))
    }));
    let _ = writeln!(o, "| ejection height (§9) | {cut} | `analysis.ejecta.cut_z_m` | z_s + 3.5 µm [P §4.1] |");
    frame_row(o, data);
    let modes = distinct(extra.iter().map(|a| {
        if super::fast_mode::is_fast(a) {
            "fast mode: early termination, free clusters carried ballistically and the bed with its drift to the end time (issue 7)".to_string()
        } else {
            "reference: every step to the end time".to_string()
        }
    }));
    let stops: Vec<f64> = data
        .done
        .iter()
        .filter_map(|d| {
            let run = d.result.get("run")?;
            Some(run.get("simulated_s")?.as_f64()? * 1e6)
        })
        .collect();
    let stop_note = Estimate::of(&stops).map_or(String::new(), |e| {
        let max = stops.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let min = stops.iter().copied().fold(f64::INFINITY, f64::min);
        format!("; simulated time {}–{} µs (mean {})", sig(min, 3), sig(max, 3), sig(e.mean, 3))
    });
    let checks = super::fast_mode::summary(data);
    let _ = writeln!(
        o,
        "| run mode | {modes}{stop_note}{checks} | `--fast` in the jobs' engine arguments; `run.simulated_s`, `run.early_stop` of the results; a snapshot run of a fast impact to its end time without fast mode is its reference | the paper's 20 µs; fast mode's error is measured in results/bench/fast-vs-reference-*.log |"
    );
    let _ = writeln!(
        o,
        "| ejecta energy (§11 #14) | ½m\\|v\\|² per grain, translational | `ejecta.energies_j` of the results | per grain, translational |"
    );
    let mut target_lines = Vec::new();
    for t in &input.targets {
        let params = parse_target_json(&t.params_json).ok().map(|p| p.1);
        let info: Option<Value> = t.info_json.as_deref().and_then(|j| serde_json::from_str(j).ok());
        let mut s = params.map_or(String::new(), |p| {
            format!(
                "{} × {} × {} µm³, φ = {}, seed {}{}",
                short(p.side_m * 1e6, 3),
                short(p.side_m * 1e6, 3),
                short(p.height_m * 1e6, 3),
                p.filling,
                p.seed,
                if p.extra_args.is_empty() { String::new() } else { format!(", `{}`", p.extra_args.join(" ")) }
            )
        });
        if let Some(i) = info {
            let g = |k: &str| i.get(k).and_then(Value::as_f64);
            let mut parts = Vec::new();
            if let Some(n) = g("grains") {
                parts.push(format!("{n} grains"));
            }
            if let Some(c) = g("mean_coordination") {
                parts.push(format!("⟨C⟩ = {}", sig(c, 4)));
            }
            if let Some(f) = g("interior_filling_factor") {
                parts.push(format!("interior φ = {}", sig(f, 4)));
            }
            if let Some(f) = g("isolated_fraction") {
                parts.push(format!("isolated {} %", sig(f * 100.0, 2)));
            }
            if let Some(spec) = i.get("spec").and_then(Value::as_object) {
                let keys: Vec<String> = spec
                    .iter()
                    .filter(|(k, _)| !["side_m", "height_m", "seed", "filling"].contains(&k.as_str()))
                    .map(|(k, v)| format!("{k} = {v}"))
                    .collect();
                if !keys.is_empty() {
                    parts.push(format!("construction: {}", keys.join(", ")));
                }
            }
            if !parts.is_empty() {
                let _ = write!(s, "; {}", parts.join(", "));
            }
        }
        target_lines.push(format!("`{}`: {s}", &t.hash[..t.hash.len().min(12)]));
    }
    let _ = writeln!(
        o,
        "| target construction (§8, §11 #9) | {} | `targets` table (`impact target --json`) | algorithm T, or the measured algorithm S; ⟨C⟩ = 2.75 |",
        if target_lines.is_empty() { "–".into() } else { cell(&target_lines.join("<br>")) }
    );
    let steps =
        distinct(data.done.iter().map(|d| format!("Δt = {} ps, {} steps", short(d.row.dt_s * 1e12, 3), d.row.steps)));
    let _ = writeln!(o, "| integration (§4) | {steps} | `jobs.dt_s`, `jobs.steps` | 50 ps, 4e5 steps |\n");
}

fn figures(o: &mut String, input: &Input) {
    let _ = writeln!(o, "## Figures\n");
    if input.figures.is_empty() {
        let _ = writeln!(o, "No figures (`--no-plot`); `sweep plot --db {} --out DIR` draws them.\n", input.db_display);
    } else {
        let _ = writeln!(o, "Drawn by the code of `sweep plot` from the same database:\n");
        for f in input.figures.iter().filter(|f| f.ends_with(".svg")) {
            let png = f.replace(".svg", ".png");
            let has_png = input.figures.contains(&png);
            let _ = writeln!(o, "- [{f}]({f}){}", if has_png { format!(" ([png]({png}))") } else { String::new() });
        }
        o.push('\n');
    }
    let _ = writeln!(
        o,
        "## Files\n\n- [`results.csv`](results.csv): one row per finished job with every observable (as `sweep results --format csv`)\n- [`fits.csv`](fits.csv): every fitted exponent with its 95 % interval; [`spectrum_fits.csv`](spectrum_fits.csv): the fitted U\n- [`comparison.csv`](comparison.csv): the table above\n- [`two_grain.csv`](two_grain.csv): the two-grain collisions\n- [`archive/`](archive/index.jsonl): the study, its jobs and every finished job's whole result.json (`index.jsonl`, and a gzipped part per finished job in `jobs/`); `sweep import` rebuilds the database from it, after which `sweep report` regenerates this report and `sweep run` goes on with the jobs that are left"
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The summary's first sentence counts each verdict, and names the rows waiting for their cells
    /// only while some row is not measured.
    #[test]
    fn verdict_counts_say_what_is_left() {
        let measured = [Comparison::stub("1", Verdict::Agrees, "1"), Comparison::stub("2", Verdict::Disagrees, "2")];
        assert_eq!(verdict_counts(&measured), "2 rows: 1 agree, 1 disagree, every row measured");
        let open = [Comparison::stub("1", Verdict::Agrees, "1"), Comparison::stub("2", Verdict::NotMeasured, "not yet run (x)"), Comparison::stub("3", Verdict::NotMeasured, "not measured yet: y")];
        assert_eq!(verdict_counts(&open), "3 rows: 1 agree, 0 disagree, 2 not measured yet (1 of them because their cells are not yet run)");
    }
}
