//! `sweep export` / `sweep import`: a sweep rebuilt from its archive on another "machine" (a
//! fresh directory) is the same sweep — the same report files byte for byte, the same archive,
//! the finished jobs never run again, the unfinished ones run — and bad archives are refused with
//! exit 2, one line naming the line, and no database left behind.

use crate::util::*;
use orchestrator::archive::files;
use orchestrator::identity::sha256_hex;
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

/// `sweep report` of the study into `rep/`, with relative paths.
const REPORT: [&str; 8] = ["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"];

/// The study, reported: its archive folder.
fn reported() -> (Study, std::path::PathBuf) {
    let study = study();
    sweep_ok(&study, study.dir.path(), &REPORT);
    let folder = study.dir.path().join("rep").join("archive");
    (study, folder)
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

/// The part files of an archive folder (`jobs/<hash>.jsonl.gz`), sorted.
fn part_files(folder: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(folder.join(files::PARTS))
        .unwrap()
        .map(|e| format!("{}/{}", files::PARTS, e.unwrap().file_name().to_string_lossy()))
        .collect();
    names.sort();
    names
}

/// `sweep import <archive>` in `dir` is refused: exit 2, one line naming the archive and holding
/// `expected`, no database written.
fn import_refused(study: &Study, dir: &Path, archive: &str, what: &str, expected: &str) {
    let mut c = study.sweep(&["import", archive, "--db", "res/x.sqlite"]);
    c.current_dir(dir);
    let out = output(c, Duration::from_secs(30));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line: {err}");
    assert!(err.contains(expected) && err.contains(archive), "{what}: expected {expected:?} in {err}");
    assert!(!dir.join("res").exists(), "{what}: nothing written");
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

#[test]
fn a_sweep_rebuilt_from_its_archive_is_the_same_sweep() {
    let study = study();
    let here = study.dir.path();
    let status = study.status();
    assert_eq!((status["done"].as_i64(), status["failed"].as_i64()), (Some(5), Some(3)), "{status}");
    // The report on the original database, with relative paths so that the text is comparable.
    sweep_ok(&study, here, &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    let folder = here.join("rep").join("archive");
    let exported = sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "-"]);
    let from_folder = files::read(&folder).expect("the report's archive folder reads back");
    assert_eq!(from_folder.to_jsonl(), exported, "sweep export = the records of the report's archive folder");
    assert_eq!(exported.lines().count(), 1 + 1 + 8, "sweep, target, 8 jobs");
    let index = std::fs::read_to_string(folder.join(files::INDEX)).unwrap();
    assert_eq!(index.matches("\"record\":\"part\"").count(), 5, "a part per finished job: {index}");
    assert_eq!(part_files(&folder).len(), 5);
    assert!(!here.join("rep").join("archive.jsonl").exists());

    // Another machine: only the archive folder.
    let other = tempfile::tempdir().unwrap();
    copy_dir(&folder, &other.path().join("archive"));
    let said = sweep_ok(&study, other.path(), &["import", "archive", "--db", "res/study.sqlite"]);
    assert!(said.contains("8 jobs, 5 finished results added, 3 failed, 0 pending"), "{said}");
    sweep_ok(&study, other.path(), &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    let mut names: Vec<String> = ["REPORT.md", "results.csv", "fits.csv", "spectrum_fits.csv", "comparison.csv", "two_grain.csv", "archive/index.jsonl"]
        .map(String::from)
        .to_vec();
    names.extend(part_files(&folder).into_iter().map(|p| format!("archive/{p}")));
    assert_eq!(part_files(&other.path().join("rep").join("archive")), part_files(&folder), "the same parts");
    for name in names {
        let (a, b) = (read(&here.join("rep").join(&name)), read(&other.path().join("rep").join(&name)));
        assert!(a == b, "{name} differs after the round trip:\n{}\n---\n{}", String::from_utf8_lossy(&a), String::from_utf8_lossy(&b));
    }

    // The single-file forms import to the same sweep: plain (and an older report's
    // archive.jsonl), and gzipped.
    sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "exp/study.jsonl.gz"]);
    let gz = read(&here.join("exp").join("study.jsonl.gz"));
    assert!(files::is_gzip(&gz) && files::gunzip(&gz).unwrap() == exported, "export --out *.gz is the export gzipped");
    for (name, bytes) in [("a.jsonl.gz", gz), ("a.jsonl", exported.clone().into_bytes())] {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(name), bytes).unwrap();
        let said = sweep_ok(&study, dir.path(), &["import", name, "--db", "x.sqlite"]);
        assert!(said.contains("8 jobs, 5 finished results added, 3 failed, 0 pending"), "{name}: {said}");
        let again = sweep_ok(&study, dir.path(), &["export", "--db", "x.sqlite", "--out", "-"]);
        assert_eq!(again, exported, "{name}: import → export is the identity");
    }

    // Importing again changes nothing; the stored results stay as they are.
    let again = sweep_ok(&study, other.path(), &["import", "archive", "--db", "res/study.sqlite"]);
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

