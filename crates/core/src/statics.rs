//! Static equilibrium by Newton's method on the exact tangent with a sparse direct solve.
//!
//! The slow pre-load of the strip is solved, not integrated in time: the tangent of the beam
//! energy is assembled in place ([`Tangent`]), factorised by faer's sparse Cholesky (the symbolic
//! analysis once per solve, AMD ordering), and LU is the fallback when Cholesky meets a
//! non-positive pivot.
//!
//! The iteration is Newton's with the factorisation kept while it serves: a step with the last
//! factor is a chord step, and the tangent is factorised again only when a step contracted the
//! residual by less than [`REFACTOR_CONTRACTION`]. A pre-load is nearly linear (strains of 1e-3
//! on the strip), so the chord contracts by about the strain per step and one factorisation
//! serves the whole solve; a strongly nonlinear one falls back to full Newton steps. Either way
//! the solve ends at the same residual test, 1e-10 of the largest bond force.
//!
//! The largest grids ([`NESTED_DISSECTION_MIN_DOFS`] free dofs on, no shipped study) factorise
//! in single precision: the factor is most of such a run's memory (1.9·10⁸ entries at 800
//! spacings, 1.55 GB in double precision), and the chord iteration is iterative refinement as it
//! stands, its residuals in double precision, so a single-precision factor reaches the same test.
//! On the 400-spacing strip it took the same 6 iterations, Ψ0 agreeing to 5·10⁻¹⁵; a factor that
//! stops contracting is made again in double precision.

use crate::bond::bond_gradient;
use crate::error::CoreError;
use crate::system::System;
use crate::tangent::Tangent;
use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, Lu, SymbolicLlt, SymbolicLu};
use faer::sparse::SparseColMat;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::perm::PermRef;
use faer::sparse::linalg::cholesky::{factorize_symbolic_cholesky, LltRef, SymbolicCholesky, SymmetricOrdering};
use faer::{Conj, Mat, Par, Side};

/// How the static solve ended.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StaticReport {
    /// Newton iterations taken.
    pub iterations: u32,
    /// Tangents factorised (at most one per iteration; one for a nearly linear pre-load).
    pub factorisations: u32,
    /// Of them, factorised in single precision (the largest grids: [`Factoring`]).
    pub single_factorisations: u32,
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

/// A chord step (with the last factorisation) that shrank the residual by less than this
/// factor has the tangent factorised again for the next step. A nearly linear pre-load
/// contracts by about its strain (1e-3) per step and never refactorises; Newton's own steps
/// contract quadratically, so this only switches chord steps back to Newton steps when the
/// state has moved far from where the factor was made.
pub const REFACTOR_CONTRACTION: f64 = 0.1;
/// A residual below this fraction of the largest bond force that no longer falls is accepted
/// as the round-off floor ([`STALL_CONTRACTION`], [`STALL_ITERATIONS`]): a thousandth of a
/// part in ten million of the force, far below any threshold's resolution.
pub const ROUNDOFF_TOL: f64 = 1e-8;
/// A Newton step that leaves more than this fraction of the residual has stalled.
pub const STALL_CONTRACTION: f64 = 0.5;
/// Stalled steps in a row that end the iteration at the round-off floor.
pub const STALL_ITERATIONS: u32 = 2;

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
    solve_static_factoring(s, f_ext, held, tol, max_iterations, Factoring::DEFAULT)
}

/// How the largest tangents are factorised: from `from_dofs` free dofs on, ordered by nested
/// dissection and factorised in single precision first.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Factoring {
    /// Free dofs from which the large-grid factorisation is used.
    pub from_dofs: usize,
}

impl Factoring {
    /// [`NESTED_DISSECTION_MIN_DOFS`]: every shipped study's grid lies below it.
    pub const DEFAULT: Factoring = Factoring { from_dofs: NESTED_DISSECTION_MIN_DOFS };
}

