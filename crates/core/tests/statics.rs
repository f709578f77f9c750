//! The static solve's orderings: the nested dissection the largest grids use is a permutation,
//! gives the same solution as faer's AMD order to round-off, and from about 300 spacings on a
//! smaller Cholesky factor than AMD on the square strip; and their single-precision factor,
//! refined by the chord iteration, reaches the double-precision solution.

mod common;
use brittle_core::statics::free_dof_map;
use brittle_core::tangent::Tangent;
use common::*;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::{Conj, Mat, Par, Side};

fn strip_tangent(nx: usize) -> Tangent {
    let l = small_square(nx, 3);
    let mut s = system(&l);
    for p in 0..s.particles() {
        s.uy[p] = 1e-4 * l.y[p];
        if l.top_edge[p] || l.bottom_edge[p] {
            s.prescribe(p);
        }
    }
    s.sync_half_angles();
    let (map, n) = free_dof_map(&s);
    let mut k = Tangent::pattern(&s, &map, n);
    k.assemble(&s, &map);
    k
}

fn solve(sym: &SymbolicCholesky<u32>, k: &Tangent, b: &Mat<f64>) -> Mat<f64> {
    let mut values = vec![0.0; sym.len_val()];
    let mut mem = MemBuffer::new(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
    sym.factorize_numeric_llt(&mut values, k.as_faer(), Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut mem), Default::default()).unwrap();
    let mut x = b.clone();
    let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
    LltRef::new(sym, &values).solve_in_place_with_conj(Conj::No, x.as_mut(), Par::Seq, MemStack::new(&mut mem));
    x
}

#[test]
fn nested_dissection_is_a_permutation_with_the_same_solution_and_less_fill() {
    for nx in [100, 300] {
        let k = strip_tangent(nx);
        let n = k.dim();
        let order = k.nested_dissection();
        let mut inverse = vec![u32::MAX; n];
        for (new, &old) in order.iter().enumerate() {
            assert_eq!(inverse[old as usize], u32::MAX, "dof {old} ordered twice");
            inverse[old as usize] = new as u32;
        }
        assert_eq!(order.len(), n);
        let nd = factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Custom(PermRef::new_checked(&order, &inverse, n)), Default::default()).unwrap();
        let amd = factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Amd, Default::default()).unwrap();
        let mut r = rng(nx as u64);
        let b = Mat::from_fn(n, 1, |_, _| uniform(&mut r, -1.0, 1.0));
        let (x_nd, x_amd) = (solve(&nd, &k, &b), solve(&amd, &k, &b));
        let diff = (0..n).map(|i| (x_nd[(i, 0)] - x_amd[(i, 0)]).abs()).fold(0.0, f64::max);
        let scale = (0..n).map(|i| x_amd[(i, 0)].abs()).fold(0.0, f64::max);
        println!("nx {nx}: {n} dofs, factor entries nested dissection {} against AMD {} ({:.2}), solutions within {:.1e}", nd.len_val(), amd.len_val(), nd.len_val() as f64 / amd.len_val() as f64, diff / scale);
        // The lattice's tangent has a condition number near 1e8 here: two orders agree to
        // about that times the unit round-off.
        assert!(diff <= 1e-7 * scale, "nx {nx}: solutions differ by {:.1e} of their size", diff / scale);
        // Measured: 1.20 of AMD's entries at 100 spacings, 1.05 at 200, 0.96 at 300; the
        // dissection is used from 400 000 free dofs (about 370 spacings) on.
        if nx == 300 {
            assert!(nd.len_val() < amd.len_val(), "nx {nx}: nested dissection {} against AMD {}", nd.len_val(), amd.len_val());
        }
    }
}

/// A pre-cracked strip of `nx` spacings pulled at its clamped rows by ±`strain`·h.
fn pulled_strip(nx: usize, strain: f64) -> brittle_core::system::System {
    let l = small_square(nx, nx / 25);
    let mut s = system(&l);
    let h = 0.5 * l.height_m;
    for p in 0..s.particles() {
        if l.top_edge[p] || l.bottom_edge[p] {
            s.uy[p] = strain * (l.y[p] - l.crack_y_m).signum() * h;
            s.prescribe(p);
        }
    }
    s.sync_half_angles();
    s
}