/// `sweep run --archive DIR` keeps DIR the sweep's archive as jobs finish — the records `sweep
/// export` writes, the same folder `sweep report` would write — and refuses (exit 2, one line, no
/// database created) to start a sweep afresh over an archive that holds finished jobs.
#[test]
fn a_run_keeps_its_archive_folder_as_jobs_finish() {
    let text = spec_text("arch", &[25.0, 100.0, 150.0], &[5, 20], 100, 50, "");
    let mut study = Study::new(&text);
    study.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "20");
    let here = study.dir.path();
    assert_eq!(study.run(&["--archive", "kept/archive"]).status.code(), Some(1), "the N_p = 20 jobs fail");
    let folder = here.join("kept").join("archive");
    let exported = sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "-"]);
    assert_eq!(files::read(&folder).expect("the folder reads back").to_jsonl(), exported, "the folder holds the sweep's records");
    assert_eq!(part_files(&folder).len(), 3, "a part per finished job");
    sweep_ok(&study, here, &REPORT);
    for p in part_files(&folder) {
        assert_eq!(read(&folder.join(&p)), read(&here.join("rep").join("archive").join(&p)), "{p}: as the report writes it");
    }

    // The same study started afresh elsewhere over that folder: refused before any database.
    let mut fresh = Study::new(&text);
    let arch = folder.display().to_string();
    let out = fresh.run(&["--archive", &arch]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("holds 3 finished jobs of sweep arch") && err.contains("`sweep import"), "{err}");
    assert!(!fresh.db.exists() && !fresh.db.parent().unwrap().exists(), "no database written");
    // Imported first, it goes on and keeps the folder.
    let db = fresh.db.display().to_string();
    std::fs::create_dir_all(fresh.db.parent().unwrap()).unwrap();
    sweep_ok(&fresh, fresh.dir.path(), &["import", &arch, "--db", &db]);
    fresh.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "20");
    assert_eq!(fresh.run(&["--archive", &arch]).status.code(), Some(1));
    assert!(fresh.ledger().done_counts().is_empty(), "nothing ran again");
    let records = |t: &str| t.lines().skip(1).map(String::from).collect::<Vec<_>>();
    assert_eq!(records(&files::read(&folder).unwrap().to_jsonl()), records(&exported), "the same targets and jobs (the study file's path is the new one's)");
}