/// [`solve_static_held`] with the large-grid factorisation from `large.from_dofs` on (a test
/// runs it on a small grid).
pub fn solve_static_factoring(s: &mut System, f_ext: &[f64], held: &[usize], tol: f64, max_iterations: u32, large: Factoring) -> Result<StaticReport, CoreError> {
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
        return Ok(StaticReport { iterations: 0, factorisations: 0, single_factorisations: 0, residual: 0.0, max_bond_force_n: fmax });
    }
    let mut tangent = Tangent::pattern(s, &map, nfree);
    let mut factor: Option<Factor> = None;
    let mut symbolic: Option<Symbolic> = None;
    let mut factorisations = 0;
    let mut contraction = 1.0;
    let (mut single, mut singles) = (true, 0);
    let mut stalled = 0;
    for it in 0..max_iterations {
        if fmax > 0.0 && res <= tol * fmax || fmax == 0.0 && res == 0.0 {
            s.sync_half_angles();
            let residual = if fmax > 0.0 { res / fmax } else { 0.0 };
            return Ok(StaticReport { iterations: it, factorisations, single_factorisations: singles, residual, max_bond_force_n: fmax });
        }
        if factor.is_none() || contraction > REFACTOR_CONTRACTION {
            // A single-precision factor that stopped contracting is made again in double.
            single &= !factor.as_ref().is_some_and(Factor::is_single);
            tangent.assemble(s, &map);
            factor = Some(factorise(&tangent, &mut symbolic, single, large)?);
            factorisations += 1;
            singles += u32::from(factor.as_ref().is_some_and(Factor::is_single));
        }
        let mut rhs = Mat::<f64>::zeros(nfree, 1);
        for (d, &f) in map.iter().enumerate() {
            if f != u32::MAX {
                rhs[(f as usize, 0)] = -g[d];
            }
        }
        factor.as_ref().expect("factorised above").solve(&mut rhs);
        let old: Vec<f64> = (0..s.particles()).flat_map(|p| [s.ux[p], s.uy[p], s.phi[p]]).collect();
        let before = res;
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
            if r2 < res || step < 1e-3 {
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
        contraction = res / before;
        // The round-off floor: a double-precision Newton step that no longer halves a residual
        // already below ROUNDOFF_TOL twice running is at the sums' round-off (a bending
        // honeycomb's walls stall near 1e-10 of the largest force, their axial and bending
        // stiffnesses 12·(L/t)² apart); the state is as static as double precision makes it.
        stalled = if contraction > STALL_CONTRACTION && !factor.as_ref().is_some_and(Factor::is_single) && fmax > 0.0 && res <= ROUNDOFF_TOL * fmax { stalled + 1 } else { 0 };
        if stalled >= STALL_ITERATIONS {
            s.sync_half_angles();
            return Ok(StaticReport { iterations: it + 1, factorisations, single_factorisations: singles, residual: res / fmax, max_bond_force_n: fmax });
        }
    }
    s.sync_half_angles();
    if fmax > 0.0 && res <= tol * fmax {
        return Ok(StaticReport { iterations: max_iterations, factorisations, single_factorisations: singles, residual: res / fmax, max_bond_force_n: fmax });
    }
    Err(CoreError::Static(format!(
        "residual {:.3e} of the largest bond force after {max_iterations} Newton iterations",
        res / fmax.max(f64::MIN_POSITIVE)
    )))
}

/// A tangent (or a tangent with a diagonal added) factorised once by Cholesky, for repeated
/// solves: the certified arrest's forecast of a lattice's relaxation ([`crate::certify`]).
pub struct Factored {
    n: usize,
    factor: Factor,
}

/// The symbolic analysis (ordering and pattern of the factor) shared by every matrix of one
/// pattern that [`Factored::cholesky`] factorises.
#[derive(Default)]
pub struct SymbolicCache(Option<Symbolic>);

impl Factored {
    /// Factorise `k` (its symbolic analysis kept in `cache` for the next matrix of its
    /// pattern); refused when it is not positive definite (no LU fallback here: the
    /// forecast's matrices are positive definite by construction, and anything else is a
    /// state no energy bound covers).
    pub fn cholesky(k: &Tangent, cache: &mut SymbolicCache) -> Result<Factored, CoreError> {
        let factor = factorise(k, &mut cache.0, false, Factoring::DEFAULT)?;
        if matches!(factor, Factor::Lu(_)) {
            return Err(CoreError::Static("the matrix is not positive definite".into()));
        }
        Ok(Factored { n: k.dim(), factor })
    }

    /// x ← K⁻¹·x over the free dofs.
    pub fn solve(&self, x: &mut [f64]) {
        let mut rhs = Mat::<f64>::from_fn(self.n, 1, |i, _| x[i]);
        self.factor.solve(&mut rhs);
        for (i, v) in x.iter_mut().enumerate() {
            *v = rhs[(i, 0)];
        }
    }
}

enum Symbolic {
    Llt(SymbolicLlt<u32>),
    Dissected(std::sync::Arc<SymbolicCholesky<u32>>),
    Lu(SymbolicLu<u32>),
}

/// Free dofs from which the tangent is ordered by nested dissection ([`Tangent::nested_dissection`])
/// instead of faer's approximate minimum degree: the 400-spacing square strip (362 000 free
/// dofs) and everything smaller keep AMD, and so every shipped study keeps its bits; the
/// 800-spacing strip's factor under AMD was most of its 2.45 GB.
pub const NESTED_DISSECTION_MIN_DOFS: usize = 400_000;

/// A factorised tangent: Cholesky (by faer's AMD order, or by nested dissection for the
/// largest grids), or LU when the tangent is not positive definite.
enum Factor {
    Llt(Llt<u32, f64>),
    Dissected(std::sync::Arc<SymbolicCholesky<u32>>, Vec<f64>),
    /// The nested-dissection factor in single precision: half the memory; the chord
    /// iteration's residuals stay in double precision and refine its steps.
    Single(std::sync::Arc<SymbolicCholesky<u32>>, Vec<f32>),
    Lu(Lu<u32, f64>),
}

