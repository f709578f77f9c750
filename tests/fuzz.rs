//! Generated input for the parsers: study files, strip scene files, hammer and
//! Kalthoff–Winkler files, specimen files (mutations of the small shipped ones, and values that
//! must be refused asserted refused), and journal lines. Files come two ways: built from the keys the
//! formats know with values of every type and edge (negative, zero, huge, NaN, wrong types,
//! arrays, tables), and mutated from the shipped files by random cuts, insertions and
//! duplications. Each file goes through `brittle check`, which must end with status 0 or with
//! one `error:` line naming the file and status 2 (never a panic, never a signal, never past
//! the time bound); each journal line through the journal reader, which must never panic.
//!
//! `just test` runs a fixed, seeded set (proptest, a few hundred cases in all); `just fuzz`
//! runs each target for a time budget (`BRITTLE_FUZZ_SECONDS`, 120 by default there) and
//! prints the executions. Inputs that once failed are kept as regression cases below.

mod common;
use common::*;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// No parse and check may take longer than this (the largest grids are refused by their
/// size before anything is built; generated sizes stay small).
const TIME_BOUND: Duration = Duration::from_secs(30);
/// Cases per target in `just test`.
const CASES: u32 = 48;

fn value() -> impl Strategy<Value = String> {
    let scalar = prop_oneof![
        prop::sample::select(vec!["0", "1", "-1", "2", "3", "5", "10", "16", "30", "46", "64", "65", "2000000", "4000000000", "9223372036854775807", "-9223372036854775808"]).prop_map(str::to_string),
        prop::sample::select(vec!["0.0", "-0.5", "0.04", "0.16", "0.5", "1.0", "1.5", "1e-320", "1e300", "1e308", "-1e308", "nan", "inf", "-inf", "3e5", "1e-9", "0.305", "0.23"]).prop_map(str::to_string),
        prop::sample::select(vec!["\"square\"", "\"honeycomb\"", "\"physical\"", "\"bulk\"", "\"lattice\"", "\"cell\"", "\"paper\"", "\"strip\"", "\"hammer\"", "\"kalthoff-winkler\"", "\"accuracy\"", "\"\"", "\"💥\"", "\"a\\nb\""]).prop_map(str::to_string),
        prop::sample::select(vec!["true", "false"]).prop_map(str::to_string),
        (-100i64..100).prop_map(|v| v.to_string()),
        (-2.0f64..2.0).prop_map(|v| format!("{v:e}")),
    ];
    scalar.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
            prop::collection::vec((key(), inner), 0..3).prop_map(|v| format!("{{ {} }}", v.iter().map(|(k, x)| format!("{k} = {x}")).collect::<Vec<_>>().join(", "))),
        ]
    })
}

fn key() -> impl Strategy<Value = String> {
    prop::sample::select(vec![
        "description", "seed", "levels", "realisations", "cracks", "lattice", "nx", "a0_over_l0", "crack_cells", "perturbation", "dt_fraction", "dt_s", "unchecked_dt", "log_breaks",
        "damping_rate_per_s", "paper_lambda", "paper_dt_s", "alpha", "wall_segments", "wall_width_over_l", "edge_half_width", "mass_rule", "ledger_bound", "energy_from",
        "normalise_by", "scene", "kind", "E_pa", "nu", "rho_kg_m3", "kc_pa_sqrt_m", "w_m", "height_m", "thickness_m", "window_from", "window_to", "stop_at", "max_time_s",
        "arrest_window_s", "band_rows", "join_distance_m", "speed_m_s", "dt_fractions", "grid_nx", "lattices", "striker_speed_m_s", "unknown_key",
    ])
    .prop_map(str::to_string)
}

fn section() -> impl Strategy<Value = String> {
    (prop::sample::select(vec!["", "[scene]", "[quick]", "[sweep]", "[material]", "[stop]", "[scene.material]", "[scene.stop]", "[plate]", "[[weird]]"]), prop::collection::vec((key(), value()), 0..8))
        .prop_map(|(head, kv)| format!("{head}\n{}\n", kv.iter().map(|(k, v)| format!("{k} = {v}")).collect::<Vec<_>>().join("\n")))
}

