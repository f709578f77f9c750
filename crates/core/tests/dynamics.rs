//! Time stepping: the stable step estimate against bisection, instability caught, energy
//! ledgers closing, and first-order convergence of the crack velocity in Δt.

mod common;
use brittle_core::dynamics::{simulate, Control, StepConfig};
use brittle_core::effects::Effects;
use brittle_core::stability::stability_limit;
use brittle_core::strip::{build_lattice, critical_time_step};
use brittle_core::system::System;
use brittle_core::*;
use common::*;

fn free(l: &Lattice) -> System {
    system(l)
}

/// Small random displacement (linear regime) and optional random velocities.
fn kick(s: &mut System, seed: u64, disp_m: f64, vel_m_s: f64) {
    let mut r = rng(seed);
    for p in 0..s.particles() {
        if s.is_prescribed(p) {
            continue;
        }
        s.ux[p] = uniform(&mut r, -disp_m, disp_m);
        s.uy[p] = uniform(&mut r, -disp_m, disp_m);
        // Rotations of the same order as the strains (l0 ~ 0.03 m here).
        s.phi[p] = uniform(&mut r, -disp_m, disp_m) / 0.03;
        s.vx[p] = uniform(&mut r, -vel_m_s, vel_m_s);
        s.vy[p] = uniform(&mut r, -vel_m_s, vel_m_s);
        s.vphi[p] = uniform(&mut r, -vel_m_s, vel_m_s) / 0.03;
    }
    s.sync_half_angles();
}

fn run(s: &mut System, dt: f64, steps: u64, rate: f64, fracture: bool, bound: f64) -> brittle_core::dynamics::Outcome {
    let cfg = StepConfig { dt_s: dt, effects: Effects { fracture, damping_rate_per_s: rate }, max_steps: steps, ledger_bound: bound, kernel: Default::default() };
    simulate(s, &cfg, &mut [], &mut |_| Control::Continue)
}

/// True when a linear-regime run at `dt` grows its energy a hundredfold within `steps`.
fn blows_up(l: &Lattice, clamp: bool, dt: f64, steps: u64) -> bool {
    let mut s = free(l);
    if clamp {
        for p in 0..s.particles() {
            if l.top_edge[p] || l.bottom_edge[p] {
                s.prescribe(p);
            }
        }
    }
    kick(&mut s, 11, 1e-7, 0.0);
    run(&mut s, dt, steps, 0.0, false, 100.0).unstable.is_some()
}

