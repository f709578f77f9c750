//! End-to-end tests of the `brittle` program: reproducibility across thread counts, resuming an
//! interrupted study, and bad input getting one clear line with exit status 2.

mod common;
use common::*;
use std::path::Path;
use std::process::Output;



const SMALL_STUDY: &str = r#"
description = "test study"
seed = 7
levels = [0.0, 0.16]
realisations = 3
cracks = [3, 4, 6]
[scene]
lattice = "honeycomb"
nx = 10
"#;



fn run_study(study: &Path, out: &Path, extra: &[&str]) -> Output {
    brittle().arg("study").arg(study).arg("--out").arg(out).args(extra).output().unwrap()
}

#[test]
fn threads_one_and_two_write_identical_tables() {
    let d = tmp("test", "threads");
    let s = write(&d, "small.toml", SMALL_STUDY);
    let (a, b) = (d.join("t1"), d.join("t2"));
    let o1 = run_study(&s, &a, &["--threads", "1"]);
    assert!(o1.status.success(), "{}", String::from_utf8_lossy(&o1.stderr));
    let o2 = run_study(&s, &b, &["--threads", "2"]);
    assert!(o2.status.success(), "{}", String::from_utf8_lossy(&o2.stderr));
    assert_eq!(csv_without_wall(&a.join("runs.csv")), csv_without_wall(&b.join("runs.csv")));
    assert_eq!(std::fs::read(a.join("summary.csv")).unwrap(), std::fs::read(b.join("summary.csv")).unwrap());
    assert_eq!(std::fs::read(a.join("level-tests.csv")).unwrap(), std::fs::read(b.join("level-tests.csv")).unwrap());
    let rows = csv_without_wall(&a.join("runs.csv")).len() - 1;
    assert_eq!(rows, 3 + 3 * 3, "level 0 once per crack, 3 realisations of the perturbed level");
    for f in ["runs.parquet", "summary.parquet", "level-tests.parquet", "level-tests.csv", "velocity-vs-energy.svg", "crack.svg", "manifest.json", "journal.jsonl"] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn interrupted_study_resumes_without_redoing_runs() {
    let d = tmp("test", "resume");
    let study = SMALL_STUDY.replace("realisations = 3", "realisations = 8").replace("nx = 10", "nx = 14");
    let s = write(&d, "small.toml", &study);
    let (full, cut) = (d.join("full"), d.join("cut"));
    assert!(run_study(&s, &full, &["--threads", "2"]).status.success());
    let total = std::fs::read_to_string(full.join("journal.jsonl")).unwrap().lines().count();
    // Killed right after its third run is in the journal (the test hook stands in for SIGKILL at
    // a known point, so a fast machine cannot finish first).
    let o = brittle().arg("study").arg(&s).arg("--out").arg(&cut).arg("--threads").arg("1").env("BRITTLE_TEST_HALT_AFTER_RUNS", "3").output().unwrap();
    assert_eq!(o.status.code(), Some(137), "{}", String::from_utf8_lossy(&o.stderr));
    let journal = cut.join("journal.jsonl");
    let before = std::fs::read_to_string(&journal).unwrap().lines().count();
    assert_eq!(before, 3, "the halted study's journal holds the runs done before the halt");
    assert!(before < total);
    let o = run_study(&s, &cut, &["--threads", "2"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&journal).unwrap();
    let ids: Vec<String> = text
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .map(|v| v["id"].as_str().unwrap().to_string())
        .collect();
    let unique: std::collections::HashSet<_> = ids.iter().collect();
    assert_eq!(ids.len(), unique.len(), "a run was done twice");
    assert_eq!(ids.len(), total);
    assert_eq!(csv_without_wall(&full.join("runs.csv")), csv_without_wall(&cut.join("runs.csv")));
    assert_eq!(std::fs::read(full.join("summary.csv")).unwrap(), std::fs::read(cut.join("summary.csv")).unwrap());
}

/// Bad input: exit status 2, one line on stderr naming the file and the key, no panic.
fn assert_refused(o: &Output, file: &str, key: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "more than one line: {err}");
    assert!(err.contains(file), "does not name the file {file}: {err}");
    assert!(err.contains(key), "does not name the key {key}: {err}");
}

fn scene_case(name: &str, text: &str, key: &str) {
    let d = tmp("test", name);
    let f = write(&d, "scene.toml", text);
    let o = brittle().arg("run").arg(&f).output().unwrap();
    assert_refused(&o, "scene.toml", key);
}

#[test]
fn bad_input_malformed_toml() {
    scene_case("malformed", "lattice = \"square\nnx = 3", "scene.toml");
}

#[test]
fn bad_input_unknown_key() {
    scene_case("unknown", "lattice = \"square\"\nnxx = 30\n", "nxx");
}

#[test]
fn bad_input_negative_number() {
    scene_case("negative", "nx = 30\ndamping_rate_per_s = -1.0\n", "damping_rate_per_s");
}

#[test]
fn bad_input_non_finite_number() {
    scene_case("nonfinite", "nx = 30\n[material]\nE_pa = nan\n", "material.E_pa");
}

#[test]
fn bad_input_dt_above_limit() {
    scene_case("dt", "nx = 30\ndt_s = 1e-3\n", "dt_s");
    scene_case("dtf", "nx = 30\ndt_fraction = 1.2\n", "dt_fraction");
}

#[test]
fn bad_input_perturbation_cannot_keep_topology() {
    scene_case("topology", "nx = 30\nperturbation = 0.7\n", "perturbation");
}

#[test]
fn bad_input_crack_longer_than_specimen() {
    scene_case("crack", "nx = 30\na0_over_l0 = 40\n", "a0_over_l0");
    scene_case("crackh", "lattice = \"honeycomb\"\nnx = 10\ncrack_cells = 40\n", "crack_cells");
}

#[test]
fn bad_input_missing_study() {
    let d = tmp("test", "missing");
    let o = brittle().arg("study").arg(d.join("no-such-study.toml")).output().unwrap();
    assert_refused(&o, "no-such-study.toml", "no such study");
}

#[test]
fn bad_input_in_a_study_leaves_existing_results_untouched() {
    let d = tmp("test", "untouched");
    let out = d.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("runs.csv"), "precious").unwrap();
    let s = write(&d, "bad.toml", &SMALL_STUDY.replace("levels = [0.0, 0.16]", "levels = [0.0, -0.1]"));
    let o = run_study(&s, &out, &[]);
    assert_refused(&o, "bad.toml", "levels");
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap(), "precious");
    let s2 = write(&d, "bad2.toml", &SMALL_STUDY.replace("cracks = [3, 4, 6]", "cracks = [3, 40]"));
    assert_refused(&run_study(&s2, &out, &[]), "bad2.toml", "cracks");
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap(), "precious");
}

