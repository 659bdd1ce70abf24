//! Bad input to every `impact` subcommand (issue 8, interfaces.md): missing, truncated, empty
//! and directory-instead-of-file inputs, unknown options and keys, negative, zero, NaN, infinite
//! and absurd values, and projectiles larger than the target allows. Each must end with exit
//! status 2 and one line on stderr that names the offending value, print nothing on stdout, and
//! leave nothing behind (each case runs in an empty working directory that must stay empty).
//! `scenes.rs` (`run_refuses_bad_input_without_leaving_files`) has the first few `run` cases;
//! they are not repeated here.

use engine::io::dump::{Snapshot, read_dump, write_dump};
use engine::material::Material;
use engine::scenes::snapshot::to_snapshot;
use engine::scenes::target::{TargetSpec, build_target};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

fn impact_bin() -> &'static str {
    env!("CARGO_BIN_EXE_impact")
}

/// Input files shared by the cases, in their own directory.
struct Fixtures {
    dir: tempfile::TempDir,
}

impl Fixtures {
    fn path(&self, name: &str) -> String {
        self.dir.path().join(name).display().to_string()
    }
}

/// A 12 µm target (valid), and broken variants of it.
fn fixtures() -> &'static Fixtures {
    static F: OnceLock<Fixtures> = OnceLock::new();
    F.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let m = Material::silica();
        let mut spec = TargetSpec::cube(12e-6, 4);
        spec.relax_steps = 300;
        spec.settle_steps = 100;
        let t = build_target(&m, &spec, &mut |_, _| {}).unwrap();
        let good = to_snapshot(&t.grains, &t.domain, m.grain_radius_m, 0);
        let at = |n: &str| dir.path().join(n);
        write_dump(&at("target.dump"), &good).unwrap();
        let text = std::fs::read_to_string(at("target.dump")).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() > 40, "a target with more than 30 grains");
        // Truncated in the middle of atom line 20 (of the file), and at a line boundary.
        let cut: usize = lines[..19].iter().map(|l| l.len() + 1).sum::<usize>() + 15;
        std::fs::write(at("truncated_mid_line.dump"), &text[..cut]).unwrap();
        std::fs::write(at("truncated_at_line.dump"), lines[..30].join("\n") + "\n").unwrap();
        std::fs::write(at("empty.dump"), "").unwrap();
        std::fs::write(at("binary.dump"), [0x89u8, b'P', b'N', b'G', 0xff, 0x00]).unwrap();
        std::fs::write(at("word.dump"), text.replacen(&lines[20].split(' ').nth(2).unwrap().to_string(), "abc", 1)).unwrap();
        std::fs::write(at("unknown_item.dump"), text.replacen("ITEM: BOX BOUNDS", "ITEM: COLOUR red\nITEM: BOX BOUNDS", 1)).unwrap();
        std::fs::write(at("missing_column.dump"), text.replacen("id type x y z", "id type x y", 1)).unwrap();
        // Two grains at the same place: a valid file, a target no simulation can start from.
        let mut stacked = good.clone();
        stacked.pos[1] = stacked.pos[0];
        write_dump(&at("stacked.dump"), &stacked).unwrap();
        // Grains of another radius than the engine's material.
        let mut big = good.clone();
        big.radius.iter_mut().for_each(|r| *r = 1e-6);
        write_dump(&at("radius.dump"), &big).unwrap();
        // A final snapshot of another box.
        let mut other = good.clone();
        other.box_hi[0] *= 1.5;
        write_dump(&at("other_box.dump"), &other).unwrap();
        std::fs::create_dir(at("a_directory")).unwrap();
        assert_eq!(read_dump(&at("target.dump")).unwrap(), good);
        Fixtures { dir }
    })
}

