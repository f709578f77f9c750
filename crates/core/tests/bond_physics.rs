//! The beam of eq. (1): forces are the exact gradient of the energy, the tangent is the exact
//! Hessian, rigid motion costs nothing, and forces balance.

// The random rotations are drawn from ±3.14 rad, a round range, not π itself.
#![allow(clippy::approx_constant)]

mod common;
use brittle_core::bond::*;
use common::*;
use rand::RngExt;

const E: f64 = 196e9;
const G: f64 = 196e9 / 2.6;

fn random_bond(r: &mut rand_xoshiro::Xoshiro256PlusPlus) -> (BondFrame, Section, Dof3, Dof3) {
    let beta = uniform(r, -3.2, 3.2);
    let l = uniform(r, 0.5e-3, 4e-3);
    let f = BondFrame { l_m: l, cos_b: beta.cos(), sin_b: beta.sin() };
    let s = Section::rectangular(E, G, uniform(r, 0.05, 1.0) * l, 1e-4);
    // Deformations up to 10 % of the length on top of rotations up to ±π.
    let ui = [uniform(r, -0.1, 0.1) * l, uniform(r, -0.1, 0.1) * l, uniform(r, -3.14, 3.14)];
    let uj = [uniform(r, -0.1, 0.1) * l, uniform(r, -0.1, 0.1) * l, uniform(r, -3.14, 3.14)];
    (f, s, ui, uj)
}

fn dofs(ui: &Dof3, uj: &Dof3) -> [f64; 6] {
    [ui[0], ui[1], ui[2], uj[0], uj[1], uj[2]]
}

fn split(d: &[f64; 6]) -> (Dof3, Dof3) {
    ([d[0], d[1], d[2]], [d[3], d[4], d[5]])
}

#[test]
fn gradient_matches_central_differences() {
    // Central differences have truncation error ~h²·Φ''' and round-off ~ε·Φ/h; with the step
    // scaled to each dof (1e-6 of l, or 1e-6 rad) both stay far below the 1e-6 asserted.
    let mut r = rng(2);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let (f, s, ui, uj) = random_bond(&mut r);
        let g = bond_gradient(&f, &s, &ui, &uj);
        let d0 = dofs(&ui, &uj);
        let scale = g.iter().enumerate().map(|(k, v)| if k % 3 == 2 { v.abs() / f.l_m } else { v.abs() }).fold(0.0, f64::max);
        for k in 0..6 {
            let hstep = if k % 3 == 2 { 1e-6 } else { 1e-6 * f.l_m };
            let (mut p, mut m) = (d0, d0);
            p[k] += hstep;
            m[k] -= hstep;
            let (pi, pj) = split(&p);
            let (mi, mj) = split(&m);
            let fd = (bond_energy(&f, &s, &pi, &pj) - bond_energy(&f, &s, &mi, &mj)) / (2.0 * hstep);
            let unit = if k % 3 == 2 { 1.0 / f.l_m } else { 1.0 };
            let err = (fd - g[k]).abs() * unit / scale;
            worst = worst.max(err);
        }
    }
    assert!(worst <= 1e-6, "worst relative gradient error {worst:.3e}");
}

