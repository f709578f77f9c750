//! `brittle properties` end to end: the JSON a script reads carries the closed-form-checked
//! numbers, the seeded realisations give the same table on any thread count, and bad input gets
//! one line naming the key with exit status 2.

mod common;
use common::*;

fn json_of(args: &[&str]) -> serde_json::Value {
    let o = brittle().arg("properties").args(args).arg("--json").output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn honeycomb_with_eight_beams_per_wall_bends_and_json_carries_it() {
    let d = tmp("properties", "eight");
    let f = write(&d, "hc.toml", "lattice = \"honeycomb\"\nwall_segments = 8\n");
    let j = json_of(&[f.to_str().unwrap(), "--cells", "2,3"]);
    let exact = j["closed_forms"][0]["e_pa"].as_f64().unwrap();
    let euler = j["closed_forms"][2]["e_pa"].as_f64().unwrap();
    // The discrete wall of 8 beams is the Timoshenko wall with 63/64 of its bending: within 3 %
    // of the Euler-Bernoulli wall's E (shear adds 2.6 (t/l)² = 2.6 % of compliance).
    assert!((exact / euler - 1.0).abs() < 0.03, "{exact} vs {euler}");
    for row in j["rows"].as_array().unwrap() {
        let e1 = row["mean"]["e1_pa"].as_f64().unwrap();
        assert!((e1 / exact - 1.0).abs() < 1e-9, "E1 {e1} against {exact}");
        let (nu, nu_exact) = (row["mean"]["nu12"].as_f64().unwrap(), j["closed_forms"][0]["nu"].as_f64().unwrap());
        assert!((nu - nu_exact).abs() < 1e-9 && nu > 0.96, "nu12 {nu} against {nu_exact}");
    }
}

#[test]
fn perturbed_cells_are_the_same_on_one_and_two_threads() {
    let d = tmp("properties", "threads");
    let f = write(&d, "hc.toml", "lattice = \"honeycomb\"\nperturbation = 0.16\n");
    let run = |t: &str| {
        let o = brittle().env("RAYON_NUM_THREADS", t).args(["properties", f.to_str().unwrap(), "--cells", "4", "--realisations", "6", "--json"]).output().unwrap();
        assert!(o.status.success());
        o.stdout
    };
    let (a, b) = (run("1"), run("2"));
    assert_eq!(a, b);
    let j: serde_json::Value = serde_json::from_slice(&a).unwrap();
    // Perturbation softens the honeycomb: its mean E1 below the regular one by more than two
    // standard errors of the six realisations.
    let row = &j["rows"][0];
    let (mean, sd) = (row["mean"]["e1_pa"].as_f64().unwrap(), row["sd"]["e1_pa"].as_f64().unwrap());
    let regular = j["closed_forms"][0]["e_pa"].as_f64().unwrap();
    assert!(regular - mean > 2.0 * sd / 6f64.sqrt(), "{mean} ± {sd} against {regular}");
}

#[test]
fn bad_input_names_the_key() {
    let d = tmp("properties", "bad");
    for (text, extra, want) in [
        ("lattice = \"honeycomb\"\nwall_segments = 0\n", "", "wall_segments: must be at least 1"),
        ("lattice = \"honeycomb\"\nwall_segments = 500\n", "", "wall_segments: 500 beams per wall is above the limit of 64"),
        ("lattice = \"honeycomb\"\n", "1", "--cells: 1 repeat units across is too small to measure"),
        ("kind = \"hammer\"\n", "", "kind: properties reads a strip scene's or study's lattice"),
    ] {
        let f = write(&d, "f.toml", text);
        let mut c = brittle();
        c.arg("properties").arg(&f);
        if !extra.is_empty() {
            c.args(["--cells", extra]);
        }
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(want) && err.contains("f.toml"), "{err}");
    }
}
