//! The certified arrest (issue 41): a forecast of the relaxation that is left once a crack has
//! stopped may end a run early, and must never end one that had more to break.

mod common;

use brittle_core::bond::bond_energy;
use brittle_core::certify::{forecast, FORECAST_MAX_RATIO};
use brittle_core::specimen::model::ArrestRule;
use brittle_core::statics::solve_static;
use brittle_core::*;
use common::*;

/// A small square grid with its top and bottom rows held, the top pulled up by `lift_m`, at its
/// static state; every bond with a free end given the threshold its energy over `ratio`.
fn held_square(lift_m: f64, ratio: f64) -> brittle_core::system::System {
    let l = small_square(9, 2);
    let mut s = system(&l);
    let (ymin, ymax) = l.y.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| (a.min(y), b.max(y)));
    for p in 0..s.particles() {
        if (l.y[p] - ymin).abs() < 1e-9 || (l.y[p] - ymax).abs() < 1e-9 {
            s.prescribe(p);
            if (l.y[p] - ymax).abs() < 1e-9 {
                s.uy[p] = lift_m;
            }
        }
    }
    solve_static(&mut s, 1e-12, 50).unwrap();
    let ks: Vec<usize> = s.intact().collect();
    for k in ks {
        let (i, j) = s.ends(k);
        let e = bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
        // A bond between two held particles carries no energy: it is left unbreakable.
        s.bphi_crit[k] = if s.is_prescribed(i) && s.is_prescribed(j) { f64::INFINITY } else { e / ratio };
    }
    s
}

#[test]
fn a_lattice_at_rest_in_its_static_state_is_certified_at_once_and_one_near_its_threshold_never() {
    // At rest in its static state nothing is left to relax: the energy above the static state
    // is zero to the static solve's precision (1e-12 of the largest force, squared: far below
    // 1e-12 of the stored energy), and the forecast ends before its first step.
    let s = held_square(1e-4, 0.5);
    let c = forecast(&s, &[], 3e5, 1e-4);
    assert!(c.certified, "{c:?}");
    assert_eq!(c.steps, 0);
    assert!(c.available_j <= 1e-12 * s.strain_energy(), "{c:?}");
    // Every bond's Φ/Φ_crit is the ratio set, to the static solve's precision.
    assert!((c.max_ratio - 0.5).abs() < 1e-9, "{c:?}");
    // The same lattice with its bonds at 95 % of their thresholds: above the forecast's limit.
    let s = held_square(1e-4, 0.95);
    let c = forecast(&s, &[], 3e5, 1e-4);
    assert!(!c.certified && c.max_ratio > FORECAST_MAX_RATIO, "{c:?}");
    // Without damping nothing settles: never certified.
    let s = held_square(1e-4, 0.5);
    assert!(!forecast(&s, &[], 0.0, 1e-4).certified);
}

#[test]
fn a_disturbed_lattice_is_forecast_to_settle_and_certified_only_with_room_to_spare() {
    // The static lattice given a velocity field: the energy above the static state is the
    // kinetic energy, and the forecast steps until the energy bound holds.
    let mut s = held_square(1e-4, 0.3);
    let static_j = s.strain_energy();
    for p in 0..s.particles() {
        if !s.is_prescribed(p) {
            s.vy[p] = 0.05 * ((p % 7) as f64 - 3.0);
        }
    }
    let kinetic = s.kinetic_energy();
    assert!(kinetic > 1e-3 * static_j);
    let c = forecast(&s, &[], 3e5, 1e-4);
    // The linear model's energy above u_s is the kinetic energy (the state is u_s).
    assert!((c.available_j - kinetic).abs() <= 1e-9 * kinetic, "{c:?} against {kinetic}");
    assert!(c.steps > 0, "{c:?}");
    assert_eq!(c.certified, c.max_ratio <= FORECAST_MAX_RATIO, "{c:?}");
}

/// The regular honeycomb strip at pre-crack `cells` under the arrest rule `rule`.
fn strip(cells: usize, rule: ArrestRule) -> RunResult {
    let mut sc = small_strip(LatticeKind::Honeycomb, 46, cells, 0.1, 3e5);
    sc.stop.arrested_after = Some(rule);
    run_strip(&sc).unwrap()
}

#[test]
fn issue_41_a_certified_arrest_ends_arrested_strips_early_and_moves_no_break() {
    // The relaxation rule waits three slowest relaxation times after the last advance; the
    // certified one ends as soon as the forecast holds. Whatever it saves, every status and
    // every count of broken bonds must be the relaxation rule's. The paper's 46-cell strip at 10
    // and 20 cells arrests (results/regular-honeycomb); measured: 13 773 → 2 428 and 14 451 →
    // 3 366 steps, one check each. (On a 24-cell strip the arrested tip wall stands at 0.93 of its
    // threshold, past the forecast's limit, and the run rightly waits the relaxation out.)
    let mut saved = 0;
    for cells in [10, 20] {
        let (a, b) = (strip(cells, ArrestRule::Relaxation), strip(cells, ArrestRule::Certified));
        assert_eq!((a.status, a.broken_bonds, a.off_crack_broken, a.crack_bonds, a.max_branches), (b.status, b.broken_bonds, b.off_crack_broken, b.crack_bonds, b.max_branches), "{cells} cells");
        assert!(b.steps <= a.steps, "{cells} cells: {} > {}", b.steps, a.steps);
        if b.arrest_certified {
            assert_eq!(b.status, Status::Arrested);
            saved += 1;
            assert!(2 * b.steps < a.steps, "{cells} cells: {} against {}", b.steps, a.steps);
        }
    }
    assert_eq!(saved, 2, "an arrested strip was not certified");
}
