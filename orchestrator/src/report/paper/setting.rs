//! Rows 1–5 of physics.md §10: the study's setting — time step and duration, parameter range,
//! grain mass, the target's coordination and volume per grain.

use super::{Comparison, Data, Verdict, plural, row, same_v};
use crate::report::stats::{Estimate, short, sig};
use serde_json::Value;
use std::collections::BTreeMap;

/// Rows 1–5, in order.
pub(super) fn rows(d: &Data, out: &mut Vec<Comparison>) {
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
}