/// Runs `impact args` (with `@name` replaced by the path of fixture `name`) in an empty directory with
/// the entries `pre` created in it; returns (status, stdout, stderr, entries left).
fn run_in_empty_dir(args: &[&str], pre: &[&str]) -> (Option<i32>, String, String, Vec<String>) {
    let f = fixtures();
    let cwd = tempfile::tempdir().unwrap();
    for p in pre {
        if let Some(dir) = p.strip_suffix('/') {
            std::fs::create_dir(cwd.path().join(dir)).unwrap();
        } else {
            std::fs::write(cwd.path().join(p), "not a dump\n").unwrap();
        }
    }
    let args: Vec<String> = args
        .iter()
        .map(|a| match a.strip_prefix('@') {
            Some(name) => f.path(name),
            None => a.to_string(),
        })
        .collect();
    let out = Command::new(impact_bin()).args(&args).current_dir(cwd.path()).env("RAYON_NUM_THREADS", "1").output().unwrap();
    let mut left: Vec<String> = std::fs::read_dir(cwd.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    left.sort();
    (out.status.code(), String::from_utf8_lossy(&out.stdout).to_string(), String::from_utf8_lossy(&out.stderr).to_string(), left)
}

/// (what, arguments, entries to create first — a trailing '/' makes a directory, else a small
/// text file —, texts the error line must contain: the value and what is wrong with it).
type Case = (&'static str, Vec<&'static str>, Vec<&'static str>, Vec<&'static str>);

fn check(cases: Vec<Case>) {
    let fixture_files = |f: &Fixtures| {
        let mut v: Vec<String> = std::fs::read_dir(f.dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
        v.sort();
        v
    };
    let before = fixture_files(fixtures());
    let mut failures = Vec::new();
    for (what, args, pre, expected) in cases {
        let (code, stdout, stderr, left) = run_in_empty_dir(&args, &pre);
        let mut pre_names: Vec<String> = pre.iter().map(|p| p.trim_end_matches('/').to_string()).collect();
        pre_names.sort();
        let mut problems = Vec::new();
        if code != Some(2) {
            problems.push(format!("exit status {code:?}, expected 2"));
        }
        if stderr.lines().count() != 1 {
            problems.push(format!("stderr has {} lines", stderr.lines().count()));
        }
        if !stderr.starts_with("impact: ") {
            problems.push("stderr does not start with 'impact: '".into());
        }
        for e in &expected {
            if !stderr.contains(e) {
                problems.push(format!("stderr lacks {e:?}"));
            }
        }
        if !stdout.is_empty() {
            problems.push(format!("stdout not empty: {stdout:?}"));
        }
        if left != pre_names {
            problems.push(format!("left behind: {left:?}"));
        }
        if !problems.is_empty() {
            failures.push(format!("{what} ({args:?}): {}; stderr: {stderr:?}", problems.join(", ")));
        }
    }
    assert_eq!(fixture_files(fixtures()), before, "the input files were changed");
    assert!(failures.is_empty(), "{} bad-input cases misbehave:\n{}", failures.len(), failures.join("\n"));
}

// Each test below also runs its subcommand once with valid values for the options its table
// breaks (so the refusals are about the values, not the rest). The valid `run` passes a negative
// shift in exponent form, `--shift-y -2e-6`, as the orchestrator formats it: clap's
// `allow_negative_numbers` took "-3e-6" for an option and refused paper.toml's shifted impacts.

#[test]
fn collide_refuses_bad_input() {
    let c = |what, args: &[&'static str], expected: &[&'static str]| -> Case {
        (what, [&["collide"], args].concat(), vec![], expected.to_vec())
    };
    check(vec![
        c("missing speed", &[], &["--v"]),
        c("zero speed", &["--v", "0"], &["invalid v", "got 0"]),
        c("negative speed", &["--v", "-1"], &["invalid v", "got -1"]),
        c("NaN speed", &["--v", "nan"], &["invalid v", "NaN"]),
        c("infinite speed", &["--v", "inf"], &["invalid v", "inf"]),
        c("absurd speed", &["--v", "1e9"], &["invalid v", "1000000000 m/s exceeds 497 m/s"]),
        c("speed beyond the model", &["--v", "600"], &["invalid v", "600 m/s exceeds"]),
        c("not a number", &["--v", "fast"], &["'fast'", "--v"]),
        c("zero step", &["--v", "1", "--dt", "0"], &["invalid dt", "got 0"]),
        c("negative step", &["--v", "1", "--dt", "-5e-11"], &["invalid dt", "-0.00000000005"]),
        c("NaN step", &["--v", "1", "--dt", "nan"], &["invalid dt", "NaN"]),
        c("step beyond the stability limit", &["--v", "1", "--dt", "1e-3"], &["invalid dt", "1e-3 s exceeds the stability limit"]),
        c("absurdly small step", &["--v", "1", "--dt", "1e-17"], &["invalid dt", "1e-17 s would need"]),
        c("negative damping", &["--v", "1", "--damping-a", "-1e-9"], &["invalid damping-a", "-0.000000001"]),
        c("NaN damping", &["--v", "1", "--damping-a", "nan"], &["invalid damping-a", "NaN"]),
        c("phase ≥ 1", &["--v", "1", "--contact-phase", "1.5"], &["contact_phase", "1.5"]),
        c("negative phase", &["--v", "1", "--contact-phase", "-0.25"], &["contact_phase", "-0.25"]),
        c("unknown preset", &["--v", "1", "--adhesion", "jkr"], &["unknown preset 'jkr'"]),
        c("unknown option", &["--v", "1", "--frobnicate", "3"], &["'--frobnicate'"]),
    ]);
    let (code, stdout, _, _) = run_in_empty_dir(&["collide", "--v", "1", "--dt", "5e-11", "--damping-a", "0.5e-9", "--contact-phase", "0.25", "--json"], &[]);
    assert_eq!(code, Some(0));
    assert!(stdout.contains("\"cor\""), "{stdout}");
}

#[test]
fn target_refuses_bad_input() {
    let c = |what, args: &[&'static str], pre: &[&'static str], expected: &[&'static str]| -> Case {
        (what, [&["target"], args].concat(), pre.to_vec(), expected.to_vec())
    };
    let out = ["--out", "t.dump"];
    let with = |a: &[&'static str]| -> Vec<&'static str> { [a, &out[..]].concat() };
    check(vec![
        c("missing side", &out, &[], &["--side"]),
        c("zero side", &with(&["--side", "0"]), &[], &["invalid side", "got 0"]),
        c("negative side", &with(&["--side", "-2e-5"]), &[], &["invalid side", "-0.00002"]),
        c("NaN side", &with(&["--side", "nan"]), &[], &["invalid side", "NaN"]),
        c("infinite side", &with(&["--side", "inf"]), &[], &["invalid side", "inf"]),
        c("side below 8 R", &with(&["--side", "1e-9"]), &[], &["invalid side", "0.000000001 m is below 8 grain radii"]),
        c("absurd side", &with(&["--side", "1"]), &[], &["invalid side", "1e0", "grains, more than 1e7"]),
        c("absurd height", &with(&["--side", "20e-6", "--height", "1"]), &[], &["invalid height", "grains, more than 1e7"]),
        c("zero height", &with(&["--side", "20e-6", "--height", "0"]), &[], &["invalid height", "got 0"]),
        c("filling 0.9", &with(&["--side", "20e-6", "--filling", "0.9"]), &[], &["invalid filling", "0.9 is outside (0, 0.5]"]),
        c("zero filling", &with(&["--side", "20e-6", "--filling", "0"]), &[], &["invalid filling", "0 is outside"]),
        c("negative filling", &with(&["--side", "20e-6", "--filling", "-0.36"]), &[], &["invalid filling", "-0.36"]),
        c("unknown construction", &with(&["--side", "20e-6", "--construction", "ballistic"]), &[], &["invalid construction", "`ballistic` is neither"]),
        c("aggregation too fast", &with(&["--side", "20e-6", "--construction", "aggregation", "--aggregation-speed", "3"]), &[], &["invalid aggregation_speed", "3 m/s is outside [0, 1]"]),
        c("NaN aggregation speed", &with(&["--side", "20e-6", "--construction", "aggregation", "--aggregation-speed", "nan"]), &[], &["invalid aggregation_speed", "NaN"]),
        c("negative aggregation time", &with(&["--side", "20e-6", "--construction", "aggregation", "--aggregation-time", "-1e-6"]), &[], &["invalid aggregation-time", "-0.000001 s is not a duration"]),
        c("absurd aggregation time", &with(&["--side", "20e-6", "--construction", "aggregation", "--aggregation-time", "1"]), &[], &["invalid aggregation-time", "exceeds"]),
        c("surplus beyond a half", &with(&["--side", "20e-6", "--construction", "aggregation", "--aggregation-surplus", "0.8"]), &[], &["invalid aggregation_surplus", "0.8 is outside [0, 0.5]"]),
        c("NaN filling", &with(&["--side", "20e-6", "--filling", "nan"]), &[], &["invalid filling", "NaN"]),
        c("p_double 2", &with(&["--side", "20e-6", "--p-double", "2"]), &[], &["p_double", "2 is outside [0, 1]"]),
        c("NaN p_double", &with(&["--side", "20e-6", "--p-double", "nan"]), &[], &["p_double", "NaN"]),
        c("negative relax steps", &with(&["--side", "20e-6", "--relax-steps", "-3"]), &[], &["'-3'", "--relax-steps"]),
        c("negative seed", &with(&["--side", "20e-6", "--seed", "-1"]), &[], &["'-1'", "--seed"]),
        c("unknown preset", &with(&["--side", "20e-6", "--adhesion", "jkr"]), &[], &["unknown preset 'jkr'"]),
        c("output in a missing directory", &["--side", "20e-6", "--out", "no/such/t.dump"], &[], &["--out no/such/t.dump", "does not exist"]),
        c("output is a directory", &["--side", "20e-6", "--out", "d"], &["d/"], &["--out d: is a directory"]),
        c("missing output", &["--side", "20e-6"], &[], &["--out"]),
        c("unknown option", &with(&["--side", "20e-6", "--colour", "red"]), &[], &["'--colour'"]),
    ]);
    let (code, stdout, stderr, left) = run_in_empty_dir(&["target", "--side", "8e-6", "--filling", "0.36", "--p-double", "0.3", "--relax-steps", "50", "--seed", "3", "--out", "t.dump", "--json"], &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("\"grains\""));
    assert_eq!(left, vec!["t.dump".to_string(), "t.dump.json".to_string()]);
}

#[test]
fn run_refuses_bad_input() {
    let c = |what, args: &[&'static str], pre: &[&'static str], expected: &[&'static str]| -> Case {
        (what, [&["run", "--out", "out", "--steps", "20"], args].concat(), pre.to_vec(), expected.to_vec())
    };
    let t = ["--target", "@target.dump", "--np", "3"];
    let tv = |a: &[&'static str]| -> Vec<&'static str> { [&t[..], &["--v", "20"], a].concat() };
    let with_t = |a: &[&'static str]| -> Vec<&'static str> { [&t[..], a].concat() };
    let on = |file: &'static str| -> Vec<&'static str> { vec!["--target", file, "--np", "3", "--v", "20"] };
    check(vec![
        // Target files.
        c("target is a directory", &on("@a_directory"), &[], &["a_directory", "cannot read the target"]),
        c("empty target", &on("@empty.dump"), &[], &["empty.dump", "line 1: empty file"]),
        c("target truncated mid-line", &on("@truncated_mid_line.dump"), &[], &["truncated_mid_line.dump", "line 20: expected 12 columns"]),
        c("target truncated at a line", &on("@truncated_at_line.dump"), &[], &["truncated_at_line.dump", "(truncated file)"]),
        c("binary target", &on("@binary.dump"), &[], &["binary.dump", "invalid UTF-8"]),
        c("word in a number column", &on("@word.dump"), &[], &["word.dump", "line 21", "'abc' is not a number"]),
        c("unknown item", &on("@unknown_item.dump"), &[], &["unknown_item.dump", "unknown item 'ITEM: COLOUR red'"]),
        c("missing column", &on("@missing_column.dump"), &[], &["missing_column.dump", "'x y z' must be all present"]),
        c("grains on top of each other", &on("@stacked.dump"), &[], &["stacked.dump", "at launch", "non-finite"]),
        c("grains of another radius", &on("@radius.dump"), &[], &["radius.dump", "grain radius 0.000001 m differs"]),
        // N_p.
        c("absurd N_p", &["--target", "@target.dump", "--np", "100000", "--v", "20"], &[], &["invalid np", "100000 is outside 1..=5000"]),
        c("N_p larger than the target allows", &["--target", "@target.dump", "--np", "4000", "--v", "20"], &[], &["invalid np", "4000 grains", "does not fit"]),
        c("N_p that just does not fit", &["--target", "@target.dump", "--np", "60", "--v", "20"], &[], &["invalid np", "60 grains", "does not fit"]),
        c("negative N_p", &["--target", "@target.dump", "--np", "-4", "--v", "20"], &[], &["'-4'", "--np"]),
        // Speed.
        c("zero speed", &with_t(&["--v", "0"]), &[], &["invalid v", "got 0"]),
        c("infinite speed", &with_t(&["--v", "inf"]), &[], &["invalid v", "inf"]),
        c("absurd speed", &with_t(&["--v", "1e9"]), &[], &["invalid v", "1000000000 m/s exceeds"]),
        c("absurd speed with a tiny step", &with_t(&["--v", "1e9", "--dt", "1e-15"]), &[], &["invalid v", "1000000000 m/s exceeds"]),
        // Time.
        c("zero step", &tv(&["--dt", "0"]), &[], &["invalid dt", "got 0"]),
        c("negative step", &tv(&["--dt", "-5e-11"]), &[], &["invalid dt", "-0.00000000005"]),
        c("NaN step", &tv(&["--dt", "nan"]), &[], &["invalid dt", "NaN"]),
        c("zero duration", &[&t[..], &["--v", "20", "--duration", "0"]].concat(), &[], &["--steps"]),
        c("zero skin", &tv(&["--skin", "0"]), &[], &["invalid skin", "got 0"]),
        c("negative skin", &tv(&["--skin", "-1e-7"]), &[], &["invalid skin", "-0.0000001"]),
        c("absurd skin", &tv(&["--skin", "1"]), &[], &["invalid skin", "1e0 m exceeds 2 R"]),
        // Impact point, threads, presets, options.
        c("shift outside the box", &tv(&["--shift-x", "1"]), &[], &["invalid shift-x", "1 m puts the impact point outside the box"]),
        c("negative shift outside the box", &tv(&["--shift-y", "-6e-6"]), &[], &["invalid shift-y", "-0.000006 m"]),
        c("NaN shift", &tv(&["--shift-y", "nan"]), &[], &["invalid shift-y", "NaN"]),
        c("zero threads", &tv(&["--threads", "0"]), &[], &["invalid threads"]),
        c("unknown preset", &tv(&["--adhesion", "jkr"]), &[], &["unknown preset 'jkr'"]),
        c("unknown contact option", &tv(&["--contact-options", "{\"colour\":1}"]), &[], &["--contact-options", "unknown field `colour`"]),
        c("contact options not JSON", &tv(&["--contact-options", "clamp"]), &[], &["--contact-options", "expected value"]),
        c("negative damping factor", &tv(&["--contact-options", "{\"damping_factor\":-1}"]), &[], &["invalid damping_factor", "-1"]),
        c("zero sliding yield factor", &tv(&["--contact-options", "{\"sliding_yield_factor\":0}"]), &[], &["invalid sliding_yield_factor", "got 0"]),
        c("early stop with no window", &tv(&["--fast", "--early-stop-options", "{\"stable_checks\":0}"]), &[], &["invalid early_stop.stable_checks", "at least 1"]),
        c("unknown early-stop option", &tv(&["--early-stop-options", "{\"window\":2}"]), &[], &["--early-stop-options", "unknown field `window`"]),
        // A monomer projectile.
        c("monomer of several grains", &tv(&["--monomer-radius", "3"]), &[], &["invalid monomer-radius", "needs --np 1, got 3"]),
        c("monomer no larger than a grain", &["--target", "@target.dump", "--np", "1", "--v", "20", "--monomer-radius", "1"], &[], &["invalid monomer-radius", "got 1"]),
        c("NaN monomer", &["--target", "@target.dump", "--np", "1", "--v", "20", "--monomer-radius", "nan"], &[], &["invalid monomer-radius", "NaN"]),
        c("monomer in fast mode", &["--target", "@target.dump", "--np", "1", "--v", "20", "--monomer-radius", "3", "--fast"], &[], &["invalid monomer-radius", "reference mode only"]),
        c("output is a file", &tv(&[]), &["out"], &["--out out: exists and is not a directory"]),
        c("unknown option", &tv(&["--colour", "red"]), &[], &["'--colour'"]),
    ]);
    // The other run-length options, which clash with --steps.
    check(vec![
        ("negative duration", vec!["run", "--out", "out", "--target", "@target.dump", "--np", "3", "--v", "20", "--duration", "-1e-6"], vec![], vec!["invalid duration", "-0.000001"]),
        ("NaN duration", vec!["run", "--out", "out", "--target", "@target.dump", "--np", "3", "--v", "20", "--duration", "nan"], vec![], vec!["invalid duration", "NaN"]),
        ("absurd duration", vec!["run", "--out", "out", "--target", "@target.dump", "--np", "3", "--v", "20", "--duration", "1e3"], vec![], vec!["invalid duration", "1e3 s at dt = 5e-11 s is 2.00e13 steps"]),
        ("absurd step for the duration", vec!["run", "--out", "out", "--target", "@target.dump", "--np", "3", "--v", "20", "--duration", "1e-6", "--dt", "1e-30"], vec![], vec!["invalid duration", "1e-30"]),
        ("missing target", vec!["run", "--out", "out", "--np", "3", "--v", "20"], vec![], vec!["--target"]),
        ("step count beyond reason", vec!["run", "--out", "out", "--target", "@target.dump", "--np", "3", "--v", "20", "--steps", "2000000000"], vec![], vec!["invalid steps", "2000000000 exceeds"]),
    ]);
    let (code, _, stderr, left) = run_in_empty_dir(&["run", "--out", "out", "--steps", "20", "--target", "@target.dump", "--np", "3", "--v", "20", "--shift-x", "1e-6", "--shift-y", "-2e-6", "--threads", "1"], &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(left, vec!["out".to_string()]);
}

#[test]
fn analyze_refuses_bad_input() {
    let c = |what, args: &[&'static str], pre: &[&'static str], expected: &[&'static str]| -> Case {
        (what, [&["analyze", "--structure-dir", "s"], args].concat(), pre.to_vec(), expected.to_vec())
    };
    let both = ["--initial", "@target.dump", "--final", "@target.dump"];
    let with = |a: &[&'static str]| -> Vec<&'static str> { [&both[..], a].concat() };
    let fin = |file: &'static str| -> Vec<&'static str> { vec!["--initial", "@target.dump", "--final", file] };
    check(vec![
        c("missing final", &["--initial", "@target.dump"], &[], &["--final"]),
        c("initial does not exist", &["--initial", "nothing.dump", "--final", "@target.dump"], &[], &["nothing.dump", "cannot read"]),
        c("initial is a directory", &["--initial", "@a_directory", "--final", "@target.dump"], &[], &["a_directory", "cannot read"]),
        c("empty final", &fin("@empty.dump"), &[], &["empty.dump", "line 1: empty file"]),
        c("final truncated mid-line", &fin("@truncated_mid_line.dump"), &[], &["truncated_mid_line.dump", "line 20"]),
        c("final truncated at a line", &fin("@truncated_at_line.dump"), &[], &["truncated_at_line.dump", "(truncated file)"]),
        c("final of another box", &fin("@other_box.dump"), &[], &["final snapshot", "periodic box on axis 0 differs"]),
        c("projectile type 0", &with(&["--np-type", "0"]), &[], &["--np-type: 0"]),
        c("projectile type 300", &with(&["--np-type", "300"]), &[], &["'300'", "--np-type"]),
        c("zero probe", &with(&["--probe-radius", "0"]), &[], &["--probe-radius: 0"]),
        c("negative probe", &with(&["--probe-radius", "-3e-6"]), &[], &["--probe-radius: -0.000003"]),
        c("NaN probe", &with(&["--probe-radius", "nan"]), &[], &["--probe-radius: NaN"]),
        c("probe wider than the box", &with(&["--probe-radius", "1", "--voxel", "0.1"]), &[], &["--probe-radius: 1 m exceeds the lateral box edge"]),
        c("voxel out of proportion", &with(&["--voxel", "1e-12"]), &[], &["--voxel: 0.000000000001"]),
        c("zero ejecta cut", &with(&["--ejecta-cut", "0"]), &[], &["--ejecta-cut: 0"]),
        c("infinite ejecta cut", &with(&["--ejecta-cut", "inf"]), &[], &["--ejecta-cut: inf"]),
        c("negative radius depth", &with(&["--radius-depth", "-1e-6"]), &[], &["--radius-depth: -0.000001"]),
        c("negative grain radius", &with(&["--grain-radius", "-1"]), &[], &["--grain-radius: -1"]),
        c("zero grain mass", &with(&["--grain-mass", "0"]), &[], &["--grain-mass: 0"]),
        c("negative impact energy", &with(&["--impact-energy", "-1e-9"]), &[], &["--impact-energy: -0.000000001"]),
        c("impact axis outside the box", &with(&["--impact-x", "1"]), &[], &["--impact-x: 1 m is outside the initial box"]),
        c("impact axis below the box", &with(&["--impact-y", "-1e-6"]), &[], &["--impact-y: -0.000001 m is outside"]),
        c("NaN impact axis", &with(&["--impact-y", "nan"]), &[], &["--impact-y: NaN is not a finite number"]),
        ("structure directory is a file", [&["analyze", "--structure-dir", "f"], &both[..]].concat(), vec!["f"], vec!["--structure-dir f: exists and is not a directory"]),
        c("unknown option", &with(&["--colour", "red"]), &[], &["'--colour'"]),
    ]);
    let (code, stdout, stderr, left) = run_in_empty_dir(&[&["analyze", "--structure-dir", "s"], &with(&["--np-type", "2", "--probe-radius", "3e-6", "--impact-x", "6e-6", "--json"])[..]].concat(), &[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("\"crater\""));
    assert_eq!(left, vec!["s".to_string()]);
}

#[test]
fn top_level_refuses_bad_input() {
    check(vec![
        ("no subcommand", vec![], vec![], vec!["subcommand"]),
        ("unknown subcommand", vec!["explode"], vec![], vec!["'explode'"]),
        ("version with an unknown option", vec!["version", "--yaml"], vec![], vec!["'--yaml'"]),
    ]);
}

/// The fixtures are what the cases say they are.
#[test]
fn fixtures_are_as_described() {
    let f = fixtures();
    let good = read_dump(Path::new(&f.path("target.dump"))).unwrap();
    assert!(good.len() > 30);
    let stacked: Snapshot = read_dump(Path::new(&f.path("stacked.dump"))).unwrap();
    assert_eq!(stacked.pos[0], stacked.pos[1]);
    assert!(read_dump(&PathBuf::from(f.path("truncated_mid_line.dump"))).is_err());
}
