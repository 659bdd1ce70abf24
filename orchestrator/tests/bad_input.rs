//! Bad input to every `sweep` subcommand (issue 8), beyond what `cli.rs` covers (unknown key,
//! speed ≤ 0, N_p < 1, negative duration, NaN step, missing file, zero workers or threads,
//! backends, unknown option, unusable engine, a text file as `--db` for `run`, missing database
//! for status/fit/results/plot): study files that are directories, empty, truncated or binary;
//! infinite and absurd values; missing arguments; databases that are directories or not
//! databases, unknown sweeps, and out-of-range options of fit/results/plot/plan. Each must exit
//! with status 2 and one line on stderr naming the value, print nothing on stdout, and leave
//! the directory as it was (for commands on an existing sweep database, SQLite's own `-wal` and
//! `-shm` files next to it are not counted).

use crate::util::*;
use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

fn listing(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let name = p.strip_prefix(dir).unwrap().display().to_string();
            if !(name.ends_with(".sqlite-wal") || name.ends_with(".sqlite-shm")) {
                out.insert(name);
            }
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

/// Contents of every file under `dir` (sorted by path), to check that nothing was modified;
/// the sweep database of `Study` (res/study.sqlite) is left out, as SQLite may checkpoint its WAL
/// into it on any open.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = listing(dir)
        .into_iter()
        .filter(|n| dir.join(n).is_file() && n != "res/study.sqlite")
        .map(|n| {
            let bytes = std::fs::read(dir.join(&n)).unwrap();
            (n, bytes)
        })
        .collect();
    out.sort();
    out
}

