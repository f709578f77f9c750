//! The study runner when shared or left alone: shards merged into the one-machine tables, merge
//! refusing missing and duplicated runs, the folder lock, SIGINT, a cut-off journal line, and
//! input that cannot work refused fast with one line naming the file and the key.

mod common;
use common::*;
use std::path::Path;
use std::process::Output;



const STUDY: &str = "description = \"runner\"\nseed = 11\nlevels = [0.0, 0.08, 0.16]\nrealisations = 3\ncracks = [3, 5]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n";



fn study(s: &Path, out: &Path, extra: &[&str]) -> Output {
    brittle().arg("study").arg(s).arg("--out").arg(out).args(extra).output().unwrap()
}

fn refused(o: &Output, file: &str, key: &str) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(file) && err.contains(key), "names {file} and {key}: {err}");
    err
}

#[test]
fn shards_merge_into_the_one_machine_tables() {
    let d = tmp("runner", "shards");
    let s = write(&d, "s.toml", STUDY);
    let (one, sh) = (d.join("one"), d.join("sharded"));
    assert!(study(&s, &one, &[]).status.success());
    // (1 + 3 + 3) × 2 = 14 runs over 4 shards; every run in exactly one.
    let mut ids = Vec::new();
    for k in 1..=4 {
        let o = study(&s, &sh, &["--shard", &format!("{k}/4")]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let j = std::fs::read_to_string(sh.join(format!("journal-shard-{k}-of-4.jsonl"))).unwrap();
        ids.extend(j.lines().map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap()["id"].as_str().unwrap().to_string()));
    }
    let unique: std::collections::HashSet<_> = ids.iter().collect();
    assert_eq!((ids.len(), unique.len()), (14, 14));
    assert!(!sh.join("summary.csv").exists(), "a shard writes no tables");
    // Merge before the last shard ran: refused, naming it.
    std::fs::rename(sh.join("shard-4-of-4.json"), d.join("moved.json")).unwrap();
    refused(&brittle().arg("merge").arg(&sh).output().unwrap(), "sharded", "shard 4 of 4 has not run");
    std::fs::rename(d.join("moved.json"), sh.join("shard-4-of-4.json")).unwrap();
    let o = brittle().arg("merge").arg(&sh).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for t in ["runs.csv", "summary.csv", "level-tests.csv"] {
        assert_eq!(csv_without_wall(&sh.join(t)), csv_without_wall(&one.join(t)), "{t}");
    }
    // A run duplicated into a second shard journal: refused, naming the run and both journals.
    let first = std::fs::read_to_string(sh.join("journal-shard-1-of-4.jsonl")).unwrap().lines().next().unwrap().to_string();
    let mut j2 = std::fs::read_to_string(sh.join("journal-shard-2-of-4.jsonl")).unwrap();
    j2.push_str(&first);
    j2.push('\n');
    std::fs::write(sh.join("journal-shard-2-of-4.jsonl"), j2).unwrap();
    let err = refused(&brittle().arg("merge").arg(&sh).output().unwrap(), "sharded", "is in two shard journals");
    assert!(err.contains("journal-shard-1-of-4.jsonl") && err.contains("journal-shard-2-of-4.jsonl"), "{err}");
}

#[test]
fn a_locked_folder_is_refused_naming_the_holder() {
    let d = tmp("runner", "lock");
    let s = write(&d, "s.toml", STUDY);
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // Hold the folder's lock as another brittle would.
    let lock = std::fs::OpenOptions::new().create(true).truncate(true).write(true).open(out.join(".brittle.lock")).unwrap();
    lock.try_lock().unwrap();
    std::fs::write(out.join(".brittle.lock"), "4242\n").unwrap();
    refused(&study(&s, &out, &[]), "out", "another brittle (pid 4242)");
    assert!(!out.join("journal.jsonl").exists(), "nothing written");
    drop(lock);
    assert!(study(&s, &out, &[]).status.success(), "free again once the holder is gone");
}

