//! The crack-speed strip end to end (`delta_opening`): the stored energy G the lattice holds
//! against the strip's closed form for its grips, the Griffith energy Γ_G against the walls'
//! closed form, the static crack trapped below its initiation Δ and running from its tip
//! above it, one and two threads alike, and the load's bad input.
//!
//! Tolerances. The square grid of the paper's beams (width l0, ν* = 0) under sliding grips is
//! uniformly stretched, so G = E·v²/(4h) per column holds to round-off once the far-field
//! band's count of columns (n columns in a band of length b: the factor n·l0/b) is allowed for;
//! 1e-9 is asked of the 4e-13 seen. The bending honeycomb's G = E1*·v²/(4h) (sliding grips: no
//! 1/(1 − ν*²) factor, which at ν* = 0.96 would be 13×) holds to its boundary cells: the rows
//! at the grips are half cells, one in 40 rows each side, and the band cuts a cell pitch into
//! the walls it counts; 0.05 % is seen and 0.5 % (a fifth of the boundary row's share) asked.

mod common;

use common::{brittle, tmp, write};
use serde_json::Value;

fn run_json(path: &std::path::Path) -> Value {
    let out = brittle().args(["run", path.to_str().unwrap(), "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn scene(name: &str) -> String {
    std::fs::read_to_string(format!("{}/studies/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn crack(r: &Value) -> &Value {
    r["measurements"].as_array().unwrap().iter().find(|m| m["kind"] == "crack").unwrap()
}

#[test]
fn the_square_strip_holds_its_closed_form_g_and_griffith_energy_and_traps_a_crack_below_initiation() {
    let d = tmp("speed", "square-trapped");
    let r = run_json(&write(&d, "s.toml", &scene("speed-strip-square")));
    let c = crack(&r);
    let f = &c["far_field"];
    let l0 = r["spacing_m"].as_f64().unwrap();
    // Γ_G = Ψ0·A·l0 per wall over one pitch l0 of line and the thickness: Ψ0 times the beam's
    // width, which the paper's square grid makes l0.
    let griffith = f["griffith_j_m2"].as_f64().unwrap();
    assert!((griffith / (98e3 * l0) - 1.0).abs() < 1e-12, "Γ_G {griffith}");
    // G = E·v²/(4h) with 2h the lattice's height (161 particles a row), times the band's
    // columns over its length in pitches.
    let rows = r["particles"].as_u64().unwrap() / 161;
    let two_h = (rows - 1) as f64 * l0;
    let v = r["critical_opening_m"].as_f64().unwrap();
    let [lo, hi] = [f["band_m"][0].as_f64().unwrap(), f["band_m"][1].as_f64().unwrap()];
    let columns = ((hi / l0).ceil() - (lo / l0).ceil()) as f64;
    let want = 196e9 * v * v / (2.0 * two_h) * columns * l0 / (hi - lo);
    let g = 2.0 * f["gamma_f_j_m2"].as_f64().unwrap();
    assert!((g / want - 1.0).abs() < 1e-9, "G {g} against {want}");
    // And G is the Δ² = 2.25 the file asks, to the opening's tolerance (1e-4).
    assert!((g / (2.25 * griffith) - 1.0).abs() < 1e-4);
    // Trapped: nothing breaks; the most loaded wall is the tip's and breaks at Δ_init ∈ (1.5, 2.5).
    assert_eq!(r["broken_bonds"], 0);
    assert_eq!(r["status"], "arrested");
    let tip = &c["static_tip"];
    assert!(tip["along_m"].as_f64().unwrap().abs() < 1e-9 && tip["across_m"].as_f64().unwrap().abs() < 1e-9, "{tip}");
    let di = tip["delta_initiation"].as_f64().unwrap();
    assert!(di > 1.5 && di < 2.5, "Δ_init {di}");
}

#[test]
fn released_above_initiation_the_square_strip_runs_from_its_tip_alike_on_one_and_two_threads() {
    let text = scene("speed-strip-square").replace("delta = 1.5", "delta = 2.5");
    let (one, two) = common::specimen_on_one_and_two_threads(&text, "speed-strip-square.toml", false);
    assert_eq!(one, two);
    assert_eq!(one["status"], "propagated");
    assert_eq!(one["off_crack_broken"], 0);
    let first = &crack(&one)["first_break"];
    assert_eq!(first["at_tip"], true, "{first}");
    assert_eq!(first["bonds"], 1, "{first}");
    // Faster than the grid's long-wave shear speed, as the paper's square-grid strip runs.
    let v = crack(&one)["window"]["velocity_m_s"].as_f64().unwrap();
    assert!(v > one["c2_lattice_m_s"].as_f64().unwrap(), "{v}");
    // And the committed study's regular run at Δ = 2.5 is this run: results/ are current.
    let table = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/results/speed-curves-square/runs.csv")).unwrap();
    let mut lines = table.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap_or_else(|| panic!("no column {n}"));
    let row: Vec<&str> = lines.map(|l| l.split(',').collect::<Vec<_>>()).find(|r| r[col("sweep.loads[0].delta_opening.delta")] == "2.5" && r[col("level")] == "0.0").unwrap();
    let committed: f64 = row[col("crack.window_velocity_m_s")].parse().unwrap();
    assert!((v / committed - 1.0).abs() < 1e-12, "{v} against the committed {committed}");
}

#[test]
fn the_bending_honeycomb_strip_stores_e1_v2_over_4h_without_the_clamped_factor() {
    // Regression (issue 43): this strip's static pre-load stalled at 1.4e-10 of the largest
    // bond force, the round-off of walls whose axial and bending stiffnesses lie 12·(L/t)²
    // apart, and the run was refused after 30 Newton iterations; a stalled residual below
    // 1e-8 now ends the iteration.
    let d = tmp("speed", "honeycomb-g");
    let text = scene("speed-strip-honeycomb-frame").replace("delta = 1.5", "delta = 1.1");
    let p = write(&d, "h.toml", &text);
    let r = run_json(&p);
    assert!(r["preload"]["residual"].as_f64().unwrap() <= 1e-8);
    let props = brittle().args(["properties", p.to_str().unwrap(), "--json"]).output().unwrap();
    assert!(props.status.success(), "{}", String::from_utf8_lossy(&props.stderr));
    let props: Value = serde_json::from_slice(&props.stdout).unwrap();
    let cell = &props["closed_forms"][0];
    let (e1, nu) = (cell["e_pa"].as_f64().unwrap(), cell["nu"].as_f64().unwrap());
    assert!(nu > 0.95, "ν* {nu}");
    let f = &crack(&r)["far_field"];
    let v = r["critical_opening_m"].as_f64().unwrap();
    let g = 2.0 * f["gamma_f_j_m2"].as_f64().unwrap();
    let sliding = e1 * v * v / (4.0 * 0.03);
    assert!((g / sliding - 1.0).abs() < 5e-3, "G {g} against E1·v²/4h {sliding}");
    // Γ_G: one wall of length L a pitch √3·L, at σ_f in pure tension: t·σ_f²/(2√3·E), t = L/10.
    let griffith = f["griffith_j_m2"].as_f64().unwrap();
    let want = 0.1 * r["spacing_m"].as_f64().unwrap() * 400e6 * 400e6 / (2.0 * 3f64.sqrt() * 196e9);
    assert!((griffith / want - 1.0).abs() < 1e-9, "Γ_G {griffith} against {want}");
    // Below its initiation Δ (about 1.23) the crack stays.
    assert_eq!(r["broken_bonds"], 0);
    assert!(crack(&r)["static_tip"]["delta_initiation"].as_f64().unwrap() > 1.1);
}

#[test]
fn delta_opening_bad_input_is_refused_in_one_line() {
    let d = tmp("speed", "bad");
    let text = scene("speed-strip-square");
    let cases = [
        ("zero", text.replace("delta = 1.5", "delta = 0.0"), "loads[0].delta_opening.delta"),
        ("negative", text.replace("delta = 1.5", "delta = -2.0"), "loads[0].delta_opening.delta"),
        ("nan", text.replace("delta = 1.5", "delta = nan"), "loads[0].delta_opening.delta"),
        ("gamma", text.replace("delta = 1.5", "delta = 1.5, gamma_j_m2 = -1.0"), "loads[0].delta_opening.gamma_j_m2"),
        ("preload", text.replace("psi0_from = \"value\"\npsi0_j_m3 = 98e3", "psi0_from = \"preload\""), "loads[0].delta_opening"),
        ("no-far-field", text.replace("far_field = [0.25, 0.75]\n", ""), "loads[0].delta_opening"),
        ("two-loads", text.replace("delta = 1.5 }", "delta = 1.5 }\nvalue_m = 1e-5"), "loads[0]"),
        ("short", text.replace("to_m = [0.063, 0.03075]", "to_m = [0.03, 0.03075]"), "loads[0].delta_opening.precrack"),
        ("no-precrack", text.replace("precrack = \"crack\", factor", "precrack = \"crak\", factor"), "loads[0].delta_opening.precrack"),
    ];
    for (name, t, key) in cases {
        assert_ne!(t, text, "{name}: the replacement did not apply");
        let p = write(&d, &format!("{name}.toml"), &t);
        // `check` refuses what `run` would, with the same line.
        for cmd in ["check", "run"] {
            let o = brittle().args([cmd, p.to_str().unwrap()]).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{cmd} {name}: {err}");
            assert_eq!(err.trim().lines().count(), 1, "{cmd} {name}: {err}");
            assert!(err.contains(key) && err.contains(&format!("{name}.toml")), "{cmd} {name}: {err}");
        }
    }
}

#[test]
fn the_committed_speed_curves_table_is_what_the_committed_studies_give() {
    // `brittle speed-curves` over the shipped crack-speed studies' summaries rewrites
    // results/speed-curves/speed-curves.csv as committed: the combined view is current.
    let root = env!("CARGO_MANIFEST_DIR");
    let d = tmp("speed", "curves");
    let studies = ["square", "triangular", "honeycomb-paper", "honeycomb-frame", "honeycomb-frame-damped", "foam"];
    let dirs: Vec<String> = studies.iter().map(|s| format!("{root}/results/speed-curves-{s}")).collect();
    let o = brittle().arg("speed-curves").args(&dirs).arg("--out").arg(&d).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got = std::fs::read_to_string(d.join("speed-curves.csv")).unwrap();
    let want = std::fs::read_to_string(format!("{root}/results/speed-curves/speed-curves.csv")).unwrap();
    assert_eq!(got.replace(&format!("{root}/results/"), ""), want);
    // A folder that is not a crack-speed study is refused in one line naming it.
    let o = brittle().arg("speed-curves").arg(format!("{root}/results/regular-square")).arg("--out").arg(&d).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.trim().lines().count() == 1 && err.contains("regular-square"), "{err}");
}