/// Runs `sweep args` in `dir` and checks the bad-input contract; returns a description of each
/// violation.
fn refused(dir: &Path, args: &[&str], expected: &[&str]) -> Vec<String> {
    let before = (listing(dir), contents(dir));
    let mut c = Command::new(sweep_bin());
    c.args(args).current_dir(dir).env("SWEEP_IMPACT_BIN", fake_bin());
    let out = output(c, Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    let mut problems = Vec::new();
    if out.status.code() != Some(2) {
        problems.push(format!("exit status {:?}", out.status.code()));
    }
    if stderr.lines().count() != 1 || !stderr.starts_with("sweep: ") {
        problems.push("not one 'sweep: ' line".to_string());
    }
    for e in expected {
        if !stderr.contains(e) {
            problems.push(format!("lacks {e:?}"));
        }
    }
    if !out.stdout.is_empty() {
        problems.push(format!("stdout {:?}", String::from_utf8_lossy(&out.stdout)));
    }
    let after = (listing(dir), contents(dir));
    if after.0 != before.0 {
        problems.push(format!("files changed: {:?} → {:?}", before.0, after.0));
    } else if after.1 != before.1 {
        problems.push("a file's contents changed".to_string());
    }
    if problems.is_empty() { vec![] } else { vec![format!("{args:?}: {}; stderr {stderr:?}", problems.join(", "))] }
}

const GOOD: &str = "name = \"b\"\n[target]\nside_m = 20e-6\nfilling = 0.36\n[run]\ndt_s = 5e-11\nsteps = 100\ncheckpoint_every = 10\n[grid]\nv_m_s = [25.0, 50.0]\nnp = [5, 10]\n[fit]\nbootstrap = 200\n";

/// `sweep run` and `sweep plan` on broken study files and arguments.
#[test]
fn run_and_plan_refuse_bad_study_files() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let sub = |from: &str, to: &str| {
        assert!(GOOD.contains(from), "{from}");
        GOOD.replace(from, to)
    };
    std::fs::create_dir(d.join("dir.toml")).unwrap();
    std::fs::create_dir(d.join("db_dir")).unwrap();
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("empty.toml", vec![]),
        ("truncated.toml", GOOD.as_bytes()[..GOOD.find("[run]").unwrap() + 3].to_vec()),
        ("binary.toml", vec![0xff, 0xfe, b'n', b'a', 0x00, 0x81]),
        ("inf_side.toml", sub("side_m = 20e-6", "side_m = inf").into_bytes()),
        ("huge_float.toml", sub("side_m = 20e-6", "side_m = 1e400").into_bytes()),
        ("filling.toml", sub("filling = 0.36", "filling = 0.9").into_bytes()),
        ("neg_filling.toml", sub("filling = 0.36", "filling = -0.36").into_bytes()),
        ("neg_np.toml", sub("np = [5, 10]", "np = [5, -10]").into_bytes()),
        ("huge_np.toml", sub("np = [5, 10]", "np = [5, 10000000000]").into_bytes()),
        ("inf_v.toml", sub("v_m_s = [25.0, 50.0]", "v_m_s = [25.0, inf]").into_bytes()),
        ("neg_v.toml", sub("v_m_s = [25.0, 50.0]", "v_m_s = [-1e9, 50.0]").into_bytes()),
        ("zero_dt.toml", sub("dt_s = 5e-11", "dt_s = 0").into_bytes()),
        ("neg_steps.toml", sub("steps = 100", "steps = -100").into_bytes()),
        ("tiny_duration.toml", sub("steps = 100", "duration_s = 1e-20").into_bytes()),
        ("unknown_cells_key.toml", format!("{GOOD}[[cells]]\nnp = [5]\ncolour = 2\n").into_bytes()),
        ("shift_nan.toml", sub("np = [5, 10]", "np = [5, 10]\nshifts_m = [[0.0, nan]]").into_bytes()),
        ("few_bootstrap.toml", sub("bootstrap = 200", "bootstrap = 10").into_bytes()),
        ("good.toml", GOOD.as_bytes().to_vec()),
    ];
    for (name, bytes) in &files {
        std::fs::write(d.join(name), bytes).unwrap();
    }
    let cases: Vec<(Vec<&str>, Vec<&str>)> = vec![
        (vec!["run", "dir.toml"], vec!["dir.toml: cannot read the study file"]),
        (vec!["run", "empty.toml"], vec!["empty.toml: line 1, column 1: missing field `name`"]),
        (vec!["run", "truncated.toml"], vec!["truncated.toml: line 5, column 4: invalid table header"]),
        (vec!["run", "binary.toml"], vec!["binary.toml: cannot read the study file"]),
        (vec!["run", "inf_side.toml"], vec!["target.side_m = inf"]),
        (vec!["run", "huge_float.toml"], vec!["huge_float.toml"]),
        (vec!["run", "filling.toml"], vec!["target.filling = 0.9"]),
        (vec!["run", "neg_filling.toml"], vec!["target.filling = -0.36"]),
        (vec!["run", "neg_np.toml"], vec!["integer `-10`"]),
        (vec!["run", "huge_np.toml"], vec!["integer `10000000000`"]),
        (vec!["run", "inf_v.toml"], vec!["grid.v_m_s[1] = inf"]),
        (vec!["run", "neg_v.toml"], vec!["grid.v_m_s[0] = -1000000000"]),
        (vec!["run", "zero_dt.toml"], vec!["run.dt_s = 0"]),
        (vec!["run", "neg_steps.toml"], vec!["integer `-100`"]),
        (vec!["run", "tiny_duration.toml"], vec!["run.duration_s = 0.00000000000000000001: shorter than one time step"]),
        (vec!["run", "unknown_cells_key.toml"], vec!["unknown field `colour`"]),
        (vec!["run", "shift_nan.toml"], vec!["grid.shifts_m[0][1] = NaN"]),
        (vec!["run", "few_bootstrap.toml"], vec!["fit.bootstrap = 10"]),
        (vec!["run"], vec!["<SPEC>"]),
        (vec!["run", "good.toml", "--db", "db_dir"], vec!["--db db_dir: is a directory"]),
        (vec!["run", "good.toml", "--workers", "two"], vec!["'two'", "--workers"]),
        (vec!["plan", "empty.toml", "--compat", "1"], vec!["missing field `name`"]),
        (vec!["plan", "inf_v.toml", "--compat", "1"], vec!["grid.v_m_s[1] = inf"]),
        (vec!["plan", "dir.toml", "--compat", "1"], vec!["cannot read the study file"]),
        (vec!["plan", "good.toml", "--compat", "x"], vec!["'x'", "--compat"]),
        (vec![], vec!["a subcommand is required"]),
        (vec!["explode"], vec!["'explode'"]),
    ];
    let mut failures = Vec::new();
    for (args, expected) in &cases {
        failures.extend(refused(d, args, expected));
    }
    assert!(failures.is_empty(), "{} cases misbehave:\n{}", failures.len(), failures.join("\n"));
}

