//! Property tests of the study-file parser `Spec::from_toml` (issue 8): on arbitrary text, on
//! TOML built from the study's own keys and hostile values, and on a valid study with random
//! edits, it never panics; every refusal is one line that names the file; and every accepted
//! study is a usable grid (positive finite speeds and lengths, impacts within the impact points,
//! shifts inside the box).

use orchestrator::spec::Spec;
use proptest::prelude::*;
use std::path::Path;

const GOOD: &str = r#"name = "p"
description = "property test"
[target]
side_m = 20e-6
height_m = 20e-6
filling = 0.36
seed = 1
extra_args = []
[run]
dt_s = 5e-11
steps = 1000
checkpoint_every = 100
seed = 1
threads_per_job = 1
max_attempts = 3
[grid]
v_m_s = [10, 20, 40]
np = [1, 2, 4]
impacts = 1
shifts_m = [[0.0, 0.0], [1e-6, 0.0], [0.0, -1e-6]]
[[cells]]
np = [2]
v_m_s = [20]
impacts = 3
spectrum = true
[fit]
np_split = 100
bootstrap = 200
seed = 2017
"#;

const SECTIONS: &[&str] = &["[target]", "[run]", "[grid]", "[[cells]]", "[fit]", "[slurm]", "[plots]", "[run.extra]", "[[grid]]", "["];

const KEYS: &[&str] = &[
    "name", "description", "side_m", "height_m", "filling", "seed", "extra_args", "dt_s", "steps", "duration_s", "checkpoint_every",
    "threads_per_job", "threads_flag", "max_attempts", "v_m_s", "np", "impacts", "shifts_m", "spectrum", "np_split", "bootstrap", "speed_floor_m_s",
    "partition", "account", "time_limit_s", "max_running", "sbatch_args", "signal_before_s", "max_array_size", "shared_dir", "poll_s",
    "lost_after_s", "colour", "target.side_m", "\"v_m_s\"", "",
];

/// Values a user (or a broken editor) could put after `key =`.
fn value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        any::<i64>().prop_map(|x| x.to_string()),
        (0..2000u32).prop_map(|x| x.to_string()),
        any::<f64>().prop_map(|x| format!("{x:e}")),
        (-1e3..1e3f64).prop_map(|x| format!("{x}")),
        proptest::sample::select(&[
            "nan", "+nan", "-nan", "inf", "-inf", "0", "-0.0", "1e308", "1e-320", "5e-11", "9223372036854775807", "-9223372036854775808",
            "18446744073709551616", "true", "false", "\"\"", "\"x\"", "\"a/b\"", "\"--threads\"", "\"-\"", "\"\\n\"", "\"é\"", "1979-05-27",
            "'lit'", "\"\"\"multi\nline\"\"\"", "{}", "{ a = 1 }", "[]", "[[]]", "0x10", "1_000", "+1", ".5", "5.", "1e", "\"unterminated",
        ])
        .prop_map(str::to_string),
    ];
    prop_oneof![
        3 => scalar.clone(),
        1 => proptest::collection::vec(scalar.clone(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => proptest::collection::vec(proptest::collection::vec(scalar, 0..3), 0..4)
            .prop_map(|v| format!("[{}]", v.iter().map(|x| format!("[{}]", x.join(", "))).collect::<Vec<_>>().join(", "))),
    ]
}

fn line() -> impl Strategy<Value = String> {
    prop_oneof![
        1 => proptest::sample::select(SECTIONS).prop_map(str::to_string),
        4 => (proptest::sample::select(KEYS), value()).prop_map(|(k, v)| format!("{k} = {v}")),
        1 => any::<String>(),
        1 => Just(String::new()),
    ]
}

/// The parser's contract for any text.
fn check(text: &str) -> Result<(), TestCaseError> {
    match Spec::from_toml(Path::new("p.toml"), text) {
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(!msg.contains('\n') && !msg.contains('\r'), "error on several lines: {msg:?}");
            prop_assert!(msg.starts_with("p.toml: "), "error does not name the file: {msg:?}");
        }
        Ok(spec) => {
            prop_assert!(!spec.cells.is_empty());
            prop_assert!(spec.target.side_m.is_finite() && spec.target.side_m > 0.0);
            prop_assert!(spec.target.height_m.is_finite() && spec.target.height_m > 0.0);
            prop_assert!(spec.target.filling > 0.0 && spec.target.filling < 0.74);
            prop_assert!(spec.run.dt_s.is_finite() && spec.run.dt_s > 0.0);
            prop_assert!(spec.run.steps >= 1 && spec.run.checkpoint_every >= 1 && spec.run.max_attempts >= 1 && spec.run.threads_per_job >= 1);
            for c in &spec.cells {
                prop_assert!(c.np >= 1 && c.v_m_s.is_finite() && c.v_m_s > 0.0, "{c:?}");
                prop_assert!(c.impacts >= 1 && c.impacts as usize <= spec.shifts_m.len(), "{c:?}");
            }
            prop_assert!(spec.fit.speed_floor_m_s.is_finite() && spec.fit.speed_floor_m_s > 0.0, "{:?}", spec.fit);
            let impacts = spec.impacts();
            prop_assert_eq!(impacts.len(), spec.cells.iter().map(|c| c.impacts as usize).sum::<usize>());
            for i in &impacts {
                prop_assert!(i.shift_m.iter().all(|s| s.is_finite() && s.abs() < spec.target.side_m / 2.0), "{i:?}");
            }
        }
    }
    Ok(())
}

#[test]
fn the_base_study_is_valid() {
    let spec = Spec::from_toml(Path::new("p.toml"), GOOD).unwrap();
    assert_eq!(spec.cells.len(), 9);
    assert_eq!(spec.impacts().len(), 11);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 1000, ..ProptestConfig::default() })]

    #[test]
    fn never_panics_on_arbitrary_text(text in any::<String>()) {
        check(&text)?;
    }

    #[test]
    fn never_panics_on_toml_made_of_study_keys(lines in proptest::collection::vec(line(), 0..30)) {
        check(&lines.join("\n"))?;
    }

    /// A valid study with up to four lines replaced, inserted or removed: most cases reach the
    /// value checks rather than the TOML syntax.
    #[test]
    fn never_panics_on_edited_studies(edits in proptest::collection::vec((0..3u8, any::<usize>(), line()), 1..5)) {
        let mut lines: Vec<String> = GOOD.lines().map(str::to_string).collect();
        for (kind, at, new) in edits {
            let k = at % (lines.len() + 1);
            match kind {
                0 if k < lines.len() => {
                    // Keep the key, change the value.
                    let key = lines[k].split('=').next().unwrap_or("").trim().to_string();
                    let value = new.split_once('=').map_or(new.clone(), |(_, v)| v.trim().to_string());
                    lines[k] = if key.starts_with('[') { new } else { format!("{key} = {value}") };
                }
                1 => lines.insert(k, new),
                _ if k < lines.len() => {
                    lines.remove(k);
                }
                _ => {}
            }
        }
        check(&lines.join("\n"))?;
    }
}
