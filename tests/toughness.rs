//! `brittle toughness` end to end: the committed lattice-toughness table is what the command
//! gives today (one row rerun), and bad input gets one line and exit 2.

mod common;

use common::{brittle, tmp, write};

#[test]
fn a_committed_toughness_row_is_what_the_command_gives() {
    let root = env!("CARGO_MANIFEST_DIR");
    let o = brittle().current_dir(root).args(["toughness", "studies/toughness/honeycomb-frame.toml", "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let got = j["rows"][0]["k_ic_over_sigma_f_sqrt_l"].as_f64().unwrap();
    let table = std::fs::read_to_string(format!("{root}/results/lattice-toughness/toughness.csv")).unwrap();
    let mut lines = table.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let row: Vec<&str> = lines.map(|l| l.split(',').collect::<Vec<_>>()).find(|r| r[col("lattice")] == "honeycomb-frame" && r[col("t_over_l")] == "0.1").unwrap();
    let want: f64 = row[col("k_ic_over_sigma_f_sqrt_l")].parse().unwrap();
    assert!((got - want).abs() <= 1e-12 * want, "{got} against the committed {want}");
    // The first wall at the tip, beside the crack line's cell (a vertical pitch of 1.5 L).
    assert!((j["rows"][0]["first_break"][1].as_f64().unwrap().abs() - 1.5).abs() < 1e-9);
}

#[test]
fn toughness_bad_input_is_refused_in_one_line() {
    let d = tmp("toughness", "bad");
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/studies/toughness/triangular-frame.toml")).unwrap();
    let square = write(&d, "square.toml", &text.replace("kind = \"triangular\"", "kind = \"square\""));
    let no_rule = write(&d, "energy.toml", &text.replace("break_rule = \"stress\"\nstrength_pa = 400e6", "break_rule = \"energy\""));
    let nx = write(&d, "nx.toml", &text.replace("spacing_m = 1e-3", "nx = 20"));
    let good = write(&d, "good.toml", &text);
    for (args, key) in [
        (vec![good.to_str().unwrap(), "--radius-cells", "5"], "--radius-cells"),
        (vec![square.to_str().unwrap()], "lattice.kind"),
        (vec![no_rule.to_str().unwrap()], "fracture"),
        (vec![nx.to_str().unwrap()], "lattice.spacing_m"),
        (vec![good.to_str().unwrap(), good.to_str().unwrap()], "--widths"),
        (vec![good.to_str().unwrap(), "--widths", "0.1,-1"], "--widths"),
        (vec![good.to_str().unwrap(), "--widths", "0.1", "--grow", "3", "--out", d.to_str().unwrap()], "--grow"),
        (vec![good.to_str().unwrap(), "--levels", "0,0.1", "--convergence"], "--convergence"),
    ] {
        let o = brittle().arg("toughness").args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(key), "{args:?}: {err}");
    }
}

#[test]
fn the_committed_disorder_table_is_what_the_command_gives_and_a_realisation_is_the_seeds() {
    // The triangular lattice's level 0.08 rerun (10 realisations, 10 breaks each): the same
    // means as results/toughness-disorder/, to round-off — the realisations are the study
    // seed's draws, the same on every run.
    let root = env!("CARGO_MANIFEST_DIR");
    let o = brittle().current_dir(root).args(["toughness", "studies/toughness/triangular-frame.toml", "--levels", "0,0.08", "--realisations", "10", "--grow", "10", "--json"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let got: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let committed: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(format!("{root}/results/toughness-disorder/triangular-frame.json")).unwrap()).unwrap();
    let level = |j: &serde_json::Value, l: f64| j["levels"].as_array().unwrap().iter().find(|r| r["level"].as_f64() == Some(l)).unwrap().clone();
    for l in [0.0, 0.08] {
        let (a, b) = (level(&got, l), level(&committed, l));
        for k in ["k_ic_mean_pa_sqrt_m", "k_r_mean_pa_sqrt_m", "e_star_pa"] {
            let (x, y) = (a[k].as_f64().unwrap(), b[k].as_f64().unwrap());
            assert!((x - y).abs() <= 1e-12 * y, "level {l}: {k} {x} against the committed {y}");
        }
    }
    // The finding the book quotes: disorder raises the triangular lattice's resistance.
    let (r0, r8) = (level(&committed, 0.0)["k_r_mean_pa_sqrt_m"].as_f64().unwrap(), level(&committed, 0.08)["k_r_mean_pa_sqrt_m"].as_f64().unwrap());
    assert!(r8 > 1.05 * r0 && level(&committed, 0.08)["k_r_welch_p_vs_regular"].as_f64().unwrap() < 0.01);
}
