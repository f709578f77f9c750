//! The drop hammer: the whole system's momentum balance, and a crack that initiates at the notch.

use brittle_core::hammer::{run_hammer, HammerScene};

#[test]
fn hammer_and_lattice_momentum_balance_the_support_impulse() {
    // Undamped, so no force outside the lattice but the rollers' (beam forces are equal and
    // opposite, the hammer's reaction is the lattice's push on its contact particles): the
    // lattice's momentum at the end plus the hammer's change equals the impulse the rollers
    // gave, each side summed from its own place (the state's Σ m·v_y; the hammer's velocity; the
    // rollers' cancelled forces). Velocities live at half steps and change by exactly F·Δt/m,
    // so the balance holds to round-off of ~1e4 particles' momenta over ~900 steps: 1e-12 of
    // the hammer's momentum change measured 9e-14. A beam force that is not equal and opposite,
    // a roller that leaks, or a reaction taken from the wrong particles opens it.
    let sc = HammerScene { nx: 110, max_time_s: 150e-6, damping_rate_per_s: 0.0, ..Default::default() };
    let r = run_hammer(&sc).unwrap();
    assert!(r.steps > 500, "{} steps", r.steps);
    assert!(r.reaction_impulse_n_s > 0.0, "the beam must push the hammer up");
    let lhs = r.lattice_momentum_n_s + r.hammer_momentum_change_n_s;
    let err = (lhs - r.support_impulse_n_s).abs() / r.hammer_momentum_change_n_s.abs();
    assert!(err < 1e-12, "lattice {:.6e} + hammer {:.6e} = {lhs:.6e} against the supports' {:.6e} ({err:.1e})", r.lattice_momentum_n_s, r.hammer_momentum_change_n_s, r.support_impulse_n_s);
    // Not a trivial balance: the lattice has picked up momentum and the supports push back.
    assert!(r.lattice_momentum_n_s.abs() > 0.01 * r.hammer_momentum_change_n_s.abs() && r.support_impulse_n_s > 0.0);
    // The external work of the moving boundary closes the ledger like everything else.
    assert!(r.ledger.external_j > 0.0);
    assert!(r.max_ledger_closure < 1e-6, "ledger closure {:.2e}", r.max_ledger_closure);
    // The crack starts at the notch tip (a0 = 0.29 h), not under the hammer.
    let first = *r.tip_len_m.first().expect("no initiation within 150 µs");
    assert!(first > r.a0_m && first < r.a0_m + 3.0 * r.spacing_m, "first crack growth at {first} m");
}

#[test]
fn hammer_scene_values_that_would_panic_are_refused() {
    // Each of these used to panic (remainder by zero, an index out of bounds, an underflow).
    use brittle_core::CoreError;
    let d = HammerScene { nx: 40, ..Default::default() };
    for (sc, key) in [
        (HammerScene { sample_every: 0, ..d.clone() }, "sample_every"),
        (HammerScene { contact_particles: 0, ..d.clone() }, "contact_particles"),
        (HammerScene { contact_particles: 41, ..d.clone() }, "contact_particles"),
        (HammerScene { nx: 41, ..d.clone() }, "nx"),
        (HammerScene { max_time_s: f64::NAN, ..d.clone() }, "max_time_s"),
        (HammerScene { notch_depth_over_h: 0.95, ..d.clone() }, "notch_depth_over_h"),
    ] {
        match run_hammer(&sc) {
            Err(CoreError::Bad { key: k, reason }) => assert_eq!(k, key, "{reason}"),
            other => panic!("{key}: not refused: {:?}", other.map(|r| r.status)),
        }
    }
}
