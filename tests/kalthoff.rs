//! End-to-end tests of the Kalthoff–Winkler scene and study: the same tables on one thread and
//! two, the documented outputs, one-line refusals naming file and key.

mod common;
use common::*;
use std::path::Path;

const QUICK_STUDY: &str = r#"
kind = "kalthoff-winkler"
seed = 3
lattices = ["square", "honeycomb"]
levels = [0.0, 0.16]
realisations = 2
nx_square = 41
nx_honeycomb = 24
[scene]
max_time_s = 60e-6
"#;

#[test]
fn kalthoff_study_tables_are_identical_on_one_and_two_threads() {
    let d = tmp("kalthoff", "threads");
    let s = write(&d, "kw.toml", QUICK_STUDY);
    let (a, b) = (d.join("t1"), d.join("t2"));
    for (out, t) in [(&a, "1"), (&b, "2")] {
        let o = brittle().arg("study").arg(&s).arg("--out").arg(out).args(["--threads", t]).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert_eq!(csv_without_wall(&a.join("runs.csv")), csv_without_wall(&b.join("runs.csv")));
    assert_eq!(std::fs::read(a.join("summary.csv")).unwrap(), std::fs::read(b.join("summary.csv")).unwrap());
    // 2 lattices × (1 regular + 2 perturbed) plates; a summary row per lattice and level.
    assert_eq!(csv_without_wall(&a.join("runs.csv")).len() - 1, 6);
    assert_eq!(csv_without_wall(&a.join("summary.csv")).len() - 1, 4);
    for f in ["runs.parquet", "summary.parquet", "angles.svg", "crack-square-L0.svg", "crack-honeycomb-L0.16.svg", "manifest.json", "progress.log"] {
        assert!(a.join(f).is_file(), "{f} missing");
    }
}

#[test]
fn kalthoff_scene_runs_and_reports_both_angles() {
    let d = tmp("kalthoff", "run");
    let f = write(&d, "kw.toml", "scene = \"kalthoff-winkler\"\nnx = 41\nmax_time_s = 60e-6\n");
    let o = brittle().arg("run").arg(&f).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let angles = v["crack_angle_deg"].as_array().expect("crack_angle_deg");
    assert_eq!(angles.len(), 2);
    // The plate is its own mirror image: the two cracks turn by the same angle.
    let (u, l) = (angles[0].as_f64().expect("upper angle"), angles[1].as_f64().expect("lower angle"));
    assert!((u - l).abs() < 1e-9, "{u} vs {l}");
    // And the angle itself: on this coarse plate (41 particles across, 60 µs) the cracks leave
    // at 66.3° (the 101-particle plate of the shipped study: 72.5°; the experiment about 70°),
    // pinned to 0.5°, about what moving one of the fit's bonds by a spacing turns it.
    assert!((u - 66.30).abs() < 0.5, "upper crack at {u}°, not 66.3°");
    assert_eq!(v["status"], "propagated");
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let o = brittle().arg("check").arg(root.join("studies/scenes/kalthoff-winkler.toml")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn bad_kalthoff_input_gets_one_line_naming_file_and_key() {
    let d = tmp("kalthoff", "bad");
    for (name, text, key) in [
        ("unknown", "scene = \"kalthoff-winkler\"\nnotch_depth = 1\n", "notch_depth"),
        ("notch", "scene = \"kalthoff-winkler\"\nnx = 41\n[plate]\nnotch_length_m = 0.2\n", "notch_length_m"),
        ("offset", "scene = \"kalthoff-winkler\"\nnx = 41\n[plate]\nnotch_offset_m = 0.3\n", "notch_offset_m"),
        ("speed", "scene = \"kalthoff-winkler\"\nimpact_velocity_m_s = 0.0\n", "impact_velocity_m_s"),
        ("rule", "scene = \"kalthoff-winkler\"\nbreak_rule = \"stress\"\n", "break_rule"),
        ("scene", "scene = \"kalthof\"\n", "scene"),
        ("nx", "scene = \"kalthoff-winkler\"\nnx = 3\n", "nx"),
    ] {
        let f = write(&d, &format!("{name}.toml"), text);
        let o = brittle().arg("run").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(&format!("{name}.toml")) && err.contains(key), "{name}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    let s = write(&d, "study.toml", &QUICK_STUDY.replace("[scene]", "[scene]\nlattice = \"square\""));
    let o = brittle().arg("study").arg(&s).arg("--out").arg(d.join("out")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("scene.lattice"), "{err}");
}