#[test]
fn hot_loop_forces_and_energy_match_the_reference_bond_model() {
    // The step loop (integrator::forces, fused and hand-optimised: precomputed frames, half-angle
    // products, one pass) against the reference bond model of bond.rs summed per particle, on
    // lattices in a random state with rotations up to ±0.3 rad: equal to round-off (a few ulps of
    // the largest force per particle, which sums at most 4 bonds).
    for lat in [small_square(7, 2), small_honeycomb(4, 2, 2)] {
        let mut s = system(&lat);
        let mut r = rng(11);
        for p in 0..s.particles() {
            s.ux[p] = uniform(&mut r, -1e-4, 1e-4);
            s.uy[p] = uniform(&mut r, -1e-4, 1e-4);
            s.phi[p] = uniform(&mut r, -0.3, 0.3);
        }
        s.sync_half_angles();
        let mut broken = Vec::new();
        let (energy, _) = brittle_core::integrator::forces::<false>(&mut s, 1e-9, &mut broken);
        let n = s.particles();
        let mut want = vec![0.0; 3 * n];
        let mut want_e = 0.0;
        for k in s.intact() {
            let (i, j) = s.ends(k);
            let g = bond_gradient(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
            want_e += bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
            for c in 0..3 {
                want[3 * i + c] -= g[c];
                want[3 * j + c] -= g[3 + c];
            }
        }
        let got: Vec<f64> = (0..n).flat_map(|p| [s.fx[p], s.fy[p], s.fphi[p]]).collect();
        for c in 0..3 {
            let scale = (0..n).map(|p| want[3 * p + c].abs()).fold(0.0, f64::max);
            let worst = (0..n).map(|p| (got[3 * p + c] - want[3 * p + c]).abs()).fold(0.0, f64::max);
            assert!(worst <= 64.0 * f64::EPSILON * scale, "component {c}: worst {worst:.3e} of {scale:.3e}");
        }
        assert!((energy - want_e).abs() <= 64.0 * f64::EPSILON * want_e, "energy {energy} vs {want_e}");
    }
}

#[test]
fn gradient_hessian_matches_differences_of_gradient() {
    let mut r = rng(4);
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let (f, s, ui, uj) = random_bond(&mut r);
        let h = bond_hessian(&f, &s, &ui, &uj);
        let d0 = dofs(&ui, &uj);
        // Rotations enter as φ·l (a length), so entries are compared in the units
        // H[r][c]·s_r·s_c with s = 1 for translations and 1/l for rotations.
        let sc = |k: usize| if k % 3 == 2 { 1.0 / f.l_m } else { 1.0 };
        let scale = (0..36).map(|e| (h[e / 6][e % 6] * sc(e / 6) * sc(e % 6)).abs()).fold(0.0, f64::max);
        for k in 0..6 {
            let hstep = if k % 3 == 2 { 1e-7 } else { 1e-7 * f.l_m };
            let (mut p, mut m) = (d0, d0);
            p[k] += hstep;
            m[k] -= hstep;
            let (pi, pj) = split(&p);
            let (mi, mj) = split(&m);
            let gp = bond_gradient(&f, &s, &pi, &pj);
            let gm = bond_gradient(&f, &s, &mi, &mj);
            for row in 0..6 {
                let fd = (gp[row] - gm[row]) / (2.0 * hstep);
                worst = worst.max((fd - h[row][k]).abs() * sc(row) * sc(k) / scale);
            }
        }
    }
    assert!(worst <= 1e-6, "worst relative Hessian error {worst:.3e}");
}

#[test]
fn rigid_translation_and_rotation_cost_nothing() {
    // Ψ scale of a unit strain is E/2; rigid motion must stay below 1e-12 of it.
    let mut r = rng(5);
    let unit = 0.5 * E;
    for _ in 0..500 {
        let (f, _, _, _) = random_bond(&mut r);
        let (tx, ty) = (uniform(&mut r, -1.0, 1.0), uniform(&mut r, -1.0, 1.0));
        let psi_angle = uniform(&mut r, -20.0, 20.0); // well beyond 2π
        // Particle i at the origin, j at l·e_x; rotate both about a random point and translate.
        let (px, py) = (uniform(&mut r, -0.01, 0.01), uniform(&mut r, -0.01, 0.01));
        let rot = |x: f64, y: f64| {
            let (c, sn) = (psi_angle.cos(), psi_angle.sin());
            (px + c * (x - px) - sn * (y - py), py + sn * (x - px) + c * (y - py))
        };
        let (xj, yj) = (f.l_m * f.cos_b, f.l_m * f.sin_b);
        let (ri_x, ri_y) = rot(0.0, 0.0);
        let (rj_x, rj_y) = rot(xj, yj);
        let ui = [ri_x + tx, ri_y + ty, psi_angle];
        let uj = [rj_x - xj + tx, rj_y - yj + ty, psi_angle];
        let st = bond_strains(&f, &ui, &uj);
        let psi = bond_psi(E, G, 1e-3, &st);
        assert!(psi < 1e-12 * unit, "rigid motion gives Ψ = {psi:.3e} (angle {psi_angle})");
    }
}