#[test]
fn bad_input_unwritable_output_folder() {
    let d = tmp("test", "unwritable");
    let s = write(&d, "small.toml", SMALL_STUDY);
    let blocker = write(&d, "a-file", "x");
    let o = run_study(&s, &blocker.join("sub"), &[]);
    assert_refused(&o, "a-file", "output folder");
}

#[test]
fn run_json_has_the_documented_fields() {
    let d = tmp("test", "json");
    let f = write(&d, "scene.toml", "lattice = \"honeycomb\"\nnx = 16\ncrack_cells = 3\n");
    let o = brittle().arg("run").arg(&f).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for k in [
        "status", "v_m_s", "v_over_c2", "c2_m_s", "gamma_f_over_gamma_0", "psi0", "psi0_over_psi_far", "dt_s", "dt_crit_s",
        "damping_rate_per_s", "steps", "broken_bonds", "off_crack_broken", "ledger_closure", "static_residual", "wall_s", "tip_t_s", "tip_x_m",
    ] {
        assert!(v.get(k).is_some(), "missing {k}");
    }
    // Values, not just keys: the regular 16-cell honeycomb's 3-cell crack runs through (one
    // straight crack at v/c2 = 0.750).
    let f = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("{k} is not a number: {}", v[k]));
    assert_eq!(v["status"], "propagated");
    let (vc2, vms, c2) = (f("v_over_c2"), f("v_m_s"), f("c2_m_s"));
    // Two measures of one straight front: the cluster front's fit and the straight band's tip,
    // which agree to 1e-4 on this crack (one bond a cell, no branch); and the value itself,
    // 0.75006, pinned to the 1e-3 the accuracy study's 0.1 Δt_crit leaves on a running crack.
    let band = f("band_v_over_c2");
    assert!((vc2 - band).abs() < 1e-4, "front fit v/c2 {vc2}, band tip {band}");
    assert!((vc2 - 0.75006).abs() < 1e-3, "v/c2 {vc2}, not the 0.750 of this crack");
    assert!((vms - vc2 * c2).abs() <= 1e-12 * vms, "v_m_s {vms} against v/c2·c2 {}", vc2 * c2);
    assert!((c2 - (196e9 / 2.6 / 7900.0f64).sqrt()).abs() < 1e-9 * c2, "c2 {c2} is the bulk's");
    assert!(f("dt_s") <= f("dt_crit_s") && (f("dt_s") / f("dt_crit_s") - 0.1).abs() < 1e-12, "the default 0.1 dt_crit");
    let front: Vec<f64> = v["tip_x_m"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    let times: Vec<f64> = v["tip_t_s"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!(front.len() >= 3 && front.len() == times.len());
    assert!(front.windows(2).all(|w| w[1] > w[0]) && times.windows(2).all(|w| w[1] >= w[0]), "the front advances");
    assert!(f("ledger_closure") < 1e-6 && f("steps") > 0.0 && f("broken_bonds") >= front.len() as f64);
}

#[test]
fn hammer_and_accuracy_quick_studies_write_their_outputs() {
    let d = tmp("test", "other-studies");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let h = d.join("hammer");
    let o = brittle().arg("study").arg(root.join("studies/hammer.toml")).arg("--quick").arg("--out").arg(&h).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["crack-length.parquet", "crack-length.csv", "hammer.parquet", "hammer.csv", "crack-growth.svg", "crack.svg", "manifest.json"] {
        assert!(h.join(f).is_file(), "hammer: {f} missing");
    }
    let m: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(h.join("manifest.json")).unwrap()).unwrap();
    let r = &m["result"];
    // The crack history the manifest reports is the quick beam's: it initiates at the notch.
    assert!(m["history"]["initiation_s"].as_f64().is_some_and(|t| t > 0.0), "{}", m["history"]);
    assert!(r["broken_bonds"].as_u64().unwrap() > 0);
    let a = d.join("accuracy");
    let o = brittle().arg("study").arg(root.join("studies/accuracy-cost.toml")).arg("--quick").arg("--out").arg(&a).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["accuracy.parquet", "accuracy.csv", "accuracy-vs-cost.svg", "manifest.json"] {
        assert!(a.join(f).is_file(), "accuracy: {f} missing");
    }
    let csv = std::fs::read_to_string(a.join("accuracy.csv")).unwrap();
    for sweep in ["dt,", "dt-paper,", "grid,", "walls,", "ensemble,"] {
        assert!(csv.lines().any(|l| l.starts_with(sweep)), "no {sweep} rows");
    }
}