#[test]
fn dt_crit_estimate_matches_bisection() {
    // Bisection on the step: 3000 steps amplify an unstable mode at 1 % above the limit by
    // ~1.3^3000, so the bracket is sharp; 14 halvings resolve it to 1e-4.
    let cases = [("square", small_square(8, 0), true), ("honeycomb", small_honeycomb(4, 0, 1), true), ("honeycomb-2seg", small_honeycomb(3, 0, 2), false)];
    for (name, l, clamp) in cases {
        let mut s = free(&l);
        if clamp {
            for p in 0..s.particles() {
                if l.top_edge[p] || l.bottom_edge[p] {
                    s.prescribe(p);
                }
            }
        }
        let est = stability_limit(&s, 400).dt_crit_s;
        let (mut lo, mut hi) = (0.5 * est, 2.0 * est);
        assert!(!blows_up(&l, clamp, lo, 3000) && blows_up(&l, clamp, hi, 3000));
        for _ in 0..14 {
            let mid = 0.5 * (lo + hi);
            if blows_up(&l, clamp, mid, 3000) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let found = 0.5 * (lo + hi);
        let rel = (est - found).abs() / found;
        // 14 halvings of [0.5, 2]·est leave an interval of 1.5·2⁻¹⁴ = 9.2e-5 of the estimate,
        // and Lanczos has converged to 1e-10: the two agree to the bisection's resolution
        // (measured 1.5e-5 on all three lattices).
        assert!(rel < 1.5 / 16384.0, "{name}: estimate {est:.4e} s vs bisection {found:.4e} s ({:.2e})", rel);
    }
}

#[test]
fn dt_crit_of_full_square_grid_is_near_the_interior_formula() {
    // Interior of the square grid: Δt_crit ≈ l0/√((E+G)/ρ) ≈ 260 ns at l0 = w/199.
    let scene = small_strip(LatticeKind::Square, 200, 2, 0.5, 3e5);
    let l = build_lattice(&scene, &scene.grid).unwrap();
    let dt = critical_time_step(&scene, &l);
    let formula = l.spacing_m / ((196e9 + 196e9 / 2.6) / 7900.0f64).sqrt();
    assert!((dt - formula).abs() / formula < 0.02, "dt_crit {dt:.4e} vs formula {formula:.4e}");
}

#[test]
fn dt_crit_above_limit_is_caught_unstable_and_below_is_bounded() {
    // A strip (fracture on) stepped at 1.05·Δt_crit must be reported unstable, never produce a
    // NaN silently; at 0.95·Δt_crit an intact lattice stays bounded for 1e5 steps.
    let scene = small_strip(LatticeKind::Square, 16, 2, 0.5, 0.0);
    let l = build_lattice(&scene, &scene.grid).unwrap();
    let dt_crit = critical_time_step(&scene, &l);
    let mut s = free(&l);
    for p in 0..s.particles() {
        if l.top_edge[p] || l.bottom_edge[p] {
            s.prescribe(p);
        }
    }
    kick(&mut s, 5, 1e-7, 0.0);
    let out = run(&mut s.clone(), 1.05 * dt_crit, 100_000, 0.0, true, 0.05);
    assert!(out.unstable.is_some(), "1.05 dt_crit was not caught");
    assert!(out.steps < 5_000, "caught only after {} steps", out.steps);
    let out = run(&mut s, 0.95 * dt_crit, 100_000, 0.0, false, 0.05);
    assert!(out.unstable.is_none(), "{:?}", out.unstable);
    // Bounded: an unstable mode would grow without limit. What remains is the geometric
    // nonlinearity of a scheme stepped near its limit, of the order of the strain (~3e-6):
    // allow 30 times that.
    assert!(out.max_closure < 1e-4, "bounded run drifted: closure {:.2e}", out.max_closure);
    // A scene asking for more than the limit is refused with both numbers.
    let mut bad = scene.clone();
    bad.time_step = TimeStep::Seconds(1.05 * dt_crit);
    match run_strip(&bad) {
        Err(CoreError::TimeStepTooLarge { dt_s, dt_crit_s }) => assert!(dt_s > dt_crit_s),
        other => panic!("expected a refusal, got {other:?}"),
    }
}

#[test]
fn ledger_closes_undamped_with_random_velocities() {
    // Undamped, intact, random velocities (strains ~1e-4), 1e5 steps at 0.5 Δt_crit and the same
    // time at 0.25 Δt_crit. Measured: closures 1.5e-5 and 2.3e-5 (square, honeycomb) at 0.5,
    // 2.8e-6 and 7.4e-6 at 0.25, and nearly the same at half the velocity (1.3e-5, 3.0e-5): the
    // error is the scheme's own, second order in Δt, not the geometric nonlinearity. So the test
    // bounds it at twice the measured value and asks it to fall at least 2.5× when Δt halves;
    // a term missing from the ledger (a kinetic energy at the wrong half step, a rotational
    // inertia left out) is first order or constant and fails the second check.
    for l in [small_square(8, 0), small_honeycomb(3, 0, 1)] {
        let closure = |frac: f64| {
            let mut s = free(&l);
            kick(&mut s, 7, 1e-6, 0.1);
            let dt = frac * stability_limit(&s, 400).dt_crit_s;
            let out = run(&mut s, dt, (50_000.0 / frac) as u64, 0.0, false, 1.0);
            assert!(out.unstable.is_none());
            out.max_closure
        };
        let (coarse, fine) = (closure(0.5), closure(0.25));
        assert!(coarse < 5e-5, "closure {coarse:.3e} at 0.5 dt_crit");
        assert!(coarse / fine > 2.5, "closure {coarse:.3e} at 0.5 dt_crit, {fine:.3e} at 0.25: not second order");
    }
}

#[test]
fn ledger_closes_with_damping() {
    // The damping account removes exactly what the damped scheme loses for a linear system; what
    // is left is geometric nonlinearity, second order in the strains (~1e-4 from a 0.1 m/s kick):
    // ~1e-8 of the initial energy (measured 2.1e-8), bounded here at 1e-7.
    let l = small_square(8, 0);
    let mut s = free(&l);
    kick(&mut s, 8, 1e-6, 0.1);
    let dt = 0.5 * stability_limit(&s, 400).dt_crit_s;
    let out = run(&mut s, dt, 20_000, 3e5, false, 1.0);
    assert!(out.ledger.damped_j > 0.5 * out.ledger.initial_j, "damping barely acted: {:?}", out.ledger);
    assert!(out.max_closure < 1e-7, "closure {:.3e}", out.max_closure);
}

#[test]
fn ledger_closes_with_fracture() {
    // A dropped bond leaves out half its force over the last step; booking ½·Δx·f_b with the
    // broken energy keeps the ledger exact for the linear part, so what remains is geometric
    // nonlinearity at strains ~1e-3 near the tip: well below 1e-5 of the initial energy, also
    // undamped, where many bonds break.
    for (kind, n, crack, rate) in [(LatticeKind::Square, 40, 2, 3e5), (LatticeKind::Honeycomb, 12, 3, 3e5), (LatticeKind::Honeycomb, 12, 3, 0.0)] {
        let r = run_strip(&small_strip(kind, n, crack, 0.5, rate)).unwrap();
        assert!(r.broken_bonds > 5, "{kind:?}: only {} bonds broke", r.broken_bonds);
        assert!(r.max_ledger_closure < 1e-5, "{kind:?} at {rate}: closure {:.3e}", r.max_ledger_closure);
        assert!(r.ledger.broken_j > 0.0 && (rate == 0.0 || r.ledger.damped_j > 0.0));
    }
}

#[test]
fn crack_velocity_converges_first_order_in_dt() {
    // Halving Δt twice: for first-order convergence the changes of v/c2 shrink by 2 each time
    // (second order would give 4, no convergence 1); the break instant resolved to one step
    // perturbs it (measured 1.68), so the observed order is asserted within 1.3 … 3.
    let v = |f: f64| {
        let r = run_strip(&small_strip(LatticeKind::Square, 60, 2, f, 3e5)).unwrap();
        assert_eq!(r.status, Status::Propagated, "at {f}: {:?}", r.status);
        r.v_over_c2.unwrap()
    };
    let (v1, v2, v3) = (v(0.4), v(0.2), v(0.1));
    let (d1, d2) = ((v1 - v2).abs(), (v2 - v3).abs());
    let ratio = d1 / d2;
    assert!((1.3..3.0).contains(&ratio), "v/c2 at 0.4, 0.2, 0.1 dt_crit: {v1:.5} {v2:.5} {v3:.5}; change ratio {ratio:.2}");
}