/// A file built from the formats' keys.
fn built_file() -> impl Strategy<Value = String> {
    prop::collection::vec(section(), 1..5).prop_map(|s| s.concat())
}

/// A shipped file, cut, grown and shuffled at random places.
fn mutated(base: String) -> impl Strategy<Value = String> {
    let n = base.len().max(1);
    prop::collection::vec((0..n, 0..n, value(), 0u8..4), 1..6).prop_map(move |edits| {
        let mut t = base.clone();
        for (a, b, v, op) in edits {
            let len = t.len();
            let (mut a, mut b) = (a.min(len), b.min(len));
            while !t.is_char_boundary(a) {
                a -= 1;
            }
            while !t.is_char_boundary(b) {
                b -= 1;
            }
            let (lo, hi) = (a.min(b), a.max(b));
            match op {
                0 => {
                    let mut end = hi.min(lo + 40);
                    while !t.is_char_boundary(end) {
                        end -= 1;
                    }
                    t.replace_range(lo..end, "")
                }
                1 => t.insert_str(lo, &v),
                2 => {
                    let mut end = hi.min(lo + 80);
                    while !t.is_char_boundary(end) {
                        end -= 1;
                    }
                    let piece = t[lo..end].to_string();
                    t.insert_str(hi, &piece)
                }
                _ => t.insert_str(lo, &format!("\n{v} = {v}\n")),
            }
        }
        t
    })
}

fn shipped(name: &str) -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(name)).unwrap()
}

