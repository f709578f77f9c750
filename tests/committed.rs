//! The shipped strip studies' committed tables, sampled and run again: every column of each
//! sampled row (all but the wall time and the code version) is what the code gives now, to
//! the last digit written.
//!
//! Regression test for issue 21 (the strip retired as an experiment of its own): a strip
//! scene now runs as a specimen on the one specimen experiment, and its record is read off that
//! run. The tables were made by the strip's own experiment; this test is what says the move
//! changed no number. Each study contributes, per sweep point and level, its cheapest run and its
//! cheapest run that did not propagate and its cheapest that did (by the committed wall time,
//! up to a budget), so every convention the studies sweep (walls of one and two beams, the physical α, three dampings,
//! the bulk and the lattice's γf, foams) and every status is in the sample.

use brittle_ensemble::study::Study;
use std::collections::HashMap;
use std::path::Path;

/// A sampled run costs at most this much committed wall time, s.
const SAMPLE_BUDGET_S: f64 = 3.5;

type Row = HashMap<String, String>;

fn read_csv(path: &Path) -> (Vec<String>, Vec<Row>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| head.iter().cloned().zip(l.split(',').map(str::to_string)).collect()).collect();
    (head, rows)
}

/// The row's identity: sweep values, level, realisation, crack.
fn key(head: &[String], r: &Row) -> String {
    let mut k: Vec<&str> = head.iter().filter(|c| c.starts_with("sweep.")).map(|c| r[c].as_str()).collect();
    k.extend([r["level"].as_str(), r["realisation"].as_str(), r["crack"].as_str()]);
    k.join("|")
}

/// Per sweep point and level, the cheapest row, the cheapest that did not propagate and the
/// cheapest that did, within budget.
fn sample(head: &[String], rows: &[Row]) -> Vec<String> {
    let mut groups: HashMap<String, Vec<&Row>> = HashMap::new();
    for r in rows {
        let mut point: Vec<&str> = head.iter().filter(|c| c.starts_with("sweep.")).map(|c| r[c].as_str()).collect();
        point.push(r["level"].as_str());
        groups.entry(point.join("|")).or_default().push(r);
    }
    let wall = |r: &Row| r["wall_s"].parse::<f64>().unwrap();
    let mut out = Vec::new();
    for g in groups.values_mut() {
        g.sort_by(|a, b| wall(a).total_cmp(&wall(b)).then_with(|| key(head, a).cmp(&key(head, b))));
        let cheapest = g.first().copied();
        let stopped = g.iter().copied().find(|r| r["status"] != "propagated");
        // Where a stopped run is the cheapest (the certified arrest ends many early), the
        // cheapest that ran through too, so both outcomes stay in the sample.
        let ran = g.iter().copied().find(|r| r["status"] == "propagated");
        for r in [cheapest, stopped, ran].into_iter().flatten() {
            if wall(r) <= SAMPLE_BUDGET_S && !out.contains(&key(head, r)) {
                out.push(key(head, r));
            }
        }
    }
    out.sort();
    out
}

fn check_study(name: &str) -> usize {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let path = root.join("studies").join(format!("{name}.toml"));
    let path_s = path.to_string_lossy().to_string();
    let study = Study::parse(&std::fs::read_to_string(&path).unwrap(), &path_s).unwrap();
    let (head, rows) = read_csv(&root.join("results").join(name).join("runs.csv"));
    let wanted = sample(&head, &rows);
    assert!(!wanted.is_empty(), "{name}: nothing sampled");
    // The sampled runs of the study's plan, planned one by one (a whole foam plan draws every
    // foam of the study to check it).
    let sweep = study.sweep_axes(&path_s).unwrap();
    let kind = study.kind();
    let committed: HashMap<String, &Row> = rows.iter().map(|r| (key(&head, r), r)).collect();
    let runs: Vec<_> = wanted
        .iter()
        .map(|k| {
            let r = committed[k];
            let shown: Vec<&str> = head.iter().filter(|c| c.starts_with("sweep.")).map(|c| r[c].as_str()).collect();
            let sp = (0..sweep.len().max(1)).find(|&sp| sweep.is_empty() || sweep.shown(sp) == shown).unwrap();
            study.planned_run(&sweep, kind, sp, r["level"].parse().unwrap(), r["realisation"].parse().unwrap(), r["crack"].parse().unwrap(), &path_s).unwrap()
        })
        .collect();
    let plan = brittle_ensemble::study::Plan { study: study.clone(), runs: runs.clone(), settings_hash: String::new(), sweep, adaptive: None, kind, path: path_s.clone() };
    let records: Vec<_> = {
        use rayon::prelude::*;
        runs.par_iter().map(|r| brittle_ensemble::schedule::run_one(&plan, r, &path_s, false, &brittle_core::pool::Serial)).collect()
    };
    // The tables are written from the journal's lines, as a study writes them (a NaN there is
    // JSON's null: a foam's v/c2 of the lattice, whose c2 no periodic cell gives, is empty).
    let records: Vec<brittle_ensemble::journal::RunRecord> = records.iter().map(|r| serde_json::from_str(&serde_json::to_string(r).unwrap()).unwrap()).collect();
    let axes = plan.sweep.names();
    let mut df = brittle_report::tables::runs_frame(&records, &axes).unwrap();
    let dir = std::env::temp_dir().join(format!("brittle-committed-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    brittle_report::tables::write_frame(&dir, "runs", &mut df).unwrap();
    let (new_head, new_rows) = read_csv(&dir.join("runs.csv"));
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(new_head, head, "{name}: the columns");
    for r in &new_rows {
        let c = committed[&key(&head, r)];
        for col in head.iter().filter(|c| !matches!(c.as_str(), "wall_s" | "code_version")) {
            assert_eq!(r[col], c[col], "{name} {}: column {col}", key(&head, r));
        }
    }
    new_rows.len()
}

#[test]
fn issue_21_sampled_rows_of_the_paper_strip_studies_are_the_committed_ones() {
    let n: usize = ["regular-square", "regular-honeycomb", "perturbed-square", "perturbed-honeycomb"].iter().map(|s| check_study(s)).sum();
    assert!(n >= 6, "{n} rows");
}

#[test]
fn issue_21_sampled_rows_of_the_convention_studies_are_the_committed_ones() {
    let n: usize = ["honeycomb-conventions", "honeycomb-walls"].iter().map(|s| check_study(s)).sum();
    assert!(n >= 20, "{n} rows");
}

#[test]
fn issue_21_sampled_rows_of_the_foam_strip_study_are_the_committed_ones() {
    assert!(check_study("voronoi-foam") >= 6);
}