/// status, fit, results and plot on databases that are not usable, and with bad options on a
/// real sweep database (made by a small sweep on the fake engine).
#[test]
fn read_commands_refuse_bad_databases_and_options() {
    let study = Study::new(&spec_text("reads", &[25.0, 50.0], &[5, 10], 100, 50, ""));
    let out = study.run(&["--workers", "2"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let d = study.dir.path();
    std::fs::create_dir(d.join("a_dir.sqlite")).unwrap();
    std::fs::write(d.join("text.sqlite"), "some notes, not a database\n").unwrap();
    std::fs::write(d.join("plot_here"), "a file where a directory is expected\n").unwrap();
    let db = study.db.strip_prefix(d).unwrap().display().to_string();
    let db = db.as_str();
    let mut failures = Vec::new();
    for sub in ["status", "fit", "results"] {
        failures.extend(refused(d, &[sub, "--db", "a_dir.sqlite"], &["a_dir.sqlite"]));
        failures.extend(refused(d, &[sub, "--db", "text.sqlite"], &["text.sqlite", "not a database"]));
        failures.extend(refused(d, &[sub, "--db", db, "--sweep", "nosuch"], &["--sweep nosuch: no such sweep"]));
        failures.extend(refused(d, &[sub, "--db", db, "--colour"], &["'--colour'"]));
        failures.extend(refused(d, &[sub, "--db"], &["--db"]));
        // No --db and no results/ directory here.
        failures.extend(refused(d, &[sub], &["no database given and none in results/"]));
    }
    failures.extend(refused(d, &["plot", "--db", "a_dir.sqlite", "--out", "figs"], &["a_dir.sqlite"]));
    failures.extend(refused(d, &["plot", "--db", "text.sqlite", "--out", "figs"], &["text.sqlite", "not a database"]));
    failures.extend(refused(d, &["plot", "--db", db, "--sweep", "nosuch", "--out", "figs"], &["--sweep nosuch"]));
    failures.extend(refused(d, &["plot", "--db", db], &["--out"]));
    failures.extend(refused(d, &["fit", "--db", db, "--bootstrap", "50"], &["--bootstrap 50: use at least 100 replicates"]));
    failures.extend(refused(d, &["fit", "--db", db, "--bootstrap", "0"], &["--bootstrap 0"]));
    failures.extend(refused(d, &["fit", "--db", db, "--bootstrap", "many"], &["'many'", "--bootstrap"]));
    failures.extend(refused(d, &["fit", "--db", db, "--seed", "1.5"], &["'1.5'", "--seed"]));
    failures.extend(refused(d, &["results", "--db", db, "--format", "xml"], &["'xml'", "--format"]));
    // Negative numbers name their option; a file where the plot directory should be is refused.
    failures.extend(refused(d, &["fit", "--db", db, "--seed", "-1"], &["'-1'", "--seed"]));
    failures.extend(refused(d, &["fit", "--db", db, "--bootstrap", "-1"], &["'-1'", "--bootstrap"]));
    failures.extend(refused(d, &["plot", "--db", db, "--out", "plot_here"], &["--out plot_here", "not a directory"]));
    failures.extend(refused(d, &["status", "--db", db, "--json", "extra"], &["'extra'"]));
    assert!(failures.is_empty(), "{} cases misbehave:\n{}", failures.len(), failures.join("\n"));
    // The same commands with good values work on this database.
    for args in [vec!["status", "--db", db, "--json"], vec!["fit", "--db", db, "--bootstrap", "100", "--seed", "3"], vec!["results", "--db", db, "--format", "json"]] {
        let out = output(study.sweep(&args), Duration::from_secs(60));
        assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
}
