//! Static equilibrium by Newton's method on the exact tangent with a sparse direct solve.
//!
//! The slow pre-load of the strip is solved, not integrated in time: the tangent of the beam
//! energy is assembled from [`bond_hessian`], factorized by faer's sparse Cholesky (the symbolic
//! analysis once per pattern, AMD ordering), and LU is the fallback when Cholesky meets a
//! non-positive pivot. A few iterations reach a residual of 1e-10 of the largest bond force.

use crate::bond::{bond_gradient, bond_hessian};
use crate::error::CoreError;
use crate::system::System;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::{SparseColMat, Triplet};
use faer::{Mat, Side};

/// How the static solve ended.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StaticReport {
    /// Newton iterations taken.
    pub iterations: u32,
    /// Final residual relative to the largest bond force.
    pub residual: f64,
    /// The largest bond force magnitude, N.
    pub max_bond_force_n: f64,
}

/// Map from dof (3·p + c) to its index among free dofs, or u32::MAX for a prescribed one.
pub fn free_dof_map(s: &System) -> (Vec<u32>, usize) {
    free_dof_map_except(s, &[])
}

/// [`free_dof_map`] with the dofs in `fixed` (3·p + c) held as well (e.g. a roller support).
pub fn free_dof_map_except(s: &System, fixed: &[usize]) -> (Vec<u32>, usize) {
    let mut held = vec![false; 3 * s.particles()];
    for &d in fixed {
        held[d] = true;
    }
    let mut map = vec![u32::MAX; 3 * s.particles()];
    let mut n = 0;
    for p in 0..s.particles() {
        if !s.is_prescribed(p) {
            for c in 0..3 {
                if !held[3 * p + c] {
                    map[3 * p + c] = n as u32;
                    n += 1;
                }
            }
        }
    }
    (map, n)
}

/// Gradient of the total energy with respect to every dof (3 per particle), and the largest
/// bond force magnitude.
pub fn energy_gradient(s: &System) -> (Vec<f64>, f64) {
    let mut g = vec![0.0; 3 * s.particles()];
    let mut fmax: f64 = 0.0;
    for k in s.intact() {
        let (i, j) = s.ends(k);
        let gk = bond_gradient(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
        fmax = fmax.max(gk[0].hypot(gk[1]));
        for c in 0..3 {
            g[3 * i + c] += gk[c];
            g[3 * j + c] += gk[3 + c];
        }
    }
    (g, fmax)
}

/// Tangent stiffness restricted to the free dofs, as triplets (both triangles).
pub fn tangent_triplets(s: &System, map: &[u32]) -> Vec<Triplet<u32, u32, f64>> {
    let mut t = Vec::with_capacity(36 * s.intact_bonds());
    for k in s.intact() {
        let (i, j) = s.ends(k);
        let h = bond_hessian(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j));
        let dofs = [3 * i, 3 * i + 1, 3 * i + 2, 3 * j, 3 * j + 1, 3 * j + 2];
        for (r, &dr) in dofs.iter().enumerate() {
            let fr = map[dr];
            if fr == u32::MAX {
                continue;
            }
            for (c, &dc) in dofs.iter().enumerate() {
                let fc = map[dc];
                if fc != u32::MAX {
                    t.push(Triplet::new(fr, fc, h[r][c]));
                }
            }
        }
    }
    t
}

/// Scale for comparing a moment residual with a force residual: moments are divided by this
/// length (the mean bond length), so both are in newtons.
fn moment_arm(s: &System) -> f64 {
    s.bl.iter().sum::<f64>() / s.slots().max(1) as f64
}

/// Largest residual component over free dofs, in force units.
fn residual_norm(g: &[f64], map: &[u32], arm: f64) -> f64 {
    let mut r: f64 = 0.0;
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            let v = if d % 3 == 2 { g[d] / arm } else { g[d] };
            r = r.max(v.abs());
        }
    }
    r
}

/// Bring the free dofs of `s` to equilibrium with the prescribed ones held, starting from the
/// current state. Converges when the residual is below `tol` × the largest bond force.
pub fn solve_static(s: &mut System, tol: f64, max_iterations: u32) -> Result<StaticReport, CoreError> {
    solve_static_loaded(s, &[], tol, max_iterations)
}

/// [`solve_static`] under dead external loads `f_ext` (3 per particle: N, N, N·m; empty for
/// none): equilibrium of ∇V = f_ext. The residual is measured against the larger of the
/// largest bond force and the largest load.
pub fn solve_static_loaded(s: &mut System, f_ext: &[f64], tol: f64, max_iterations: u32) -> Result<StaticReport, CoreError> {
    solve_static_held(s, f_ext, &[], tol, max_iterations)
}