/// `brittle check` on `text`: status 0, or status 2 with one error line naming the file.
fn check_once(dir: &Path, n: usize, text: &str) -> Result<(), String> {
    let path: PathBuf = dir.join(format!("case-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    let mut child = brittle().arg("check").arg(&path).stdout(std::process::Stdio::null()).stderr(std::process::Stdio::piped()).spawn().unwrap();
    let started = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if started.elapsed() > TIME_BOUND {
            let _ = child.kill();
            return Err(format!("no answer within {TIME_BOUND:?}"));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let mut err = String::new();
    use std::io::Read;
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    match status.code() {
        Some(0) => Ok(()),
        Some(2) => {
            let lines: Vec<&str> = err.lines().collect();
            if lines.len() == 1 && lines[0].starts_with("error: ") && lines[0].contains(path.to_str().unwrap()) {
                Ok(())
            } else {
                Err(format!("status 2 but not one line naming the file: {err}"))
            }
        }
        other => Err(format!("status {other:?}: {err}")),
    }
}

/// Run `strategy` through `check`: the seeded set, or for `BRITTLE_FUZZ_SECONDS` seconds.
fn fuzz<S: Strategy<Value = String>>(name: &str, strategy: S, check: impl Fn(&Path, usize, &str) -> Result<(), String>) {
    let dir = tmp("fuzz", name);
    let budget: Option<u64> = std::env::var("BRITTLE_FUZZ_SECONDS").ok().and_then(|v| v.parse().ok());
    let counter = std::cell::Cell::new(0usize);
    let started = Instant::now();
    let mut round = 0u64;
    loop {
        let config = Config { cases: CASES, failure_persistence: None, max_shrink_iters: 200, ..Config::default() };
        let mut seed = [0u8; 32];
        seed[..8].copy_from_slice(&round.to_le_bytes());
        let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &seed));
        let result = runner.run(&strategy, |text| {
            let n = counter.get();
            counter.set(n + 1);
            check(&dir, n, &text).map_err(TestCaseError::fail)
        });
        if let Err(e) = result {
            panic!("{name}: {e}");
        }
        round += 1;
        match budget {
            Some(s) if started.elapsed().as_secs() < s => continue,
            _ => break,
        }
    }
    if budget.is_some() {
        println!("{name}: {} executions in {:.0} s, no failure", counter.get(), started.elapsed().as_secs_f64());
    }
}

#[test]
fn fuzz_built_files() {
    fuzz("built", built_file(), check_once);
}

#[test]
fn fuzz_study_files() {
    fuzz("study", mutated(shipped("studies/perturbed-honeycomb.toml")), check_once);
}

#[test]
fn fuzz_scene_files() {
    fuzz("scene", mutated(shipped("studies/scenes/strip-square.toml") + "nx = 40\n"), check_once);
}

#[test]
fn fuzz_impact_files() {
    fuzz("hammer", mutated(shipped("studies/hammer.toml")), check_once);
    fuzz("kalthoff", mutated(shipped("studies/kalthoff-winkler.toml")), check_once);
}

#[test]
fn fuzz_journal_lines() {
    // A real journal line: one run of a tiny study.
    let d = tmp("fuzz", "journal-source");
    let study = write(&d, "s.toml", "seed = 1\nlevels = [0.0]\nrealisations = 1\ncracks = [2]\n[scene]\nlattice = \"honeycomb\"\nnx = 6\n");
    assert!(brittle().arg("study").arg(&study).arg("--out").arg(d.join("out")).output().unwrap().status.success());
    let journal = std::fs::read_to_string(d.join("out/journal.jsonl")).unwrap();
    let line = journal.lines().next().unwrap().to_string();
    let hash = serde_json::from_str::<serde_json::Value>(&line).unwrap()["settings_hash"].as_str().unwrap().to_string();
    fuzz("journal", mutated(line), move |dir, n, text| {
        let p = dir.join(format!("journal-{n}.jsonl"));
        std::fs::write(&p, format!("{text}\n")).unwrap();
        match std::panic::catch_unwind(|| brittle_ensemble::journal::Journal::read_at(&p, &hash)) {
            Ok(Ok(_)) => Ok(()),
            Ok(Err(e)) if !e.to_string().contains('\n') && e.to_string().contains("line 1") => Ok(()),
            Ok(Err(e)) => Err(format!("not one line naming the line: {e}")),
            Err(_) => Err("the journal reader panicked".into()),
        }
    });
}

/// Found by `fuzz_journal_lines`: a journal line whose status was a quoted string holding an
/// escaped newline (`"a\nb"`) made serde echo the decoded newline back, and the error became
/// two lines. Errors now write control characters as escapes.
#[test]
fn fuzz_regression_a_newline_echoed_by_the_parser_stays_escaped() {
    let d = tmp("fuzz", "regression-newline");
    let p = write(&d, "journal.jsonl", "{\"study\":\"s\",\"status\":\"a\\nb\"}\n");
    let e = brittle_ensemble::journal::Journal::read_at(&p, "x").unwrap_err().to_string();
    assert!(!e.contains('\n') && e.contains("line 1") && e.contains("a\\nb"), "{e}");
    let s = write(&d, "s.toml", "seed = 1\nlevels = [0.0]\nrealisations = 1\ncracks = [2]\n[scene]\nlattice = \"a\\nb\"\n");
    let o = brittle().arg("check").arg(&s).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!((o.status.code(), err.lines().count()), (Some(2), 1), "{err}");
}

#[test]
fn fuzz_specimen_files() {
    // Mutations of the small shipped specimen files (the larger ones build tens of thousands of
    // particles per case) and of a network's specimen beside its CSVs.
    for f in ["studies/scenes/frame-honeycomb-pull.toml", "studies/toughness/honeycomb-frame.toml", "studies/scenes/strip-honeycomb-specimen.toml"] {
        fuzz(&format!("specimen-{}", Path::new(f).file_stem().unwrap().to_string_lossy()), mutated(shipped(f)), check_once);
    }
}

/// A specimen key set to a value that must be refused: `brittle check` gives status 2 and one
/// line naming the file and the key (never status 0: a wrongly accepted value is a failure).
fn refused_once(dir: &Path, n: usize, text: &str, key: &str) -> Result<(), String> {
    let path: PathBuf = dir.join(format!("case-{n}.toml"));
    std::fs::write(&path, text).unwrap();
    let o = brittle().arg("check").arg(&path).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    match o.status.code() {
        Some(2) if err.trim().lines().count() == 1 && err.contains(path.to_str().unwrap()) && err.contains(key) => Ok(()),
        other => Err(format!("{key}: status {other:?}, not a refusal naming it: {err}\n{text}")),
    }
}

#[test]
fn fuzz_specimen_values_that_must_be_refused_are() {
    let base = shipped("studies/scenes/frame-honeycomb-pull.toml");
    let bad_number = prop::sample::select(vec!["0.0", "-1.0", "-1e-300", "nan", "inf", "-inf"]);
    let cases = prop_oneof![
        bad_number.clone().prop_map(|v| ("fracture.strength_pa", format!("strength_pa = {v}"))),
        prop::sample::select(vec!["0.0", "-0.5", "1.5", "nan", "inf"]).prop_map(|v| ("lattice.kappa", format!("element = \"frame\"\nkappa = {v}"))),
        bad_number.clone().prop_map(|v| ("lattice.wall_width_over_l", format!("wall_width_over_l = {v}"))),
        prop::sample::select(vec!["\"frmae\"", "\"Frame\"", "1", "true", "[\"frame\"]"]).prop_map(|v| ("element", format!("element = {v}"))),
        prop::sample::select(vec!["2", "3", "8"]).prop_map(|v| ("lattice.wall_segments", format!("element = \"frame\"\nwall_segments = {v}"))),
    ];
    let dir = tmp("fuzz", "specimen-refusals");
    let counter = std::cell::Cell::new(0usize);
    let config = Config { cases: CASES, failure_persistence: None, max_shrink_iters: 50, ..Config::default() };
    let mut runner = TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[7u8; 32]));
    runner
        .run(&cases, |(key, line)| {
            let n = counter.get();
            counter.set(n + 1);
            let text = if key == "fracture.strength_pa" {
                base.replace("strength_pa = 400e6", &line)
            } else if key == "lattice.wall_width_over_l" {
                base.replace("wall_width_over_l = 0.1", &line)
            } else {
                base.replace("\nelement = \"frame\"\n", &format!("\n{line}\n"))
            };
            refused_once(&dir, n, &text, key).map_err(TestCaseError::fail)
        })
        .unwrap_or_else(|e| panic!("{e}"));
}

