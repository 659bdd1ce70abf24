//! Bad input to every `sweep` subcommand (issue 8), beyond what `cli.rs` covers (unknown key,
//! speed ≤ 0, N_p < 1, negative duration, NaN step, missing file, zero workers or threads,
//! backends, unknown option, unusable engine, a text file as `--db` for `run`, missing database
//! for status/fit/results/plot): study files that are directories, empty, truncated or binary;
//! infinite and absurd values; values the engine would refuse (speed, time step, step count,
//! N_p, target size and filling); missing arguments; databases that are directories, empty
//! files, not databases or other programs' SQLite databases, unknown sweeps, and out-of-range
//! options of fit/results/plot/plan. Each must exit with status 2 and one line on stderr naming
//! the value, print nothing on stdout, and leave the directory exactly as it was: no new file or
//! directory (SQLite's `-wal` and `-shm` files included) and every file byte-identical (a sweep
//! database included).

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
            out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            if p.is_dir() {
                stack.push(p);
            }
        }
    }
    out
}

/// Contents of every file under `dir` (sorted by path), to check that nothing was modified.
fn contents(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = listing(dir)
        .into_iter()
        .filter(|n| dir.join(n).is_file())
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
        let added: Vec<_> = after.0.difference(&before.0).collect();
        let removed: Vec<_> = before.0.difference(&after.0).collect();
        problems.push(format!("files added {added:?}, removed {removed:?}"));
    } else if after.1 != before.1 {
        let changed: Vec<&String> = after.1.iter().zip(&before.1).filter(|(a, b)| a != b).map(|(a, _)| &a.0).collect();
        problems.push(format!("contents changed: {changed:?}"));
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
        ("zero_floor.toml", sub("bootstrap = 200", "bootstrap = 200\nspeed_floor_m_s = 0").into_bytes()),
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
        (vec!["run", "zero_floor.toml"], vec!["fit.speed_floor_m_s = 0: must be a positive speed in m/s"]),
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

/// Studies that parse but that the engine would refuse (issue 8, gap A): `sweep run` and `sweep
/// plan` refuse them naming the key and the engine's limit, before the database, `runs/` or
/// `cache/` exist (an existing `results/` directory stays empty).
#[test]
fn run_and_plan_refuse_studies_the_engine_would_refuse() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("results")).unwrap();
    let sub = |from: &str, to: &str| {
        assert!(GOOD.contains(from), "{from}");
        GOOD.replace(from, to)
    };
    let files: Vec<(&str, String, Vec<&str>)> = vec![
        ("np_huge.toml", sub("np = [5, 10]", "np = [5, 100000]"), vec!["grid.np[1] = 100000", "outside 1..=5000"]),
        // 20 µm: N_p ≤ 517 passes the engine's pre-cut test (`np_limits_are_the_engines`).
        ("np_box.toml", sub("np = [5, 10]", "np = [5, 600]"), vec!["grid.np[1] = 600", "does not fit", "periodic image"]),
        ("side_tiny.toml", sub("side_m = 20e-6", "side_m = 1e-9"), vec!["target.side_m = 0.000000001", "below 8 grain radii"]),
        ("height_tiny.toml", sub("side_m = 20e-6", "side_m = 20e-6\nheight_m = 1e-6"), vec!["target.height_m = 0.000001", "below 8 grain radii"]),
        ("side_huge.toml", sub("side_m = 20e-6", "side_m = 1e-3"), vec!["target.side_m = 0.001", "grains, more than"]),
        ("filling_dense.toml", sub("filling = 0.36", "filling = 0.6"), vec!["target.filling = 0.6", "outside (0, 0.5]"]),
        ("v_fast.toml", sub("v_m_s = [25.0, 50.0]", "v_m_s = [25.0, 500.0]"), vec!["grid.v_m_s[1] = 500", "exceeds 497 m/s"]),
        // 0.2 ns resolves a contact at 25 m/s (limit 0.245 ns) but not at 200 m/s (0.162 ns).
        ("dt_large.toml", sub("dt_s = 5e-11", "dt_s = 2e-10").replace("v_m_s = [25.0, 50.0]", "v_m_s = [25.0, 200.0]"), vec!["run.dt_s = 0.0000000002", "stability limit", "at 200 m/s"]),
        ("steps_many.toml", sub("steps = 100", "steps = 2000000000"), vec!["run.steps = 2000000000", "exceeds 1000000000 steps"]),
        ("duration_long.toml", sub("steps = 100", "duration_s = 1.0"), vec!["run.duration_s = 1 (20000000000 steps", "exceeds 1000000000 steps"]),
    ];
    for (name, text, _) in &files {
        std::fs::write(d.join(name), text).unwrap();
    }
    let mut failures = Vec::new();
    for (name, _, expected) in &files {
        failures.extend(refused(d, &["run", name, "--db", "results/x.sqlite"], expected));
        failures.extend(refused(d, &["run", name], expected));
        failures.extend(refused(d, &["plan", name, "--compat", "1"], expected));
    }
    assert!(failures.is_empty(), "{} cases misbehave:\n{}", failures.len(), failures.join("\n"));
    assert_eq!(std::fs::read_dir(d.join("results")).unwrap().count(), 0, "results/ stays empty");
}

