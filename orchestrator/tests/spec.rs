//! Study files: the shipped ones parse to the expected grids; bad files give one-line errors that
//! name the offending key and value.

use orchestrator::InputError;
use orchestrator::spec::{Impact, Order, Spec};
use std::path::{Path, PathBuf};

fn sweeps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join("sweeps")
}

#[test]
fn paper_toml_is_the_papers_grid() {
    let spec = Spec::load(&sweeps_dir().join("paper.toml")).expect("paper.toml parses");
    assert_eq!(spec.name, "paper");
    assert_eq!(spec.cells.len(), 8 * 11);
    let vs: Vec<f64> = spec.cells.iter().map(|c| c.v_m_s).collect();
    for v in [5.0, 10.0, 25.0, 50.0, 75.0, 100.0, 150.0, 200.0] {
        assert_eq!(vs.iter().filter(|x| **x == v).count(), 11, "v = {v}");
    }
    for np in [1, 5, 10, 20, 30, 50, 100, 150, 200, 300, 500] {
        assert_eq!(spec.cells.iter().filter(|c| c.np == np).count(), 8, "np = {np}");
    }
    assert_eq!(spec.target.side_m, 70.7e-6);
    assert_eq!(spec.target.height_m, 70.7e-6);
    assert_eq!(spec.target.filling, 0.36);
    assert_eq!(spec.run.steps, 400_000);
    assert_eq!(spec.run.dt_s, 5e-11);
    let cell = |np: u32, v: f64| spec.cells.iter().find(|c| c.np == np && c.v_m_s == v).unwrap().clone();
    // Fig. 10 cells: five impacts, pooled spectra; error-estimate cells: three.
    for (np, v) in [(50, 25.0), (50, 150.0), (150, 25.0)] {
        assert_eq!(cell(np, v).impacts, 5);
        assert!(cell(np, v).spectrum);
    }
    assert_eq!(cell(10, 100.0).impacts, 3);
    assert!(!cell(10, 100.0).spectrum);
    assert_eq!(cell(500, 200.0).impacts, 1);
    // 88 cells, 9 error cells with 3 impacts (2 of which are also spectrum cells → 5), and the
    // spectrum cell (150, 25) with 5: 88 + 7·2 + 2·4 + 4 = 114; and 9 snapshots of the exemplary
    // impact (0.5–10 µs, and 20 and 50 µs for the run-length check; without fast mode), and one
    // each of N_p = 50 and N_p = 10 at 25 m/s.
    let all = spec.impacts();
    // First the three monomer runs of row 40 (one 3R sphere at 10, 20, 30 m/s, reference mode).
    let (mono, all) = all.split_at(3);
    let mut monomer_args = vec!["--monomer-radius".to_string(), "3".to_string()];
    monomer_args.extend(SLIDING_READING.iter().map(|a| a.to_string()));
    assert!(mono.iter().zip([10.0, 20.0, 30.0]).all(|(m, v)| m.np == 1 && m.v_m_s == v && m.extra_args == monomer_args));
    let impacts: Vec<Impact> = all.iter().filter(|i| !i.snapshot).cloned().collect();
    assert_eq!(impacts.len(), 114);
    let snaps: Vec<&Impact> = all.iter().filter(|i| i.snapshot && i.v_m_s == 150.0).collect();
    assert_eq!(
        snaps.iter().map(|i| i.steps).collect::<Vec<_>>(),
        [400_000, 10_000, 20_000, 40_000, 60_000, 100_000, 150_000, 200_000, 1_000_000],
        "the 20 µs reference of the fast run first, the 50 µs run of the run-length check last"
    );
    assert!(snaps.iter().all(|i| (i.np, i.v_m_s, i.index, i.seed) == (50, 150.0, 0, 1) && i.extra_args == SLIDING_READING));
    assert!(snaps.iter().all(|i| !i.spectrum), "a snapshot's ejecta are not pooled into its cell's spectrum");
    // The slow cell and its reference first (they measure fast mode's error in this model), then
    // the exemplary impact and its snapshots, queued right after it.
    assert_eq!((all[2].np, all[2].v_m_s, all[2].index, all[2].snapshot), (50, 150.0, 0, false));
    assert_eq!(all[3..12].iter().collect::<Vec<_>>(), snaps, "queued right after the exemplary impact");
    // And the reference of fast mode at a slow cell: N_p = 50 at 25 m/s, impact 0, to 20 µs
    // without fast mode, queued right after the impact it replays.
    // And of the small, slow impact N_p = 10 at 25 m/s (issue 7's second case), likewise.
    let slow: Vec<usize> = (0..all.len()).filter(|&k| all[k].snapshot && all[k].v_m_s != 150.0).collect();
    assert_eq!(slow.len(), 2);
    for (&k, np) in slow.iter().zip([50, 10]) {
        let (s, before) = (&all[k], &all[k - 1]);
        assert_eq!((s.np, s.v_m_s, s.index, s.seed, s.steps), (np, 25.0, 0, 1, 400_000));
        assert_eq!(s.extra_args, SLIDING_READING);
        assert_eq!((before.np, before.v_m_s, before.index, before.snapshot), (np, 25.0, 0, false));
    }
    assert_eq!(slow[0], 1, "the reference of the slow cell is the second grid job");
    // Impact k of a cell: shift k and seed + k.
    let k4: Vec<_> = impacts.iter().filter(|i| i.np == 50 && i.v_m_s == 150.0).collect();
    assert_eq!(k4.len(), 5);
    assert_eq!(k4[4].shift_m, [0.0, -3e-6]);
    assert_eq!(k4[4].seed, spec.run.seed + 4);
    assert_eq!(spec.fit.np_split, 100);
    assert_eq!(spec.fit.speed_floor_m_s, 25.0, "the paper's growth/erosion boundary [P §4.1, §5]");
    assert_eq!(spec.run.extra_args[0], "--fast");
    // Settled over two checks (2 µs), not the default one: in this model one check interval
    // stops the exemplary impact at 8 µs with V 3.5 % off (results/bench/stop-time-error-2026-12-22.log).
    assert_eq!(spec.run.extra_args[1..3], ["--early-stop-options", "{\"stable_checks\": 2}"]);
    assert_eq!(spec.run.extra_args[3..], SLIDING_READING);
    // One model for the whole study: every job reads Eq. 3 the same way (README, physics choices).
    let reading = |args: &[String]| args.iter().position(|a| a == "--contact-options").map(|k| args[k + 1].clone());
    assert!(spec.impacts().iter().all(|i| reading(&i.extra_args).as_deref() == Some(SLIDING_READING[1])));
    let factor: serde_json::Value = serde_json::from_str(SLIDING_READING[1]).unwrap();
    assert_eq!(factor["sliding_yield_factor"].as_f64(), Some(1.0 / std::f64::consts::PI.powi(2)), "G a²/(2π) ÷ ½Gπa² = 1/π²");
}

