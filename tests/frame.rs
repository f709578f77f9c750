//! The frame element end to end: the shipped frame plate against the same plate with eight of
//! the paper's beams a wall under the stress rule, one and two threads alike, and its bad input.
//!
//! The dynamic comparison's tolerance: the eight-beam wall's bending compliance is 1/64 = 1.6 %
//! below the continuous wall's (closed_form), and it spreads its mass along the wall where the
//! frame lumps it at the joints; together they move the first break by a few percent (2.5 %
//! measured), so 4 % is asked. The first broken wall must be the same: the eight-beam wall
//! breaks in its end beam, whose midpoint lies 7/16 of the wall's length from the frame wall's
//! midpoint, along the wall.

mod common;

use common::{brittle, tmp, write};

fn run_json(path: &std::path::Path) -> serde_json::Value {
    let out = brittle().args(["run", path.to_str().unwrap(), "--json"]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn plate() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/studies/scenes/frame-honeycomb-pull.toml")).unwrap()
}

#[test]
fn frame_walls_break_where_and_when_eight_beams_a_wall_do() {
    let d = tmp("frame", "dynamic");
    let text = plate();
    let frame = run_json(&write(&d, "frame.toml", &text));
    let eight = run_json(&write(&d, "eight.toml", &text.replace("\nelement = \"frame\"\n", "\nwall_segments = 8\n")));
    let first = |j: &serde_json::Value| {
        let b = &j["breaks"][0];
        (b["t_s"].as_f64().unwrap(), b["x_m"].as_f64().unwrap(), b["y_m"].as_f64().unwrap())
    };
    let (tf, xf, yf) = first(&frame);
    let (t8, x8, y8) = first(&eight);
    let l = frame["spacing_m"].as_f64().unwrap();
    let apart = (x8 - xf).hypot(y8 - yf);
    assert!((apart - 7.0 / 16.0 * l).abs() < 1e-6 * l, "first breaks {apart:e} m apart, the same wall's end beam is 7/16 L = {:e}", 7.0 / 16.0 * l);
    // At the pre-crack's tip (x = 7 mm, the crack line at y = 10 mm), within a cell.
    assert!((xf - 0.007).abs() < 2.0 * l && (yf - 0.01).abs() < 1.5 * l, "first break at ({xf}, {yf}), not at the tip");
    assert!(((tf - t8) / t8).abs() < 0.04, "first break at {tf:e} s (frame) and {t8:e} s (eight beams)");
    // One element a wall: fewer particles, a step ten times longer.
    let (pf, p8) = (frame["particles"].as_f64().unwrap(), eight["particles"].as_f64().unwrap());
    assert!(p8 / pf > 10.0, "{pf} and {p8} particles");
    let ratio = frame["dt_crit_s"].as_f64().unwrap() / eight["dt_crit_s"].as_f64().unwrap();
    assert!(ratio > 8.0, "Δt_crit frame / eight beams = {ratio}");
}

#[test]
fn a_frame_plate_is_the_same_on_one_and_two_threads() {
    // The step's tiles on a serial pool and on two rayon threads: every field of the record
    // but the wall clock, and every break, bit for bit.
    let (one, two) = common::specimen_on_one_and_two_threads(&plate(), "frame-honeycomb-pull.toml", true);
    assert!(one["broken_bonds"].as_u64().unwrap() > 0, "the plate broke no wall");
    assert_eq!(one, two);
}

#[test]
fn frame_and_stress_rule_bad_input_is_refused_in_one_line() {
    let d = tmp("frame", "bad");
    let text = plate();
    for (name, from, to, key) in [
        ("element", "\nelement = \"frame\"\n", "\nelement = \"frmae\"\n", "element"),
        ("kappa-high", "\nelement = \"frame\"\n", "\nelement = \"frame\"\nkappa = 1.2\n", "lattice.kappa"),
        ("kappa-zero", "\nelement = \"frame\"\n", "\nelement = \"frame\"\nkappa = 0.0\n", "lattice.kappa"),
        ("kappa-paper", "\nelement = \"frame\"\n", "\nkappa = 0.9\n", "lattice.kappa"),
        ("segments", "\nelement = \"frame\"\n", "\nelement = \"frame\"\nwall_segments = 4\n", "lattice.wall_segments"),
        ("strength-negative", "strength_pa = 400e6", "strength_pa = -1.0", "fracture.strength_pa"),
        ("strength-nan", "strength_pa = 400e6", "strength_pa = nan", "fracture.strength_pa"),
        ("strength-missing", "strength_pa = 400e6", "", "fracture.strength_pa"),
        ("psi0-from", "strength_pa = 400e6", "strength_pa = 400e6\npsi0_from = \"strip\"", "fracture.psi0_from"),
        ("strength-energy", "break_rule = \"stress\"", "break_rule = \"energy\"", "fracture.strength_pa"),
    ] {
        let p = write(&d, &format!("{name}.toml"), &text.replace(from, to));
        let out = brittle().args(["run", p.to_str().unwrap()]).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
        assert!(err.contains(key) && err.contains(&format!("{name}.toml")), "{name}: {err}");
    }
}