#[test]
fn sigint_leaves_a_clean_journal_and_says_how_to_resume() {
    let d = tmp("runner", "sigint");
    let s = write(&d, "s.toml", &STUDY.replace("realisations = 3", "realisations = 30").replace("nx = 10", "nx = 16"));
    let out = d.join("out");
    // SIGINT right after the second run is in the journal (the test hook raises it at that known
    // point instead of racing a poll).
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&out).arg("--threads").arg("1").env("BRITTLE_TEST_SIGINT_AFTER_RUNS", "2").output().unwrap();
    let journal = out.join("journal.jsonl");
    assert_eq!(o.status.code(), Some(130));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("interrupted: 2 of 122 runs done") && err.contains("rerun the same command to resume"), "{err}");
    let text = std::fs::read_to_string(&journal).unwrap();
    assert!(text.ends_with('\n') && text.lines().all(|l| serde_json::from_str::<serde_json::Value>(l).is_ok()), "every journal line whole");
}

#[test]
fn a_cut_off_journal_line_is_repaired_with_a_warning() {
    let d = tmp("runner", "torn");
    let s = write(&d, "s.toml", STUDY);
    let (full, torn) = (d.join("full"), d.join("torn"));
    assert!(study(&s, &full, &[]).status.success());
    std::fs::create_dir_all(&torn).unwrap();
    let text = std::fs::read_to_string(full.join("journal.jsonl")).unwrap();
    std::fs::write(torn.join("journal.jsonl"), &text[..text.len() - 40]).unwrap();
    let o = study(&s, &torn, &[]);
    assert!(o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("the last line was cut off"));
    let again = std::fs::read_to_string(torn.join("journal.jsonl")).unwrap();
    assert_eq!(again.lines().count(), 14, "the cut-off run redone once, on a line of its own");
    assert_eq!(csv_without_wall(&torn.join("summary.csv")), csv_without_wall(&full.join("summary.csv")));
    // Any other unreadable line is refused, naming it.
    std::fs::write(torn.join("journal.jsonl"), format!("garbage\n{again}")).unwrap();
    refused(&study(&s, &torn, &[]), "journal.jsonl", "line 1");
}

#[test]
fn input_that_cannot_work_is_refused_fast() {
    let d = tmp("runner", "refuse");
    let s = write(&d, "s.toml", STUDY);
    let big = write(&d, "big.toml", "lattice = \"square\"\nnx = 2000000\n");
    refused(&brittle().arg("run").arg(&big).output().unwrap(), "big.toml", "nx: 2000000 across makes about");
    let huge = write(&d, "huge.toml", &STUDY.replace("realisations = 3", "realisations = 4000000000"));
    refused(&brittle().arg("check").arg(&huge).output().unwrap(), "huge.toml", "realisations: the plan has 16000000002 runs");
    refused(&brittle().arg("run").arg(&s).output().unwrap(), "s.toml", "this is a study file");
    let scene = write(&d, "scene.toml", "lattice = \"honeycomb\"\nnx = 10\n");
    refused(&study(&scene, &d.join("o"), &[]), "scene.toml", "this is a scene file");
    let kind = write(&d, "kind.toml", "kind = \"hamer\"\n");
    refused(&study(&kind, &d.join("o"), &[]), "kind.toml", "kind: \"hamer\" is not one of accuracy, hammer");
    let neg = write(&d, "neg.toml", &STUDY.replace("realisations = 3", "realisations = -3"));
    refused(&study(&neg, &d.join("o"), &[]), "neg.toml", "realisations: invalid value");
    let owned = write(&d, "owned.toml", &format!("{STUDY}perturbation = 0.1\n"));
    refused(&study(&owned, &d.join("o"), &[]), "owned.toml", "scene.perturbation: is set for every run by the study's levels");
    let o = study(&s, &d.join("o"), &["--threads", "0"]);
    refused(&o, "--threads", "must be at least 1");
}