/// A small network's files (a 4 × 4 square grid written by hand), the specimen reading them.
fn network_files() -> (String, String, String) {
    let mut nodes = String::from("id,x_m,y_m\n");
    let mut beams = String::from("i,j,thickness_m,E_pa\n");
    for r in 0..4 {
        for c in 0..4 {
            let id = r * 4 + c;
            nodes.push_str(&format!("{id},{},{}\n", c as f64 * 1e-3, r as f64 * 1e-3));
            if c < 3 {
                beams.push_str(&format!("{id},{},1e-4,\n", id + 1));
            }
            if r < 3 {
                beams.push_str(&format!("{id},{},1e-4,3e11\n", id + 4));
            }
        }
    }
    let specimen = "scene = \"specimen\"\n[lattice]\nkind = \"file\"\n[lattice.file]\nnodes = \"nodes.csv\"\nbeams = \"beams.csv\"\n[material]\nE_pa = 196e9\nnu = 0.3\nrho_kg_m3 = 7900.0\nkc_pa_sqrt_m = 106e6\nthickness_m = 1e-4\n[[regions]]\nname = \"bottom\"\nedge = \"bottom\"\n[[supports]]\nregion = \"bottom\"\ndofs = [\"ux\", \"uy\", \"phi\"]\n[fracture]\npsi0_from = \"value\"\npsi0_j_m3 = 1e5\n[stop]\ntime_s = 1e-6\n".to_string();
    (nodes, beams, specimen)
}

/// `brittle check` of the network specimen with `nodes` and `beams` as its files: status 0, or
/// status 2 with one error line naming the file at fault (the specimen or one of its CSVs).
fn check_network(dir: &Path, n: usize, nodes: &str, beams: &str) -> Result<(), String> {
    let case = dir.join(format!("net-{n}"));
    std::fs::create_dir_all(&case).unwrap();
    let (_, _, specimen) = network_files();
    std::fs::write(case.join("nodes.csv"), nodes).unwrap();
    std::fs::write(case.join("beams.csv"), beams).unwrap();
    std::fs::write(case.join("specimen.toml"), specimen).unwrap();
    checked_case(&case).map_err(|e| e.to_string())
}