#[test]
fn rigid_sum_of_forces_and_moments_vanish() {
    // Momentum balance of one bond in any state: Σ F = 0 and Σ (r × F + M) = 0 about the origin,
    // with r the current positions. Relative to the force scale times the bond length.
    let mut r = rng(6);
    for _ in 0..1000 {
        let (f, s, ui, uj) = random_bond(&mut r);
        let (xi, yi) = (uniform(&mut r, -0.1, 0.1), uniform(&mut r, -0.1, 0.1));
        let (xj, yj) = (xi + f.l_m * f.cos_b, yi + f.l_m * f.sin_b);
        let fo = bond_forces(&f, &s, &ui, &uj);
        let fscale = fo[0].hypot(fo[1]).max(fo[2].abs() / f.l_m).max(1e-300);
        assert!((fo[0] + fo[3]).abs() <= 1e-12 * fscale);
        assert!((fo[1] + fo[4]).abs() <= 1e-12 * fscale);
        let (cx_i, cy_i) = (xi + ui[0], yi + ui[1]);
        let (cx_j, cy_j) = (xj + uj[0], yj + uj[1]);
        let moment = cx_i * fo[1] - cy_i * fo[0] + cx_j * fo[4] - cy_j * fo[3] + fo[2] + fo[5];
        let arm = cx_i.abs().max(cy_i.abs()).max(cx_j.abs()).max(cy_j.abs()).max(f.l_m);
        assert!(moment.abs() <= 1e-10 * fscale * arm, "moment {moment:.3e} vs {:.3e}", fscale * arm);
    }
}

#[test]
fn fast_sin_cos_matches_the_library_to_an_ulp_or_two() {
    let mut r = rng(9);
    for _ in 0..200_000 {
        let x = uniform(&mut r, -0.6, 0.6) * if r.random::<bool>() { 1.0 } else { 1e-3 };
        let (s, c) = brittle_core::integrator::sin_cos_fast(x);
        let (s0, c0) = x.sin_cos();
        assert!((s - s0).abs() <= 4.0 * f64::EPSILON * s0.abs().max(f64::MIN_POSITIVE), "sin({x}) = {s} vs {s0}");
        assert!((c - c0).abs() <= 4.0 * f64::EPSILON, "cos({x}) = {c} vs {c0}");
    }
}

#[test]
fn short_half_angle_polynomial_matches_the_library_to_an_ulp_or_two() {
    // The step's short series below HALF_ANGLE_SHORT_MAX: its truncation (< 1e-20) is far
    // below an ulp, so it must agree with the library as closely as the full polynomial does.
    use brittle_core::kernel::{HALF_ANGLE_SHORT_MAX, HALF_ANGLE_SHORT_TERMS};
    let mut r = rng(10);
    for _ in 0..200_000 {
        let x = uniform(&mut r, -HALF_ANGLE_SHORT_MAX, HALF_ANGLE_SHORT_MAX) * if r.random::<bool>() { 1.0 } else { 1e-3 };
        let (s, c) = brittle_core::integrator::sin_cos_terms::<HALF_ANGLE_SHORT_TERMS>(x);
        let (s0, c0) = x.sin_cos();
        assert!((s - s0).abs() <= 2.0 * f64::EPSILON * s0.abs(), "sin({x}) = {s} vs {s0}");
        assert!((c - c0).abs() <= 2.0 * f64::EPSILON, "cos({x}) = {c} vs {c0}");
    }
}