/// [`solve_static_loaded`] with the dofs in `held` (3·p + c) fixed at their current values.
pub fn solve_static_held(s: &mut System, f_ext: &[f64], held: &[usize], tol: f64, max_iterations: u32) -> Result<StaticReport, CoreError> {
    let (map, nfree) = free_dof_map_except(s, held);
    let arm = moment_arm(s);
    let load_scale = f_ext.iter().enumerate().map(|(d, v)| if d % 3 == 2 { v.abs() / arm } else { v.abs() }).fold(0.0, f64::max);
    let gradient = |s: &System| {
        let (mut g, f) = energy_gradient(s);
        for (gd, fe) in g.iter_mut().zip(f_ext) {
            *gd -= fe;
        }
        (g, f.max(load_scale))
    };
    let (mut g, mut fmax) = gradient(s);
    let mut res = residual_norm(&g, &map, arm);
    if nfree == 0 {
        return Ok(StaticReport { iterations: 0, residual: 0.0, max_bond_force_n: fmax });
    }
    let mut symbolic: Option<Symbolic> = None;
    for it in 0..max_iterations {
        if fmax > 0.0 && res <= tol * fmax || fmax == 0.0 && res == 0.0 {
            s.sync_half_angles();
            return Ok(StaticReport { iterations: it, residual: if fmax > 0.0 { res / fmax } else { 0.0 }, max_bond_force_n: fmax });
        }
        let trip = tangent_triplets(s, &map);
        let k = SparseColMat::<u32, f64>::try_new_from_triplets(nfree, nfree, &trip)
            .map_err(|e| CoreError::Static(format!("assembling the tangent: {e:?}")))?;
        let mut rhs = Mat::<f64>::zeros(nfree, 1);
        for (d, &f) in map.iter().enumerate() {
            if f != u32::MAX {
                rhs[(f as usize, 0)] = -g[d];
            }
        }
        solve_sparse(&k, &mut rhs, &mut symbolic)?;
        let old: Vec<f64> = (0..s.particles()).flat_map(|p| [s.ux[p], s.uy[p], s.phi[p]]).collect();
        // Backtracking keeps the iteration safe far from equilibrium; near it the full step is taken.
        let mut step = 1.0;
        loop {
            for (d, &f) in map.iter().enumerate() {
                if f != u32::MAX {
                    let v = old[d] + step * rhs[(f as usize, 0)];
                    match d % 3 {
                        0 => s.ux[d / 3] = v,
                        1 => s.uy[d / 3] = v,
                        _ => s.phi[d / 3] = v,
                    }
                }
            }
            let (g2, f2) = gradient(s);
            let r2 = residual_norm(&g2, &map, arm);
            if r2 < res || step < 1e-3 || !r2.is_finite() && step < 1e-3 {
                g = g2;
                fmax = f2;
                res = r2;
                break;
            }
            step *= 0.5;
        }
        if !res.is_finite() {
            return Err(CoreError::Static("the residual became non-finite".into()));
        }
    }
    s.sync_half_angles();
    if fmax > 0.0 && res <= tol * fmax {
        return Ok(StaticReport { iterations: max_iterations, residual: res / fmax, max_bond_force_n: fmax });
    }
    Err(CoreError::Static(format!(
        "residual {:.3e} of the largest bond force after {max_iterations} Newton iterations",
        res / fmax.max(f64::MIN_POSITIVE)
    )))
}

enum Symbolic {
    Llt(SymbolicLlt<u32>),
    Lu(SymbolicLu<u32>),
}

/// Solve K·x = rhs in place: Cholesky first, LU when K is not positive definite.
fn solve_sparse(k: &SparseColMat<u32, f64>, rhs: &mut Mat<f64>, symbolic: &mut Option<Symbolic>) -> Result<(), CoreError> {
    let fail = |what: &str, e: String| CoreError::Static(format!("{what}: {e}"));
    if symbolic.is_none() {
        *symbolic = Some(Symbolic::Llt(
            SymbolicLlt::try_new(k.symbolic(), Side::Lower).map_err(|e| fail("symbolic Cholesky", format!("{e:?}")))?,
        ));
    }
    if let Some(Symbolic::Llt(sym)) = symbolic.as_ref() {
        match Llt::try_new_with_symbolic(sym.clone(), k.as_ref(), Side::Lower) {
            Ok(llt) => {
                llt.solve_in_place(rhs.as_mut());
                return Ok(());
            }
            Err(_) => {
                *symbolic = Some(Symbolic::Lu(SymbolicLu::try_new(k.symbolic()).map_err(|e| fail("symbolic LU", format!("{e:?}")))?));
            }
        }
    }
    if let Some(Symbolic::Lu(sym)) = symbolic.as_ref() {
        let lu = Lu::try_new_with_symbolic(sym.clone(), k.as_ref()).map_err(|e| fail("sparse LU", format!("{e:?}")))?;
        lu.solve_in_place(rhs.as_mut());
    }
    Ok(())
}