#[test]
fn a_single_precision_factor_refined_in_double_reaches_the_double_solution() {
    use brittle_core::statics::{solve_static_factoring, Factoring};
    for nx in [100, 200] {
        let (mut a, mut b) = (pulled_strip(nx, 1e-3), pulled_strip(nx, 1e-3));
        let double = solve_static_factoring(&mut a, &[], &[], 1e-10, 50, Factoring::DEFAULT).unwrap();
        let single = solve_static_factoring(&mut b, &[], &[], 1e-10, 50, Factoring { from_dofs: 0 }).unwrap();
        let du = (0..a.particles()).map(|p| (a.uy[p] - b.uy[p]).abs().max((a.ux[p] - b.ux[p]).abs())).fold(0.0, f64::max);
        let u = (0..a.particles()).map(|p| a.uy[p].abs()).fold(0.0, f64::max);
        let dphi = (0..a.particles()).map(|p| (a.phi[p] - b.phi[p]).abs()).fold(0.0, f64::max);
        let phi = (0..a.particles()).map(|p| a.phi[p].abs()).fold(0.0, f64::max);
        println!("nx {nx}: double {double:?}\n       single {single:?}\n       displacements within {:.1e}, rotations within {:.1e} of their largest", du / u, dphi / phi);
        assert_eq!(single.single_factorisations, single.factorisations, "nx {nx}: a double-precision factor was needed");
        assert!(single.residual <= 1e-10);
        // The chord iteration contracts by about the strain (1e-3) a step with either factor;
        // a single-precision one (ε ≈ 6e-8 against a condition number near 1e8) contracts no
        // worse here: the same iterations (measured 5 and 6 both ways).
        assert!(single.iterations <= double.iterations + 1, "nx {nx}: {} iterations against {}", single.iterations, double.iterations);
        // Both stop at a residual of 1e-10 of the largest bond force; measured, their fields
        // differ by 0.9–2.0e-13 (displacements) and 0.7–2.3e-12 (rotations) of the largest:
        // bounds of five times that.
        assert!(du <= 1e-12 * u, "nx {nx}: displacements differ by {:.1e}", du / u);
        assert!(dphi <= 1e-11 * phi, "nx {nx}: rotations differ by {:.1e}", dphi / phi);
    }
}

#[test]
fn a_single_precision_factor_that_stops_contracting_gives_way_to_a_double_one() {
    use brittle_core::statics::{solve_static_factoring, Factoring};
    // Pulled by 1 % the strip is nonlinear enough that the first factor's chord step contracts
    // by less than REFACTOR_CONTRACTION: the second factorisation must be in double precision.
    let l = small_square(60, 3);
    let pulled = || {
        let mut s = system(&l);
        let h = 0.5 * l.height_m;
        for p in 0..s.particles() {
            if l.top_edge[p] || l.bottom_edge[p] {
                s.uy[p] = 1e-2 * (l.y[p] - l.crack_y_m).signum() * h;
                s.prescribe(p);
            }
        }
        s.sync_half_angles();
        s
    };
    let (mut a, mut b) = (pulled(), pulled());
    let double = solve_static_factoring(&mut a, &[], &[], 1e-10, 50, Factoring::DEFAULT).unwrap();
    let single = solve_static_factoring(&mut b, &[], &[], 1e-10, 50, Factoring { from_dofs: 0 }).unwrap();
    println!("double {double:?}\nsingle {single:?}");
    assert_eq!((double.factorisations, single.factorisations), (2, 2), "the solve refactorised a different number of times");
    assert_eq!(single.single_factorisations, 1, "the second factor was not made in double precision");
    // Both stop far below the test (residuals near 3e-14 of the largest bond force); measured,
    // their displacements differ by 1.9e-15 of the largest: a bound of five times that.
    let du = (0..a.particles()).map(|p| (a.uy[p] - b.uy[p]).abs().max((a.ux[p] - b.ux[p]).abs())).fold(0.0, f64::max);
    let u = (0..a.particles()).map(|p| a.uy[p].abs()).fold(0.0, f64::max);
    assert!(du <= 1e-14 * u, "displacements differ by {:.1e}", du / u);
}