/// A target rebuilt on the new machine must be the one the archive's finished jobs used: with
/// another description (here the fake engine's mean coordination 2.9 instead of 2.75) its jobs
/// fail with one message naming the field, nothing runs on it, the new build is set aside and the
/// recorded description kept; the same build as before runs them.
#[test]
fn a_target_rebuilt_differently_fails_its_jobs() {
    let (study, folder) = reported();
    let other = tempfile::tempdir().unwrap();
    copy_dir(&folder, &other.path().join("archive"));
    sweep_ok(&study, other.path(), &["import", "archive", "--db", "res/study.sqlite"]);
    let mut rerun = Study::new(&std::fs::read_to_string(&study.spec).unwrap());
    rerun.db = other.path().join("res").join("study.sqlite");
    rerun.unset("FAKE_IMPACT_FAIL_ALWAYS_NP").set("FAKE_IMPACT_TARGET_COORDINATION", "2.9");
    let recorded = rerun.query_i64("SELECT info_json, 0 FROM targets");
    let out = rerun.run(&["--retry-failed"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("rebuilt differently from the target its earlier jobs used (mean_coordination 2.75 → 2.9"), "{err}");
    assert!(rerun.ledger().done_counts().is_empty(), "nothing ran on the other bed");
    assert_eq!(rerun.status()["failed"], 3);
    assert_eq!(rerun.query_i64("SELECT info_json, 0 FROM targets"), recorded, "the recorded description is kept");
    let cache = other.path().join("res").join("cache").join("targets");
    let names: Vec<String> = std::fs::read_dir(&cache).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().any(|n| n.ends_with(".mismatch.dump")) && !names.iter().any(|n| n.ends_with(".dump") && !n.contains(".mismatch") && !n.contains("partial")), "{names:?}");
    rerun.unset("FAKE_IMPACT_TARGET_COORDINATION");
    let out = rerun.run(&["--retry-failed"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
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
        import_refused(&study, dir.path(), "a.jsonl", what, &expected);
    }

    // An archive folder: each part is checked against the index, and the error names the part.
    sweep_ok(&study, here, &["report", "--db", "res/study.sqlite", "--out", "rep", "--no-plot", "--two-grain", "stored"]);
    let folder = here.join("rep").join("archive");
    let index = std::fs::read_to_string(folder.join(files::INDEX)).unwrap();
    let part = part_files(&folder)[0].clone();
    let part_text = files::gunzip(&read(&folder.join(&part))).unwrap();
    let mut bad_result: serde_json::Value = serde_json::from_str(part_text.trim_end()).unwrap();
    bad_result["result"]["result"]["crater"]["volume_m3"] = serde_json::json!("big");
    let bad_result = bad_result.to_string() + "\n";
    let resealed = index.replace(&sha256_hex(part_text.as_bytes()), &sha256_hex(bad_result.as_bytes()));
    type Change<'a> = Box<dyn Fn(&Path) + 'a>;
    let folder_cases: Vec<(&str, Change, String)> = vec![
        ("a part edited", Box::new(|d: &Path| std::fs::write(d.join(&part), files::gzip("{}\n")).unwrap()), format!("part {part}: its content is not the one")),
        ("a part missing", Box::new(|d: &Path| std::fs::remove_file(d.join(&part)).unwrap()), format!("part {part}: cannot read it")),
        ("a part not gzipped", Box::new(|d: &Path| std::fs::write(d.join(&part), "plain").unwrap()), "not a readable gzip file".into()),
        (
            "a part outside the folder",
            Box::new(|d: &Path| std::fs::write(d.join(files::INDEX), index.replace(&part, "../../etc/passwd")).unwrap()),
            "not a part name".into(),
        ),
        (
            "a bad result, resealed",
            Box::new(|d: &Path| {
                std::fs::write(d.join(&part), files::gzip(&bad_result)).unwrap();
                std::fs::write(d.join(files::INDEX), &resealed).unwrap();
            }),
            format!("{part} line 1: job"),
        ),
    ];
    for (what, change, expected) in folder_cases {
        let dir = tempfile::tempdir().unwrap();
        copy_dir(&folder, &dir.path().join("archive"));
        change(&dir.path().join("archive"));
        import_refused(&study, dir.path(), "archive", what, &expected);
    }
    // A part record has no meaning in a single file.
    let part_line = index.lines().find(|l| l.contains("\"record\":\"part\"")).unwrap();
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("a.jsonl"), format!("{}\n{}\n{part_line}\n", lines[0], lines[1])).unwrap();
    import_refused(&study, dir.path(), "a.jsonl", "a part record in a single file", "line 3: part");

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
    let kept = ["archive/index.jsonl", "REPORT.md"];
    let before: Vec<Vec<u8>> = kept.iter().map(|n| read(&rep.join(n))).collect();
    let parts_before = part_files(&rep.join("archive"));
    // The same study started afresh elsewhere, where N_p = 5 fails too: nothing done.
    let mut fresh = Study::new(&std::fs::read_to_string(&study.spec).unwrap());
    fresh.set("FAKE_IMPACT_FAIL_ALWAYS_NP", "5,20");
    assert_eq!(fresh.run(&[]).status.code(), Some(1));
    let (db, out) = (fresh.db.display().to_string(), rep.display().to_string());
    let refused = |what: &str| {
        let o = output(fresh.sweep(&["report", "--db", &db, "--out", &out, "--no-plot", "--two-grain", "stored"]), Duration::from_secs(60));
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{what}: {err}");
        assert!(err.contains("holds 5 finished jobs of sweep arch that") && err.contains("`sweep import"), "{what}: {err}");
    };
    refused("the folder");
    let after: Vec<Vec<u8>> = kept.iter().map(|n| read(&rep.join(n))).collect();
    assert!(before == after && part_files(&rep.join("archive")) == parts_before, "the report directory is as it was");

    // An older report's single file is guarded the same way, and replaced by the folder once
    // its work is imported.
    let exported = sweep_ok(&study, here, &["export", "--db", "res/study.sqlite", "--out", "-"]);
    std::fs::rename(rep.join("archive"), here.join("folder-aside")).unwrap();
    std::fs::write(rep.join("archive.jsonl"), &exported).unwrap();
    refused("archive.jsonl");
    assert_eq!(read(&rep.join("archive.jsonl")), exported.as_bytes(), "archive.jsonl is as it was");
    let archive = rep.join("archive.jsonl").display().to_string();
    let said = sweep_ok(&fresh, fresh.dir.path(), &["import", &archive, "--db", &db]);
    assert!(said.contains("5 finished results added"), "{said}");
    let o = output(fresh.sweep(&["report", "--db", &db, "--out", &out, "--no-plot", "--two-grain", "stored"]), Duration::from_secs(60));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("is replaced by"), "{err}");
    assert!(!rep.join("archive.jsonl").exists(), "the single file is gone");
    assert_eq!(read(&rep.join(kept[0])), before[0], "the same finished work, so the same archive");
    assert_eq!(part_files(&rep.join("archive")), parts_before);
    for p in &parts_before {
        assert_eq!(read(&rep.join("archive").join(p)), read(&here.join("folder-aside").join(p)), "{p}: the same bytes");
    }
}

