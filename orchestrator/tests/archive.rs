//! `sweep export` / `sweep import`: a sweep rebuilt from its archive on another "machine" (a
//! fresh directory) is the same sweep — the same report files byte for byte, the same archive,
//! the finished jobs never run again, the unfinished ones run — and bad archives are refused with
//! exit 2, one line naming the line, and no database left behind.

use crate::util::*;
use std::path::Path;
use std::time::Duration;

/// Three speeds × two sizes and a spectrum cell; N_p = 20 always fails (a job that is not done).
fn study() -> Study {
    let text = spec_text("arch", &[25.0, 100.0, 150.0], &[5, 20], 100, 50, "[[cells]]\nnp = [5]\nv_m_s = [150.0]\nimpacts = 3\nspectrum = true\n");
    let mut study = Study::new(&text);
    study.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "20");
    let out = study.run(&[]);
    assert_eq!(out.status.code(), Some(1), "the N_p = 20 jobs fail: {}", String::from_utf8_lossy(&out.stderr));
    study
}

fn sweep_ok(study: &Study, dir: &Path, args: &[&str]) -> String {
    let mut c = study.sweep(args);
    c.current_dir(dir);
    let out = output(c, Duration::from_secs(120));
    assert!(out.status.success(), "sweep {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("utf-8")
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn a_sweep_rebuilt_from_its_archive_is_the_same_sweep() {
    let study = study();
    let here = study.dir.path();
    let status = study.status();
    assert_eq!((status["done"].as_i64(), status["failed"].as_i64()), (Some(5), Some(3)), "{status}");
    // The report on the original database, with relative paths so that the text is comparable.
    sweep_ok(&study, here, &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    let archive = here.join("rep").join("archive.jsonl");
    let exported = sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "-"]);
    assert_eq!(exported.as_bytes(), read(&archive), "sweep export = archive.jsonl of the report");
    assert_eq!(exported.lines().count(), 1 + 1 + 8, "sweep, target, 8 jobs");

    // Another machine: only the archive.
    let other = tempfile::tempdir().unwrap();
    std::fs::copy(&archive, other.path().join("archive.jsonl")).unwrap();
    let said = sweep_ok(&study, other.path(), &["import", "archive.jsonl", "--db", "res/study.sqlite"]);
    assert!(said.contains("8 jobs, 5 finished results added, 3 failed, 0 pending"), "{said}");
    sweep_ok(&study, other.path(), &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    for name in ["REPORT.md", "results.csv", "fits.csv", "spectrum_fits.csv", "comparison.csv", "two_grain.csv", "archive.jsonl"] {
        let (a, b) = (read(&here.join("rep").join(name)), read(&other.path().join("rep").join(name)));
        assert!(a == b, "{name} differs after the round trip:\n{}\n---\n{}", String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
    }

    // Importing again changes nothing; the stored results stay as they are.
    let again = sweep_ok(&study, other.path(), &["import", "archive.jsonl", "--db", "res/study.sqlite"]);
    assert!(again.contains("0 finished results added, 5 already there (kept)"), "{again}");
    let reexported = sweep_ok(&study, other.path(), &["export", "--db", "res/study.sqlite", "--out", "-"]);
    assert_eq!(reexported, exported, "export → import → export is the identity");

    // `sweep run` on the rebuilt database runs only what was not finished: the failed jobs stay
    // failed as they were, and run again (now without the injected failure) when asked to.
    let mut rerun = Study::new(&std::fs::read_to_string(&study.spec).unwrap());
    rerun.db = other.path().join("res").join("study.sqlite");
    let out = rerun.run(&[]);
    assert_eq!(out.status.code(), Some(1), "the failed jobs stay failed: {}", String::from_utf8_lossy(&out.stderr));
    assert!(rerun.ledger().done_counts().is_empty(), "nothing ran");
    let out = rerun.run(&["--retry-failed"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let ran = rerun.ledger().done_counts();
    assert_eq!(ran.len(), 3, "only the 3 failed jobs run: {ran:?}");
    let finished: Vec<String> = exported
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|r| r["record"] == "job" && !r["result"].is_null())
        .map(|r| r["hash"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(finished.len(), 5);
    assert!(finished.iter().all(|h| !ran.contains_key(h)), "no finished job ran again");
    assert_eq!(rerun.status()["done"], 8);
}

#[test]
fn bad_archives_are_refused_with_one_line_and_no_database() {
    let study = study();
    let here = study.dir.path();
    let text = sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "-"]);
    let lines: Vec<&str> = text.lines().collect();
    let job_line = lines.iter().position(|l| l.contains("\"record\":\"job\"") && l.contains("\"result\":{")).unwrap();
    let with = |i: usize, new: String| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[i] = new;
        l.join("\n") + "\n"
    };
    let mut tampered: serde_json::Value = serde_json::from_str(lines[job_line]).unwrap();
    tampered["result"]["result"]["crater"]["volume_m3"] = serde_json::json!("big");
    let mut other_job: serde_json::Value = serde_json::from_str(lines[job_line]).unwrap();
    other_job["params_json"] = serde_json::json!(other_job["params_json"].as_str().unwrap().replace("\"seed\":1,\"steps\"", "\"seed\":9,\"steps\""));
    let cases = [
        ("not JSON", with(2, "{oops".into()), "line 3: not an archive record".to_string()),
        ("job first", lines[job_line].to_string() + "\n", "line 1: the first record is not the sweep".to_string()),
        ("a result without its volume", with(job_line, tampered.to_string()), format!("line {}: job", job_line + 1)),
        ("parameters that are not the hash's", with(job_line, other_job.to_string()), "the hash is not that of its parameters".to_string()),
        ("no target", lines.iter().enumerate().filter(|(i, _)| *i != 1).map(|(_, l)| format!("{l}\n")).collect(), "is not listed before it".to_string()),
        ("empty", String::new(), "empty: no sweep record".to_string()),
    ];
    for (what, archive, expected) in cases {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("a.jsonl"), &archive).unwrap();
        let mut c = study.sweep(&["import", "a.jsonl", "--db", "res/x.sqlite"]);
        c.current_dir(dir.path());
        let out = output(c, Duration::from_secs(30));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line: {err}");
        assert!(err.contains(&expected) && err.contains("a.jsonl"), "{what}: {err}");
        assert!(!dir.path().join("res").exists(), "{what}: nothing written");
    }

    // A database whose sweep of that name is of another compat version is refused and kept.
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.jsonl"), &text).unwrap();
    let mut c = study.sweep(&["import", "a.jsonl", "--db", "x.sqlite"]);
    c.current_dir(dir.path());
    assert!(output(c, Duration::from_secs(30)).status.success());
    let mut db = Study::new("");
    db.db = dir.path().join("x.sqlite");
    assert!(db.query_i64("UPDATE sweeps SET compat_version = 7 RETURNING name, compat_version").len() == 1);
    let mut c = study.sweep(&["import", "a.jsonl", "--db", "x.sqlite"]);
    c.current_dir(dir.path());
    let out = output(c, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("compat version 7, the archive of 1"), "{err}");
    assert_eq!(db.query_i64("SELECT name, compat_version FROM sweeps"), vec![("arch".to_string(), 7)], "the database is unchanged");
    assert_eq!(db.query_i64("SELECT 'results', COUNT(*) FROM results"), vec![("results".to_string(), 5)]);
}

/// `sweep report` does not overwrite an archive that holds finished jobs its database lacks (a
/// new machine where the sweep was started afresh instead of imported): exit 2, one line that
/// says to import it, the report directory as it was; after the import the report goes through.
#[test]
fn a_report_keeps_an_archive_with_work_its_database_lacks() {
    let study = study();
    let here = study.dir.path();
    sweep_ok(&study, here, &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    let rep = here.join("rep");
    let before: Vec<Vec<u8>> = ["archive.jsonl", "REPORT.md"].iter().map(|n| read(&rep.join(n))).collect();
    // The same study started afresh elsewhere, where N_p = 5 fails too: nothing done.
    let mut fresh = Study::new(&std::fs::read_to_string(&study.spec).unwrap());
    fresh.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "5,20");
    assert_eq!(fresh.run(&[]).status.code(), Some(1));
    let (db, out) = (fresh.db.display().to_string(), rep.display().to_string());
    let o = output(fresh.sweep(&["report", "--db", &db, "--out", &out, "--no-plot", "--two-grain", "stored"]), Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("holds 5 finished jobs of sweep arch that") && err.contains("`sweep import"), "{err}");
    let after: Vec<Vec<u8>> = ["archive.jsonl", "REPORT.md"].iter().map(|n| read(&rep.join(n))).collect();
    assert!(before == after, "the report directory is as it was");
    let archive = rep.join("archive.jsonl").display().to_string();
    let said = sweep_ok(&fresh, fresh.dir.path(), &["import", &archive, "--db", &db]);
    assert!(said.contains("5 finished results added"), "{said}");
    sweep_ok(&fresh, fresh.dir.path(), &["report", "--db", &db, "--out", &out, "--no-plot", "--two-grain", "stored"]);
    assert_eq!(read(&rep.join("archive.jsonl")), before[0], "the same finished work, so the same archive");
}

/// A study file that drops some finished jobs (here one speed of the grid; in the paper study,
/// new engine arguments for its fast runs) keeps them in the database but not in the sweep: the
/// report is no loss of work, so it replaces the archive, says on stderr how many it left out,
/// and the new archive holds the others.
#[test]
fn a_report_replaces_an_archive_whose_jobs_the_study_dropped() {
    use orchestrator::archive::Archive;
    let study = study();
    let here = study.dir.path();
    let report = ["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"];
    sweep_ok(&study, here, &report);
    let archive = here.join("rep").join("archive.jsonl");
    let finished = || Archive::from_jsonl(&String::from_utf8(read(&archive)).unwrap()).unwrap().finished().count();
    assert_eq!(finished(), 5);
    let text = std::fs::read_to_string(&study.spec).unwrap();
    let fewer = text.replacen("[25.0, 100.0, 150.0]", "[25.0, 150.0]", 1);
    assert_ne!(text, fewer, "the study's speeds are written as expected");
    std::fs::write(&study.spec, fewer).unwrap();
    assert_eq!(study.run(&[]).status.code(), Some(1), "N_p = 20 still fails");
    let mut c = study.sweep(&report);
    c.current_dir(here);
    let o = output(c, Duration::from_secs(120));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("1 finished jobs of the old") && err.contains("no longer in sweep arch"), "{err}");
    assert_eq!(finished(), 4, "N_p = 5 at 100 m/s left the sweep and the archive");
}