/// The paper study's reading of the sliding limit, f_slide = G a²/(2π) (physics.md §11 #4).
const SLIDING_READING: [&str; 2] = ["--contact-options", "{\"sliding_yield_factor\": 0.10132118364233778}"];

#[test]
fn coarse_first_queues_every_cells_first_impact_first_spread_over_the_grid() {
    let paper = Spec::load(&sweeps_dir().join("paper.toml")).expect("paper.toml parses");
    let spec = Spec { order: Order::CoarseFirst, ..paper };
    let grid_only = |i: &Impact| !i.snapshot && i.monomer_radius().is_none();
    let queued: Vec<Impact> = spec.impacts().into_iter().filter(grid_only).collect();
    let grid: Vec<Impact> = Spec { order: Order::Grid, ..spec.clone() }.impacts().into_iter().filter(grid_only).collect();
    // The same impacts, only reordered.
    let key = |i: &Impact| (i.np, i.v_m_s.to_bits(), i.index);
    let mut a: Vec<_> = queued.iter().map(key).collect();
    let mut b: Vec<_> = grid.iter().map(key).collect();
    assert_ne!(a, b);
    a.sort();
    b.sort();
    assert_eq!(a, b);
    // Every first impact (88 cells) before any second one; index order across passes.
    assert!(queued[..88].iter().all(|i| i.index == 0));
    assert!(queued.windows(2).all(|w| w[0].index <= w[1].index));
    // The [[cells]] tables in file order: the slow spectrum cell whose reference checks fast mode,
    // the exemplary case, the other spectrum cell, then
    // the 9 error cells less the 2 already named.
    let cell = |i: &Impact| (i.np, i.v_m_s);
    assert_eq!(queued[..3].iter().map(cell).collect::<Vec<_>>(), [(50, 25.0), (50, 150.0), (150, 25.0)]);
    assert!(queued[3..10].iter().all(|i| [10, 50, 200].contains(&i.np) && [25.0, 100.0, 150.0].contains(&i.v_m_s)));
    // Then the coarse lattice (every 4th index of v and N_p: v 5, 75 × N_p 1, 30, 200).
    let coarse: Vec<_> = queued[10..16].iter().map(cell).collect();
    assert_eq!(coarse, [(1, 5.0), (30, 5.0), (200, 5.0), (1, 75.0), (30, 75.0), (200, 75.0)]);
    // Later passes: the cells with more impacts, in the same file order.
    assert_eq!((queued[88].np, queued[88].v_m_s, queued[88].index), (50, 25.0, 1));
    assert_eq!((queued[89].np, queued[89].v_m_s, queued[89].index), (50, 150.0, 1));
    assert_eq!(grid.len(), 114);
}