/// A study file that drops some finished jobs (here one speed of the grid; in the paper study,
/// new engine arguments for its fast runs) keeps them in the database but not in the sweep: the
/// report is no loss of work, so it replaces the archive, says on stderr how many it left out,
/// and the new archive holds the others.
#[test]
fn a_report_replaces_an_archive_whose_jobs_the_study_dropped() {
    let (study, folder) = reported();
    let (here, report) = (study.dir.path(), REPORT);
    let finished = || files::read(&folder).unwrap().finished().count();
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
    assert_eq!(part_files(&folder).len(), 4, "its part is removed");
}

/// A report killed while writing the archive folder loses nothing and blocks nothing: before the
/// index, parts without it are no archive (the next report writes it), and a part or temporary
/// file that no index names is removed by the next write.
#[test]
fn an_archive_folder_interrupted_before_its_index_is_rewritten() {
    let (study, folder) = reported();
    let (here, report) = (study.dir.path(), REPORT);
    let index = read(&folder.join(files::INDEX));
    let parts = part_files(&folder);
    std::fs::remove_file(folder.join(files::INDEX)).unwrap();
    let stray = files::part_name(&"ab".repeat(32));
    std::fs::write(folder.join(&stray), b"half a part").unwrap();
    std::fs::write(folder.join(files::PARTS).join(".x.jsonl.gz.tmp-1"), b"half").unwrap();
    sweep_ok(&study, here, &report);
    assert_eq!(read(&folder.join(files::INDEX)), index, "the same index");
    assert_eq!(part_files(&folder), parts, "the stray part and the temporary file are gone");
}