#[test]
fn sweep_study_crosses_axes_with_the_same_realisations() {
    // Two axes (2 × 2 points) over levels {0, 0.16} × 2 grids × 1 crack: 4 × 3 = 12 runs; every
    // table has a column per axis; the perturbed grids are the same at every point (common
    // random numbers), so their seeds and realised levels agree across points.
    let d = tmp("test", "sweep");
    let s = write(
        &d,
        "sweep.toml",
        "description = \"sweep\"\nseed = 5\nlevels = [0.0, 0.16]\nrealisations = 2\ncracks = [3]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n[sweep]\nalpha = [1e-3, \"physical\"]\ndamping_rate_per_s = [3e5, 0.0]\n",
    );
    let out = d.join("out");
    let o = run_study(&s, &out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    assert!(header.contains(&"sweep.alpha") && header.contains(&"sweep.damping_rate_per_s"), "{header:?}");
    assert_eq!(runs.lines().count(), 1 + 12);
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ci, cl, cr, cs, cd) = (col("sweep.alpha"), col("level"), col("realisation"), col("seed"), col("damping_rate_per_s"));
    let cz = col("level_realised");
    let rows: Vec<Vec<&str>> = runs.lines().skip(1).map(|l| l.split(',').collect()).collect();
    for r in rows.iter().filter(|r| r[cl] == "0.16") {
        let same: Vec<&Vec<&str>> = rows.iter().filter(|q| q[cl] == "0.16" && q[cr] == r[cr]).collect();
        assert_eq!(same.len(), 4);
        assert!(same.iter().all(|q| q[cs] == r[cs]), "seed differs across sweep points");
        // The same grid, not only the same seed: the realised mean displacement agrees to the
        // digit, and differs between the two realisations.
        assert!(same.iter().all(|q| q[cz] == r[cz]), "realised level differs across sweep points");
        let other = rows.iter().find(|q| q[cl] == "0.16" && q[cr] != r[cr]).unwrap();
        assert_ne!(other[cz], r[cz], "two realisations with the same realised level");
    }
    // The damping axis reaches the scene: undamped runs report a zero rate.
    assert!(rows.iter().filter(|r| r[cd] == "0.0").count() == 6 && rows.iter().any(|r| r[ci] == "physical"));
    for f in ["velocity-vs-energy-S0.svg", "velocity-vs-energy-S3.svg", "propagation-S3.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let summary = std::fs::read_to_string(out.join("summary.csv")).unwrap();
    assert!(summary.starts_with("sweep.alpha,sweep.damping_rate_per_s,level,"));
    assert_eq!(summary.lines().count(), 1 + 4 * 2);
}

#[test]
fn bad_sweep_values_are_refused_naming_the_key() {
    let d = tmp("test", "bad-sweep");
    let base = "seed = 1\nlevels = [0.0]\nrealisations = 1\ncracks = [3]\n[scene]\nlattice = \"honeycomb\"\nnx = 10\n[sweep]\n";
    for (sweep, key, why) in [
        ("alpha = [1e-3, 1e-3]", "sweep.alpha", "appears twice"),
        ("alpah = [1e-3]", "sweep.alpah", "unknown field"),
        ("seed = [1, 2]", "sweep.seed", "set by the study"),
        ("damping_rate_per_s = 3e5", "sweep.damping_rate_per_s", "list"),
        ("nx = [\"ten\"]", "sweep", "invalid type"),
    ] {
        let s = write(&d, "s.toml", &format!("{base}{sweep}\n"));
        let o = run_study(&s, &d.join("out"), &[]);
        assert_refused(&o, "s.toml", key);
        assert!(String::from_utf8_lossy(&o.stderr).contains(why), "{sweep}: {}", String::from_utf8_lossy(&o.stderr));
    }
}

#[test]
fn convention_studies_run_quick() {
    let d = tmp("test", "conventions");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let h = d.join("honeycomb");
    let o = brittle().arg("study").arg(root.join("studies/honeycomb-conventions.toml")).arg("--quick").arg("--out").arg(&h).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // 6 conventions × (1 regular + 3 perturbed) × 2 crack lengths.
    assert_eq!(std::fs::read_to_string(h.join("runs.csv")).unwrap().lines().count(), 1 + 48);
    let tests = std::fs::read_to_string(h.join("level-tests.csv")).unwrap();
    assert_eq!(tests.lines().count(), 1 + 6 * 2, "regular against 0.16 at each length within each convention");
    let m = d.join("hammer");
    let o = brittle().arg("study").arg(root.join("studies/hammer-conventions.toml")).arg("--quick").arg("--out").arg(&m).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(m.join("conventions.csv")).unwrap();
    assert!(csv.starts_with("sweep.alpha,sweep.damping_rate_per_s,sweep.load_zone_spacings,status,initiation_us,burst_over_c2,paper_burst_over_c2"));
    assert_eq!(csv.lines().count(), 1 + 12);
    assert!(m.join("crack-growth-S11.svg").is_file() && m.join("crack-S0.svg").is_file());
}

/// A table piped into a reader that stops early (`brittle properties … | head -1`) ends the
/// command quietly: it used to panic with "failed printing to stdout: Broken pipe".
#[test]
fn a_closed_pipe_ends_a_command_without_a_panic() {
    let mut child = brittle()
        .args(["properties", "studies/scenes/strip-honeycomb.toml", "--cells", "4", "--cells", "8"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The reader goes away before the table is printed (the measurement takes milliseconds
    // more than this), so the first line meets a closed pipe.
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains("panicked"), "{err}");
    use std::os::unix::process::ExitStatusExt;
    assert_eq!(out.status.signal(), Some(libc::SIGPIPE), "ended by the closed pipe: {:?}", out.status);
}