#[test]
fn cells_first_queues_every_impact_of_the_tables_before_the_rest_of_the_grid() {
    let spec = Spec::load(&sweeps_dir().join("paper.toml")).expect("paper.toml parses");
    assert_eq!(spec.order, Order::CellsFirst);
    let grid_only = |i: &Impact| !i.snapshot && i.monomer_radius().is_none();
    let queued: Vec<Impact> = spec.impacts().into_iter().filter(grid_only).collect();
    let coarse: Vec<Impact> =
        Spec { order: Order::CoarseFirst, ..spec.clone() }.impacts().into_iter().filter(grid_only).collect();
    let key = |i: &Impact| (i.np, i.v_m_s.to_bits(), i.index);
    let cell = |i: &Impact| (i.np, i.v_m_s);
    // The 10 table cells (3 spectrum cells of 5 impacts, 7 more error cells of 3): 36 impacts.
    let in_table = |i: &Impact| spec.cells[i.cell].table.is_some();
    assert_eq!(queued.iter().filter(|i| in_table(i)).count(), 3 * 5 + 7 * 3);
    assert!(queued[..36].iter().all(in_table), "every table impact comes first");
    // Within the tables, pass by pass: every table cell's first impact, then each one's second, …
    assert!(queued[..36].windows(2).all(|w| w[0].index <= w[1].index));
    assert_eq!(queued[..10].iter().map(key).collect::<Vec<_>>(), coarse[..10].iter().map(key).collect::<Vec<_>>());
    assert_eq!((queued[10].np, queued[10].v_m_s, queued[10].index), (50, 25.0, 1));
    assert_eq!(queued[30..36].iter().map(|i| (cell(i), i.index)).collect::<Vec<_>>(),
        [((50, 25.0), 3), ((50, 150.0), 3), ((150, 25.0), 3), ((50, 25.0), 4), ((50, 150.0), 4), ((150, 25.0), 4)]);
    // The rest of the grid (78 single-impact cells) in coarse-first order, as it was queued there.
    let rest: Vec<_> = coarse.iter().filter(|i| !in_table(i)).map(key).collect();
    assert_eq!(queued[36..].iter().map(key).collect::<Vec<_>>(), rest);
    assert_eq!(queued.len(), 114);
}

#[test]
fn demo_and_smoke_are_small() {
    let demo = Spec::load(&sweeps_dir().join("demo.toml")).expect("demo.toml parses");
    assert_eq!(demo.cells.len(), 16);
    assert_eq!(demo.impacts().len(), 18);
    assert!(demo.target.side_m <= 30e-6);
    assert!(demo.cells.iter().any(|c| c.spectrum));
    let smoke = Spec::load(&sweeps_dir().join("smoke.toml")).expect("smoke.toml parses");
    assert_eq!(smoke.impacts().len(), 9);
    // Three distinct values of each variable: every single and joint law can be fitted.
    assert!(smoke.cells.iter().map(|c| c.v_m_s.to_bits()).collect::<std::collections::BTreeSet<_>>().len() >= 3);
    assert!(smoke.cells.iter().map(|c| c.np).collect::<std::collections::BTreeSet<_>>().len() >= 3);
    // Far cheaper than the demo: (grains ∝ side³) × steps.
    let cost = |s: &Spec| s.impacts().len() as f64 * s.run.steps as f64 * s.target.side_m.powi(3);
    assert!(cost(&smoke) * 4.0 < cost(&demo));
}

const GOOD: &str = r#"
name = "t"
[target]
side_m = 20e-6
filling = 0.36
[run]
dt_s = 5e-11
steps = 1000
[grid]
v_m_s = [10, 20, 40]
np = [1, 2, 4]
shifts_m = [[0.0, 0.0], [1e-6, 0.0]]
"#;

