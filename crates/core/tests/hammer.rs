//! The drop hammer: its momentum balance, and a crack that initiates at the notch.

use brittle_core::hammer::{run_hammer, HammerScene};

#[test]
fn hammer_momentum_balance_matches_reaction_impulse() {
    // m_h·(v_h − v_I) must equal Σ F_r·Δt, summed independently (from the lattice forces on the
    // contact particles seen after each step), to round-off: the two sums add the same terms,
    // ~1e-16 relative each, over ~600 steps.
    let sc = HammerScene { nx: 110, max_time_s: 150e-6, ..Default::default() };
    let r = run_hammer(&sc).unwrap();
    assert!(r.steps > 500, "{} steps", r.steps);
    assert!(r.reaction_impulse_n_s > 0.0, "the beam must push the hammer up");
    let err = (r.hammer_momentum_change_n_s - r.reaction_impulse_n_s).abs() / r.reaction_impulse_n_s;
    assert!(err < 1e-12, "momentum {:.6e} vs impulse {:.6e}", r.hammer_momentum_change_n_s, r.reaction_impulse_n_s);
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
