//! Bad input of the arrest rule and the break instant (issue 41): a misspelt rule or instant,
//! a rule given twice, a certified arrest on a boundary that moves, a time step above the
//! stability limit under the resolved instant: one line naming the file and the key, exit 2.

mod common;

use common::{brittle, tmp, write};

fn refused(name: &str, text: &str, key: &str) {
    let d = tmp("arrest_input", name);
    let p = write(&d, &format!("{name}.toml"), text);
    let out = brittle().arg("check").arg(&p).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{name}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    assert!(err.contains(&p.display().to_string()) && err.contains(key), "{name}: {err}");
}

#[test]
fn a_misspelt_rule_or_instant_and_a_step_over_the_limit_are_refused_in_one_line() {
    let strip = "lattice = \"square\"\nnx = 40\n";
    refused("rule", &format!("{strip}[stop]\narrested_after = \"certifed\"\n"), "stop.arrested_after");
    refused("twice", &format!("{strip}[stop]\narrested_after = \"certified\"\narrest_window_s = 1e-4\n"), "stop.arrested_after");
    refused("instant", &format!("{strip}break_instant = \"resolvd\"\n"), "break_instant");
    refused("limit", &format!("{strip}break_instant = \"resolved\"\ndt_fraction = 1.5\n"), "dt_fraction");
}

#[test]
fn a_certified_arrest_on_a_moving_boundary_is_refused() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/scenes/compact-tension.toml");
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains("rate_m_per_s"), "the compact-tension specimen is pulled at a rate");
    let moved = text.replacen("[stop]\n", "[stop]\narrested_after = \"certified\"\n", 1);
    refused("moving", &moved, "stop.arrested_after");
}