/// `GOOD` in fast mode, parsed alone and with `tables` appended: (text, alone, with the tables).
fn fast_good_and(tables: &str) -> (String, Spec, Spec) {
    let text = GOOD.replace("[run]\n", "[run]\nextra_args = [\"--fast\"]\n");
    let plain = Spec::from_toml(Path::new("t.toml"), &text).unwrap();
    let with = Spec::from_toml(Path::new("t.toml"), &format!("{text}{tables}")).unwrap();
    (text, plain, with)
}

/// The job identity of an impact of `spec` (compat 1).
fn key(spec: &Spec, i: &Impact) -> String {
    orchestrator::identity::JobParams::from_impact(spec, i).hash(1)
}

/// A `[[snapshots]]` table for `GOOD` (20 and 50 steps of cell N_p = 2, v = 20 m/s).
const SNAP: &str = "[[snapshots]]\nnp = 2\nv_m_s = 20\ntimes_s = [1e-9, 2.5e-9]\n";

/// Snapshot runs: queued right after the impact they replay, with its seed and impact point, their
/// own step counts and arguments; the grid's impacts and their identities do not change.
#[test]
fn snapshots_replay_an_impact_to_earlier_times() {
    let (text, plain, with) = fast_good_and(&format!("[[cells]]\nnp = [2]\nv_m_s = [20]\nimpacts = 2\n{SNAP}impact = 1\nextra_args = []\n"));
    let grid: Vec<Impact> = with.impacts().into_iter().filter(|i| !i.snapshot).collect();
    let snaps: Vec<Impact> = with.impacts().into_iter().filter(|i| i.snapshot).collect();
    assert_eq!(grid.len(), 10);
    assert_eq!(snaps.len(), 2);
    // The replayed impact (index 1 of the cell) and its snapshots right after it.
    let all = with.impacts();
    let at = all.iter().position(|i| i.np == 2 && i.v_m_s == 20.0 && i.index == 1 && !i.snapshot).unwrap();
    assert_eq!(all[at + 1..at + 3], snaps[..]);
    for (s, steps) in snaps.iter().zip([20, 50]) {
        assert_eq!((s.np, s.v_m_s, s.index, s.seed, s.shift_m), (2, 20.0, 1, with.run.seed + 1, [1e-6, 0.0]));
        assert_eq!(s.steps, steps);
        assert!(s.extra_args.is_empty(), "the table's extra_args replace run.extra_args");
    }
    // Identities: the grid's impacts keep theirs (the first impacts are the plain file's), the
    // snapshots have their own, distinct ones.
    let plain_keys: Vec<String> = plain.impacts().iter().map(|i| key(&plain, i)).collect();
    let firsts: Vec<String> = grid.iter().filter(|i| i.index == 0).map(|i| key(&with, i)).collect();
    assert_eq!(firsts, plain_keys);
    let mut keys: Vec<String> = all.iter().map(|i| key(&with, i)).collect();
    keys.sort();
    keys.dedup();
    assert_eq!(keys.len(), 12);
    // Without extra_args a snapshot inherits run.extra_args.
    let inherit = Spec::from_toml(Path::new("t.toml"), &format!("{text}{SNAP}")).unwrap();
    assert!(inherit.impacts().iter().filter(|i| i.snapshot).all(|i| i.extra_args == ["--fast"]));
}

/// A `[[monomers]]` table for `GOOD`: one 3R sphere at 10 and 40 m/s, two impacts each.
const MONO: &str = "[[monomers]]\nradius_factor = 3\nv_m_s = [10, 40]\nimpacts = 2\n";