/// `brittle check CASE/specimen.toml`: status 0, or status 2 with one error line naming the
/// case's folder (the specimen or a file beside it).
fn checked_case(case: &Path) -> Result<(), String> {
    let o = brittle().arg("check").arg(case.join("specimen.toml")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().collect();
    match o.status.code() {
        Some(0) => Ok(()),
        Some(2) if lines.len() == 1 && lines[0].starts_with("error: ") && lines[0].contains(case.to_str().unwrap()) => Ok(()),
        other => Err(format!("status {other:?}, not one line naming the file: {err}")),
    }
}

#[test]
fn fuzz_network_csv_files() {
    // The network's own CSVs mutated, each on its own: the checked specimen passes or is
    // refused in one line (the line names the specimen, which names the CSV and line).
    let (nodes, beams, _) = network_files();
    let dir = tmp("fuzz", "network");
    assert!(check_network(&dir, 0, &nodes, &beams).is_ok(), "the unmutated network must pass");
    let b = beams.clone();
    fuzz("network-nodes", mutated(nodes.clone()), move |d, n, t| check_network(d, n, t, &b));
    fuzz("network-beams", mutated(beams), move |d, n, t| check_network(d, n, &nodes, t));
}

/// A foam plate of the user's own seeds (`seeds = "file"`), a small hexagonal seed lattice
/// written as the seeds CSV: (specimen, seeds).
fn seeded_files() -> (String, String) {
    let (l, cols, rows) = (1e-3, 6usize, 5usize);
    let (px, py) = (3f64.sqrt() * l, 1.5 * l);
    let mut seeds = String::from("x_m,y_m\n");
    for r in 0..rows {
        for c in 0..cols {
            let shift = if r % 2 == 1 { 0.5 } else { 0.0 };
            seeds.push_str(&format!("{},{}\n", (c as f64 + 0.25 + shift) * px, (r as f64 + 0.5) * py));
        }
    }
    let specimen = format!(
        "scene = \"specimen\"\n[lattice]\nkind = \"voronoi\"\nwall_segments = 1\n[lattice.voronoi]\nseeds = \"file\"\nseeds_file = \"seeds.csv\"\nseed = 0\n[material]\nthickness_m = 0.001\n[domain]\nrectangle_m = [[0.0, 0.0], [{}, {}]]\n[[regions]]\nname = \"bottom\"\nedge = \"bottom\"\n[[supports]]\nregion = \"bottom\"\ndofs = [\"ux\", \"uy\", \"phi\"]\n[fracture]\npsi0_from = \"value\"\npsi0_j_m3 = 1e5\n[stop]\ntime_s = 1e-6\n",
        cols as f64 * px,
        rows as f64 * py
    );
    (specimen, seeds)
}

/// `brittle check` of the seeded foam with `seeds` as its seeds CSV: status 0, or status 2 with
/// one error line naming the file at fault.
fn check_seeds(dir: &Path, n: usize, seeds: &str) -> Result<(), String> {
    let case = dir.join(format!("seeds-{n}"));
    std::fs::create_dir_all(&case).unwrap();
    let (specimen, _) = seeded_files();
    std::fs::write(case.join("seeds.csv"), seeds).unwrap();
    std::fs::write(case.join("specimen.toml"), specimen).unwrap();
    checked_case(&case).map_err(|e| format!("{e}\n{seeds}"))
}

#[test]
fn fuzz_seed_csv_files() {
    // A foam's own seeds file mutated: the checked specimen passes or is refused in one line
    // (never a panic, a hang or a second line).
    let (_, seeds) = seeded_files();
    let dir = tmp("fuzz", "seeds");
    assert!(check_seeds(&dir, usize::MAX, &seeds).is_ok(), "the unmutated seeds must pass");
    fuzz("seeds-csv", mutated(seeds), check_seeds);
}
