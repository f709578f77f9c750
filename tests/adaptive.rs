//! Adaptive studies end to end: the same runs and tables on one and two threads and after an
//! interruption; a cell's first realisations are a fixed study's, bit for bit; bad `[adaptive]`
//! tables are refused with one line naming the key.

mod common;
use common::*;
use std::path::Path;
use std::process::Output;

/// A small honeycomb study whose cells close at different rounds: the difference of 0.02 and
/// of the regular grid from 0.04, to ±0.03, pilots of 6, batches of 4, at most 40 (it runs 82:
/// 22 and 18 realisations in its two crack lengths).
const ADAPTIVE: &str = r#"
seed = 7
levels = [0.0, 0.02, 0.04]
cracks = [3, 5]
[adaptive]
target = "difference"
reference_level = 0.04
half_width = 0.03
batch = 4
min_realisations = 6
max_realisations = 40
[scene]
lattice = "honeycomb"
nx = 16
"#;

fn run_study(study: &Path, out: &Path, extra: &[&str]) -> Output {
    brittle().arg("study").arg(study).arg("--out").arg(out).args(extra).output().unwrap()
}

fn ids(journal: &Path) -> Vec<String> {
    std::fs::read_to_string(journal).unwrap().lines().filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok()).map(|v| v["id"].as_str().unwrap().to_string()).collect()
}

/// The summary's rows as (level, crack, adaptive_realisations, adaptive_stopped).
fn decisions(summary: &Path) -> Vec<(String, String, String, String)> {
    let text = std::fs::read_to_string(summary).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let (l, c, n, s) = (col("level"), col("crack"), col("adaptive_realisations"), col("adaptive_stopped"));
    lines.map(|line| { let f: Vec<&str> = line.split(',').collect(); (f[l].into(), f[c].into(), f[n].into(), f[s].into()) }).collect()
}