/// Monomer runs (physics.md §10 #40): queued before the grid, one sphere (N_p = 1) with
/// `--monomer-radius 3` in place of `run.extra_args` (reference mode), the seeds and impact points
/// of the grid's impacts k; the grid's impacts and their identities do not change.
#[test]
fn monomers_are_queued_first_in_reference_mode() {
    use orchestrator::spec::monomer_radius_of;
    let (text, plain, with) = fast_good_and(MONO);
    let all = with.impacts();
    assert_eq!(all.len(), plain.impacts().len() + 4);
    let (mono, grid) = all.split_at(4);
    for (m, (v, k)) in mono.iter().zip([(10.0, 0), (10.0, 1), (40.0, 0), (40.0, 1)]) {
        assert_eq!((m.np, m.v_m_s, m.index, m.seed, m.shift_m), (1, v, k, with.run.seed + u64::from(k), with.shifts_m[k as usize]));
        assert_eq!(m.extra_args, ["--monomer-radius", "3"], "reference mode: run.extra_args left out");
        assert_eq!((m.monomer_radius(), monomer_radius_of(&m.extra_args)), (Some(3.0), Some(3.0)));
        assert!(!m.snapshot && !m.spectrum);
    }
    assert!(grid.iter().all(|i| i.monomer_radius().is_none() && monomer_radius_of(&i.extra_args).is_none()));
    let plain_keys: Vec<String> = plain.impacts().iter().map(|i| key(&plain, i)).collect();
    assert_eq!(grid.iter().map(|i| key(&with, i)).collect::<Vec<_>>(), plain_keys);
    // A monomer run at 10 m/s is not the grid's N_p = 1 impact at 10 m/s.
    let single = grid.iter().find(|i| i.np == 1 && i.v_m_s == 10.0 && i.index == 0).unwrap();
    assert_ne!(key(&with, &mono[0]), key(&with, single));
    // The table's own extra_args follow the flag.
    let own = Spec::from_toml(Path::new("t.toml"), &format!("{text}{MONO}extra_args = [\"--dump-every\", \"100\"]\n")).unwrap();
    assert_eq!(own.impacts()[0].extra_args, ["--monomer-radius", "3", "--dump-every", "100"]);
}

#[test]
fn a_minimal_file_gets_the_defaults() {
    let s = Spec::from_toml(Path::new("t.toml"), GOOD).unwrap();
    assert_eq!(s.target.height_m, 20e-6, "height defaults to the side");
    assert_eq!(s.target.seed, 1);
    assert_eq!(s.run.checkpoint_every, 50, "steps / 20");
    assert_eq!(s.run.max_attempts, 3);
    assert_eq!(s.run.threads_per_job, 1);
    assert_eq!(s.fit.bootstrap, 1000);
    assert_eq!(s.impacts().len(), 9);
    let d = Spec::from_toml(Path::new("t.toml"), &GOOD.replace("steps = 1000", "duration_s = 2e-6")).unwrap();
    assert_eq!(d.run.steps, 40_000, "duration / dt");
}