impl Factor {
    /// rhs ← K⁻¹·rhs.
    fn solve(&self, rhs: &mut Mat<f64>) {
        match self {
            Factor::Llt(f) => f.solve_in_place(rhs.as_mut()),
            Factor::Dissected(sym, values) => {
                let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
                LltRef::new(sym, values).solve_in_place_with_conj(Conj::No, rhs.as_mut(), Par::Seq, MemStack::new(&mut mem));
            }
            Factor::Single(sym, values) => {
                let mut r = Mat::<f32>::from_fn(rhs.nrows(), 1, |i, _| rhs[(i, 0)] as f32);
                let mut mem = MemBuffer::new(sym.solve_in_place_scratch::<f32>(1, Par::Seq));
                LltRef::new(sym, values).solve_in_place_with_conj(Conj::No, r.as_mut(), Par::Seq, MemStack::new(&mut mem));
                for i in 0..rhs.nrows() {
                    rhs[(i, 0)] = f64::from(r[(i, 0)]);
                }
            }
            Factor::Lu(f) => f.solve_in_place(rhs.as_mut()),
        }
    }

    fn is_single(&self) -> bool {
        matches!(self, Factor::Single(..))
    }
}

/// Factorise `k`: Cholesky first (its symbolic analysis kept in `symbolic`), LU from then on
/// once Cholesky met a non-positive pivot.
fn factorise(k: &Tangent, symbolic: &mut Option<Symbolic>, single: bool, large: Factoring) -> Result<Factor, CoreError> {
    let fail = |what: &str, e: String| CoreError::Static(format!("{what}: {e}"));
    if symbolic.is_none() {
        *symbolic = Some(if k.dim() >= large.from_dofs {
            let order = k.nested_dissection();
            let mut inverse = vec![0u32; order.len()];
            for (new, &old) in order.iter().enumerate() {
                inverse[old as usize] = new as u32;
            }
            let perm = PermRef::new_checked(&order, &inverse, order.len());
            let sym = factorize_symbolic_cholesky(k.symbolic(), Side::Lower, SymmetricOrdering::Custom(perm), Default::default()).map_err(|e| fail("symbolic Cholesky", format!("{e:?}")))?;
            Symbolic::Dissected(std::sync::Arc::new(sym))
        } else {
            Symbolic::Llt(SymbolicLlt::try_new(k.symbolic(), Side::Lower).map_err(|e| fail("symbolic Cholesky", format!("{e:?}")))?)
        });
    }
    // Single precision only where every entry has an f32 value of its own (no overflow, no
    // flush to zero): SI stiffnesses of a lattice lie far inside its range.
    let single = single && matches!(symbolic, Some(Symbolic::Dissected(_)));
    let lower: Vec<f32> = if single { k.values.iter().map(|&v| v as f32).collect() } else { Vec::new() };
    let representable = lower.iter().zip(&k.values).all(|(&v, &w)| v.is_finite() && (v != 0.0 || w == 0.0));
    if let (Some(Symbolic::Dissected(sym)), true) = (symbolic.as_ref(), single && representable) {
        let mut values = vec![0.0f32; sym.len_val()];
        let a = faer::sparse::SparseColMatRef::new(k.symbolic(), &lower);
        let mut mem = MemBuffer::try_new(sym.factorize_numeric_llt_scratch::<f32>(Par::Seq, Default::default())).map_err(|e| fail("Cholesky workspace", format!("{e:?}")))?;
        if sym.factorize_numeric_llt(&mut values, a, Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut mem), Default::default()).is_ok() {
            return Ok(Factor::Single(sym.clone(), values));
        }
    }
    if let Some(Symbolic::Dissected(sym)) = symbolic.as_ref() {
        let mut values = vec![0.0; sym.len_val()];
        let mut mem = MemBuffer::try_new(sym.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())).map_err(|e| fail("Cholesky workspace", format!("{e:?}")))?;
        match sym.factorize_numeric_llt(&mut values, k.as_faer(), Side::Lower, Default::default(), Par::Seq, MemStack::new(&mut mem), Default::default()) {
            Ok(_) => return Ok(Factor::Dissected(sym.clone(), values)),
            Err(_) => *symbolic = None,
        }
    }
    if let Some(Symbolic::Llt(sym)) = symbolic.as_ref() {
        match Llt::try_new_with_symbolic(sym.clone(), k.as_faer(), Side::Lower) {
            Ok(llt) => return Ok(Factor::Llt(llt)),
            Err(_) => *symbolic = None,
        }
    }
    // LU needs both triangles.
    let full = SparseColMat::<u32, f64>::try_new_from_triplets(k.dim(), k.dim(), &k.full_triplets()).map_err(|e| fail("assembling the tangent", format!("{e:?}")))?;
    if !matches!(symbolic, Some(Symbolic::Lu(_))) {
        *symbolic = Some(Symbolic::Lu(SymbolicLu::try_new(full.symbolic()).map_err(|e| fail("symbolic LU", format!("{e:?}")))?));
    }
    let Some(Symbolic::Lu(sym)) = symbolic.as_ref() else { unreachable!("set above") };
    let lu = Lu::try_new_with_symbolic(sym.clone(), full.as_ref()).map_err(|e| fail("sparse LU", format!("{e:?}")))?;
    Ok(Factor::Lu(lu))
}