#[test]
fn an_adaptive_study_runs_the_same_rounds_on_one_and_two_threads_and_after_a_halt() {
    let d = tmp("adaptive", "threads");
    let s = write(&d, "adaptive.toml", ADAPTIVE);
    let (one, two, cut) = (d.join("t1"), d.join("t2"), d.join("cut"));
    for (out, t) in [(&one, "1"), (&two, "2")] {
        let o = run_study(&s, out, &["--threads", t]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(csv_without_wall(&one.join("runs.csv")), csv_without_wall(&two.join("runs.csv")));
    assert_eq!(std::fs::read(one.join("summary.csv")).unwrap(), std::fs::read(two.join("summary.csv")).unwrap());
    assert_eq!(std::fs::read(one.join("level-tests.csv")).unwrap(), std::fs::read(two.join("level-tests.csv")).unwrap());
    // The rule did adapt: cells closed at different sizes, by reaching the target or the cap.
    let dec = decisions(&one.join("summary.csv"));
    let sizes: std::collections::BTreeSet<&str> = dec.iter().filter(|r| r.0 != "0.0").map(|r| r.2.as_str()).collect();
    assert!(sizes.len() >= 2, "every perturbed cell the same size: {dec:?}");
    assert!(dec.iter().all(|r| !r.3.is_empty()), "a cell without a reason to stop: {dec:?}");
    assert!(dec.iter().any(|r| r.3 == "target"), "{dec:?}");
    // Halted after 17 runs (inside the pilot's 26) and again after 20 more (inside a later
    // round), then resumed: the same runs, none twice, the same tables.
    for halt in ["17", "20"] {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(&cut).arg("--threads").arg("2").env("BRITTLE_TEST_HALT_AFTER_RUNS", halt).output().unwrap();
        assert_eq!(o.status.code(), Some(137), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = run_study(&s, &cut, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (done, full) = (ids(&cut.join("journal.jsonl")), ids(&one.join("journal.jsonl")));
    let unique: std::collections::HashSet<&String> = done.iter().collect();
    assert_eq!(unique.len(), done.len(), "a run was done twice");
    assert_eq!(unique, full.iter().collect(), "the resumed study ran other runs");
    assert_eq!(csv_without_wall(&one.join("runs.csv")), csv_without_wall(&cut.join("runs.csv")));
    assert_eq!(std::fs::read(one.join("summary.csv")).unwrap(), std::fs::read(cut.join("summary.csv")).unwrap());
}

/// Realisation k of a cell has the key it has in a fixed study: the adaptive study's first six
/// runs of every cell are the fixed study's six, the same bits of every result column.
#[test]
fn an_adaptive_studys_first_realisations_are_the_fixed_studys() {
    let d = tmp("adaptive", "fixed");
    let fixed = ADAPTIVE.split("[adaptive]").next().unwrap().to_string() + "realisations = 6\n[scene]\nlattice = \"honeycomb\"\nnx = 16\n";
    let (a, f) = (write(&d, "adaptive.toml", ADAPTIVE), write(&d, "fixed.toml", &fixed));
    let (ao, fo) = (d.join("a"), d.join("f"));
    assert!(run_study(&a, &ao, &[]).status.success());
    let o = run_study(&f, &fo, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rows = |p: &Path| -> std::collections::BTreeMap<String, String> {
        let lines = csv_without_wall(p);
        let head: Vec<String> = lines[0].split(',').map(String::from).collect();
        let (l, r, c) = (head.iter().position(|h| h == "level").unwrap(), head.iter().position(|h| h == "realisation").unwrap(), head.iter().position(|h| h == "crack").unwrap());
        let study = head.iter().position(|h| h == "study").unwrap();
        let version = head.iter().position(|h| h == "code_version").unwrap();
        lines[1..].iter().map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let rest: Vec<&str> = f.iter().enumerate().filter(|(k, _)| *k != study && *k != version).map(|(_, v)| *v).collect();
            (format!("{}-{}-{}", f[l], f[r], f[c]), rest.join(","))
        }).collect()
    };
    let (ar, fr) = (rows(&ao.join("runs.csv")), rows(&fo.join("runs.csv")));
    assert_eq!(fr.len(), 2 + 2 * 2 * 6);
    for (key, row) in &fr {
        assert_eq!(ar.get(key), Some(row), "run {key}");
    }
    assert!(ar.len() > fr.len(), "the adaptive study ran no more than the pilot");
}

#[test]
fn bad_adaptive_tables_are_refused_with_one_line_naming_the_key() {
    let d = tmp("adaptive", "bad");
    for (name, from, to, key) in [
        ("hw", "half_width = 0.03", "half_width = 0.0", "adaptive.half_width"),
        ("batch", "batch = 4", "batch = 1", "adaptive.batch"),
        ("minmax", "min_realisations = 6", "min_realisations = 50", "adaptive.min_realisations"),
        ("target", "target = \"difference\"", "target = \"median\"", "adaptive.target"),
        ("noref", "reference_level = 0.04\n", "", "adaptive.reference_level"),
        ("refnotlevel", "reference_level = 0.04", "reference_level = 0.08", "adaptive.reference_level"),
        ("refmean", "target = \"difference\"", "target = \"mean\"", "adaptive.reference_level"),
        ("both", "cracks = [3, 5]", "cracks = [3, 5]\nrealisations = 20", "realisations"),
    ] {
        let f = write(&d, &format!("{name}.toml"), &ADAPTIVE.replace(from, to));
        for cmd in ["check", "study"] {
            let o = if cmd == "check" { brittle().arg("check").arg(&f).output().unwrap() } else { run_study(&f, &d.join(name), &[]) };
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{name} ({cmd}): {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
            assert!(err.contains(&format!("{name}.toml")) && err.contains(key) && !err.contains("panicked"), "{name}: {err}");
        }
        assert!(!d.join(name).join("summary.csv").exists(), "{name}: wrote tables");
    }
}

/// In shards: each round, both shards run their slices of what the merged journal asks for and
/// `brittle merge` decides the next (`adaptive.json`); repeated until no cell is open, the
/// tables are the one machine's. A merge before a shard has run its round is refused.
#[test]
fn an_adaptive_study_in_shards_merges_round_by_round_to_the_one_machine_tables() {
    let d = tmp("adaptive", "shards");
    let s = write(&d, "adaptive.toml", ADAPTIVE);
    let (one, sh) = (d.join("one"), d.join("sh"));
    assert!(run_study(&s, &one, &[]).status.success());
    let mut rounds = 0;
    loop {
        rounds += 1;
        assert!(rounds < 20, "no end to the rounds");
        let o = run_study(&s, &sh, &["--shard", "1/2"]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        if rounds == 2 {
            let o = brittle().arg("merge").arg(&sh).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{err}");
            assert!(err.contains("shard 2 of 2 has not run this round"), "{err}");
        }
        assert!(run_study(&s, &sh, &["--shard", "2/2"]).status.success());
        let o = brittle().arg("merge").arg(&sh).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let state: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(sh.join("adaptive.json")).unwrap()).unwrap();
        if state["open_cells"] == 0 {
            assert_eq!(state["next_round_runs"], 0);
            break;
        }
    }
    assert!(rounds >= 3, "{rounds} rounds");
    assert_eq!(csv_without_wall(&one.join("runs.csv")), csv_without_wall(&sh.join("runs.csv")));
    assert_eq!(std::fs::read(one.join("summary.csv")).unwrap(), std::fs::read(sh.join("summary.csv")).unwrap());
}