/// `GOOD` with one substitution, and the text the one-line error must contain.
fn bad_cases() -> Vec<(&'static str, String, &'static str)> {
    let sub = |from: &str, to: &str| {
        assert!(GOOD.contains(from), "{from}");
        GOOD.replace(from, to)
    };
    vec![
        ("unknown top-level key", format!("{GOOD}colour = 3\n"), "unknown field `colour`"),
        ("unknown key in [run]", sub("steps = 1000", "steps = 1000\ndt = 1e-10"), "unknown field `dt`"),
        ("unknown section", format!("{GOOD}[plots]\nx = 1\n"), "unknown field `plots`"),
        ("negative speed", sub("[10, 20, 40]", "[10, -5, 40]"), "grid.v_m_s[1] = -5: must be a finite number > 0 (m/s)"),
        ("zero speed", sub("[10, 20, 40]", "[0, 20, 40]"), "grid.v_m_s[0] = 0: must be a finite number > 0"),
        ("NaN speed", sub("[10, 20, 40]", "[10, nan, 40]"), "grid.v_m_s[1] = NaN"),
        ("empty projectile", sub("np = [1, 2, 4]", "np = [0, 2, 4]"), "grid.np[0] = 0: a projectile has at least 1 grain"),
        ("negative projectile", sub("np = [1, 2, 4]", "np = [1, -2, 4]"), "invalid value: integer `-2`"),
        ("negative duration", sub("steps = 1000", "duration_s = -2e-6"), "run.duration_s = -0.000002: must be a finite number > 0 (s)"),
        ("NaN time step", sub("dt_s = 5e-11", "dt_s = nan"), "run.dt_s = NaN: must be a finite number > 0 (s)"),
        ("infinite side", sub("side_m = 20e-6", "side_m = inf"), "target.side_m = inf"),
        ("both lengths", sub("steps = 1000", "steps = 1000\nduration_s = 1e-6"), "either steps or duration_s, not both"),
        ("no length", sub("steps = 1000", ""), "give the run length as steps or duration_s"),
        ("filling too high", sub("filling = 0.36", "filling = 1.2"), "target.filling = 1.2: 1.2 is outside (0, 0.5]"),
        ("duplicate speed", sub("[10, 20, 40]", "[10, 20, 10]"), "grid.v_m_s[2] = 10: listed twice"),
        ("too many impacts", format!("{GOOD}[[cells]]\nimpacts = 3\n"), "cells[0].impacts = 3: more impacts than impact points"),
        ("cell outside grid", format!("{GOOD}[[cells]]\nnp = [7]\nimpacts = 2\n"), "cells[0].np[0] = 7: not in grid.np"),
        ("shift outside box", sub("[1e-6, 0.0]", "[1e-5, 0.0]"), "grid.shifts_m[1][0] = 0.00001"),
        ("wrong type", sub("[10, 20, 40]", "\"fast\""), "invalid type: string \"fast\""),
        ("malformed TOML", sub("name = \"t\"", "name = "), "line 2, column 8"),
        ("bad name", sub("name = \"t\"", "name = \"a/b\""), "name = \"a/b\""),
        ("zero checkpoint interval", sub("steps = 1000", "steps = 1000\ncheckpoint_every = 0"), "run.checkpoint_every = 0"),
        ("snapshot of no cell", format!("{GOOD}{SNAP}").replace("np = 2\n", "np = 3\n"), "snapshots[0]: np = 3, v_m_s = 20 is not a cell of the grid"),
        ("snapshot of a missing impact", format!("{GOOD}{SNAP}impact = 1\n"), "snapshots[0].impact = 1: the cell np = 2, v_m_s = 20 has impacts 0–0"),
        ("snapshot without times", format!("{GOOD}{SNAP}").replace("[1e-9, 2.5e-9]", "[]"), "snapshots[0].times_s = []"),
        ("snapshot between steps", format!("{GOOD}{SNAP}").replace("2.5e-9", "2.62e-9"), "snapshots[0].times_s[1] = 0.00000000262: not a whole number of time steps"),
        ("snapshot of the grid impact", format!("{GOOD}{SNAP}").replace("2.5e-9", "5e-8"), "snapshots[0].times_s[1] = 0.00000005: the grid impact itself (the run's 1000 steps"),
        ("snapshot too long", format!("{GOOD}{SNAP}").replace("2.5e-9", "1e3"), "snapshots[0].times_s[1] = 1000 (20000000000000 steps):"),
        ("snapshot time twice", format!("{GOOD}{SNAP}").replace("2.5e-9", "1e-9"), "snapshots[0].times_s[1] = 0.000000001: listed twice"),
        ("monomer no larger than a grain", format!("{GOOD}{MONO}").replace("radius_factor = 3", "radius_factor = 1"), "monomers[0].radius_factor = 1: must lie in (1, 10]"),
        ("monomer too fast", format!("{GOOD}{MONO}").replace("[10, 40]", "[10, 1e4]"), "monomers[0].v_m_s[1] = 10000:"),
        ("monomer without speeds", format!("{GOOD}{MONO}").replace("[10, 40]", "[]"), "monomers[0].v_m_s = []"),
        ("monomer impacts beyond the impact points", format!("{GOOD}{MONO}").replace("impacts = 2", "impacts = 3"), "monomers[0].impacts = 3: must lie in 1..=2"),
        ("monomer in fast mode", format!("{GOOD}{MONO}extra_args = [\"--fast\"]\n"), "monomers[0].extra_args[0] = \"--fast\": monomer runs are reference mode only"),
        ("monomer with its own size", format!("{GOOD}{MONO}extra_args = [\"--np\", \"2\"]\n"), "monomers[0].extra_args[0] = \"--np\": sweep sets --np itself"),
        ("negative snapshot time", format!("{GOOD}{SNAP}").replace("2.5e-9", "-1e-9"), "snapshots[0].times_s[1] = -0.000000001: must be a finite number > 0 (s)"),
    ]
}

#[test]
fn each_kind_of_bad_file_gives_its_one_line_error() {
    for (what, text, expected) in bad_cases() {
        let err = Spec::from_toml(Path::new("bad.toml"), &text).expect_err(what);
        let msg = err.to_string();
        assert!(matches!(err, InputError::Spec { .. }), "{what}");
        assert!(!msg.contains('\n'), "{what}: not one line: {msg:?}");
        assert!(msg.starts_with("bad.toml: "), "{what}: names the file: {msg}");
        assert!(msg.contains(expected), "{what}: expected {expected:?} in {msg:?}");
    }
}

#[test]
fn a_missing_file_is_bad_input() {
    let err = Spec::load(Path::new("/nonexistent/study.toml")).unwrap_err();
    assert!(err.to_string().contains("/nonexistent/study.toml: cannot read the study file"), "{err}");
}