/// A throw-away tokio runtime for making SQLite files with sqlx.
fn block_on<T>(f: impl std::future::Future<Output = T>) -> T {
    tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(f)
}

/// A SQLite database of another program at `path` (WAL or rollback journal), closed cleanly: one
/// connection, closed explicitly, so that its side files are gone when this returns.
fn foreign_db(path: &Path, wal: bool) {
    use sqlx::Connection;
    block_on(async {
        let mode = if wal { sqlx::sqlite::SqliteJournalMode::Wal } else { sqlx::sqlite::SqliteJournalMode::Delete };
        let opts = sqlx::sqlite::SqliteConnectOptions::new().filename(path).create_if_missing(true).journal_mode(mode);
        let mut conn = sqlx::SqliteConnection::connect_with(&opts).await.unwrap();
        sqlx::query("CREATE TABLE photos (id INTEGER PRIMARY KEY, name TEXT)").execute(&mut conn).await.unwrap();
        sqlx::query("INSERT INTO photos (name) VALUES ('cat.jpg')").execute(&mut conn).await.unwrap();
        conn.close().await.unwrap();
    });
    let side_files = ["-wal", "-shm", "-journal"].map(|s| Path::new(&format!("{}{s}", path.display())).exists());
    assert_eq!(side_files, [false; 3], "{}", path.display());
}

/// Files that are not sweep databases given as `--db` (issue 8, gap B): an empty file, SQLite
/// databases of another program (rollback journal and WAL mode), a file with a SQLite header
/// and garbage after it, text, a missing path. Every command refuses them (exit 2) and leaves
/// every byte as it was, with no `-wal`/`-shm` file (the WAL pragma would have rewritten a
/// foreign header). Only `sweep run` takes an empty file, as a new database.
#[test]
fn databases_that_are_not_ours_are_refused_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("study.toml"), spec_text("e", &[25.0], &[5], 100, 50, "")).unwrap();
    std::fs::write(d.join("empty.sqlite"), b"").unwrap();
    foreign_db(&d.join("photos.sqlite"), false);
    foreign_db(&d.join("photos_wal.sqlite"), true);
    assert_eq!(&std::fs::read(d.join("photos_wal.sqlite")).unwrap()[18..20], &[2, 2], "made in WAL mode");
    let mut fake = b"SQLite format 3\0".to_vec();
    fake.extend([0xab; 200]);
    std::fs::write(d.join("fake_header.sqlite"), fake).unwrap();
    std::fs::write(d.join("notes.sqlite"), "not a database, only some text in a file\n").unwrap();
    let mut failures = Vec::new();
    let foreign = ["photos.sqlite", "photos_wal.sqlite", "fake_header.sqlite", "notes.sqlite"];
    for db in foreign.iter().chain(&["empty.sqlite", "missing.sqlite"]) {
        let expect: &[&str] = match *db {
            "empty.sqlite" => &["empty.sqlite: empty, not a sweep database"],
            "missing.sqlite" => &["no sweep database at missing.sqlite"],
            "photos.sqlite" | "photos_wal.sqlite" => &[db, "not a sweep database"],
            _ => &[db, "not a"],
        };
        for sub in ["status", "fit", "results"] {
            failures.extend(refused(d, &[sub, "--db", db], expect));
        }
        failures.extend(refused(d, &["plot", "--db", db, "--out", "figs"], expect));
    }
    for db in foreign {
        failures.extend(refused(d, &["run", "study.toml", "--db", db, "--no-plot"], &[db, "not a"]));
    }
    assert!(failures.is_empty(), "{} cases misbehave:\n{}", failures.len(), failures.join("\n"));

    // `sweep run` makes an empty file its database (there is nothing in it to lose).
    let mut c = Command::new(sweep_bin());
    c.args(["run", "study.toml", "--db", "empty.sqlite", "--no-plot"]).current_dir(d).env("SWEEP_IMPACT_BIN", fake_bin());
    let out = output(c, Duration::from_secs(90));
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut c = Command::new(sweep_bin());
    c.args(["status", "--db", "empty.sqlite", "--json"]).current_dir(d);
    let status: serde_json::Value = serde_json::from_slice(&output(c, Duration::from_secs(30)).stdout).unwrap();
    assert_eq!((status["total"].as_i64(), status["done"].as_i64()), (Some(1), Some(1)), "{status}");
}
