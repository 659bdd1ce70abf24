//! The report's "Coverage of the grid": which cells have run, as a table of N_p (rows) against v
//! (columns) that one takes in at a glance, and the runs beside the grid (snapshots, monomers).
//! A list of the open cells read well for a nearly finished study; for one that has just begun it
//! was 88 entries long.

use super::paper::cell_name;
use crate::store::JobRow;
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;

/// Jobs and finished jobs of one cell, and whether one of them runs now.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Tally {
    jobs: usize,
    done: usize,
    running: bool,
}

impl Tally {
    fn add(&mut self, r: &JobRow) {
        self.jobs += 1;
        self.done += usize::from(r.state == "done");
        self.running |= r.state == "running";
    }

    /// `done/jobs`, bold when complete, with ▸ while a job of the cell runs.
    fn mark(&self) -> String {
        let s = format!("{}/{}", self.done, self.jobs);
        let s = if self.done == self.jobs { format!("**{s}**") } else { s };
        if self.running { format!("{s} ▸") } else { s }
    }
}

/// The section, from every row of the sweep (grid impacts, snapshots, monomer runs).
pub(super) fn section(rows: &[JobRow]) -> String {
    let mut o = String::from("## Coverage of the grid\n\n");
    let mut cells: BTreeMap<(i64, u64), Tally> = BTreeMap::new();
    let (mut beside, mut beside_done) = (0, 0);
    for r in rows {
        if r.is_grid_impact() {
            cells.entry((r.np, r.v_m_s.to_bits())).or_default().add(r);
        } else {
            beside += 1;
            beside_done += usize::from(r.state == "done");
        }
    }
    let complete = cells.values().filter(|t| t.done == t.jobs).count();
    let (jobs, done) = cells.values().fold((0, 0), |(j, d), t| (j + t.jobs, d + t.done));
    let _ = writeln!(o, "{complete} of {} cells complete ({done} of {jobs} jobs done).", cells.len());
    if beside > 0 {
        let _ = writeln!(o, "Beside the grid: {beside_done} of {beside} snapshot and monomer runs done.");
    }
    let running: Vec<String> = rows
        .iter()
        .filter(|r| r.state == "running")
        .map(|r| {
            let kind = if r.snapshot {
                format!("snapshot to {} steps", r.steps)
            } else if r.monomer_radius_factor().is_some() {
                "monomer".into()
            } else {
                format!("impact {}", r.impact_index)
            };
            format!("{} ({kind})", cell_name(r.np as u32, r.v_m_s))
        })
        .collect();
    if !running.is_empty() {
        let _ = writeln!(o, "Running when the report was made: {}.", running.join("; "));
    }
    if !cells.is_empty() {
        o.push_str(&table(&cells));
    }
    o.push('\n');
    o
}

/// Finished/planned impacts per cell: N_p down, v across; "–" where the grid has no such cell.
fn table(cells: &BTreeMap<(i64, u64), Tally>) -> String {
    let nps: BTreeSet<i64> = cells.keys().map(|k| k.0).collect();
    let mut vs: Vec<f64> = cells.keys().map(|k| f64::from_bits(k.1)).collect();
    vs.sort_by(f64::total_cmp);
    vs.dedup();
    let mut o = String::from("\nImpacts done of planned per cell (bold: complete; ▸: running):\n\n| N_p \\ v (m/s) |");
    for v in &vs {
        let _ = write!(o, " {v} |");
    }
    o.push_str("\n|---|");
    o.push_str(&"---|".repeat(vs.len()));
    o.push('\n');
    for np in nps {
        let _ = write!(o, "| {np} |");
        for v in &vs {
            let mark = cells.get(&(np, v.to_bits())).map_or("–".into(), Tally::mark);
            let _ = write!(o, " {mark} |");
        }
        o.push('\n');
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(np: i64, v_m_s: f64, state: &str, snapshot: bool) -> JobRow {
        let hash = format!("{np}-{v_m_s}-{state}-{snapshot}");
        JobRow { hash, params_json: "{}".into(), np, v_m_s, steps: 400_000, state: state.into(), snapshot, ..JobRow::default() }
    }

    /// The counts, the table's layout and marks, and that snapshot runs stay out of the cells.
    #[test]
    fn the_table_counts_each_cell_and_marks_complete_and_running_ones() {
        let rows = [
            row(50, 150.0, "done", false),
            row(50, 150.0, "running", false),
            row(50, 150.0, "done", true),
            row(1, 25.0, "done", false),
            row(1, 150.0, "pending", false),
        ];
        let s = section(&rows);
        assert!(s.contains("1 of 3 cells complete (2 of 4 jobs done)."), "{s}");
        assert!(s.contains("Beside the grid: 1 of 1 snapshot and monomer runs done."), "{s}");
        assert!(s.contains("Running when the report was made: N_p = 50, v = 150 m/s (impact 0)."), "{s}");
        // v ascending across, N_p ascending down; the grid has no (50, 25) cell.
        assert!(s.contains("| N_p \\ v (m/s) | 25 | 150 |\n|---|---|---|\n| 1 | **1/1** | 0/1 |\n| 50 | – | 1/2 ▸ |\n"), "{s}");
    }

    #[test]
    fn an_empty_sweep_has_no_table() {
        let s = section(&[]);
        assert_eq!(s, "## Coverage of the grid\n\n0 of 0 cells complete (0 of 0 jobs done).\n\n");
    }
}
