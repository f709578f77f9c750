//! The hot loop: bond forces, fracture, and the semi-implicit Euler step of paper eq. (5).
//!
//! The step itself lives in [`crate::kernel`]; these are its one-thread entry points and the
//! scheme's small helpers. `forces::<FRACTURE>` and `integrate::<DAMPING>` are monomorphized, so an effect a scene does
//! not call for costs nothing: no break test without fracture, no damping multiply at zero rate.
//!
//! Energy bookkeeping uses the scheme's own conserved quantity. With velocities living at half
//! steps (u_n = v_{n+½}), H_n = ½·u_{n−1}·M·u_n + V(x_n) is exactly conserved by the undamped
//! scheme for a linear system, and the damping removes exactly ½·λ·u_n·M·(u_n + u_{n−1}) per
//! step. Those are the per-step sums the ledger adds up.

use crate::kernel::{Kernel, Scratch};
use crate::pool::Serial;
use crate::system::System;

/// Bond forces at the current state, on this thread with the fastest kernel (the time loop
/// calls [`crate::kernel::forces`] with its pool). Bonds whose energy reaches their break energy
/// (Ψ ≥ Ψ0) exert no force in this step and are listed in `broken` (bond slots). `dt_s` is the
/// step, used to book a broken bond's energy consistently with the scheme: a bond dropped at
/// x_n leaves out half its force over the last step, ½·Δx·f_b, booked with the bond. Returns
/// (strain energy of the bonds that stay, energy of those that broke), J.
pub fn forces<const FRACTURE: bool>(s: &mut System, dt_s: f64, broken: &mut Vec<u32>) -> (f64, f64) {
    crate::kernel::forces::<FRACTURE>(s, dt_s, broken, &Serial, Kernel::Dispatched, &mut Scratch::default())
}

/// One semi-implicit Euler step of every particle with per-step damping factor `lambda`:
/// v ← (1 − λ)·v + a·Δt, u ← u + v·Δt. Returns (kinetic energy ½·u_{n−1}·M·u_n, energy removed
/// by damping in this step), J. On this thread; the time loop calls [`crate::kernel::integrate`].
pub fn integrate<const DAMPING: bool>(s: &mut System, dt_s: f64, lambda: f64) -> (f64, f64) {
    crate::kernel::integrate::<DAMPING>(s, dt_s, lambda, &Serial, Kernel::Dispatched, &mut Scratch::default())
}

/// Per-step damping factor λ' = 1 − exp(−r·Δt) for a damping rate r (1/s) and step Δt (s),
/// so the physics does not change with Δt.
pub fn lambda_for(rate_per_s: f64, dt_s: f64) -> f64 {
    -(-rate_per_s * dt_s).exp_m1()
}

/// The rate r = −ln(1 − λ)/Δt meant by the paper's per-step (λ, Δt) pair, 1/s.
pub fn rate_from_paper(lambda: f64, dt_s: f64) -> f64 {
    -(-lambda).ln_1p() / dt_s
}

/// sin and cos of `x`: Taylor polynomials for |x| ≤ 0.5 (truncation below 1e-19, so the result
/// matches the library to an ulp or two) and the library beyond. Particle rotations are small
/// almost always, and this is the only transcendental call left in the step loop.
#[inline(always)]
pub fn sin_cos_fast(x: f64) -> (f64, f64) {
    if x.abs() > 0.5 {
        return x.sin_cos();
    }
    sin_cos_poly(x)
}

/// The Taylor polynomials of [`sin_cos_fast`], exact to an ulp or two for |x| ≤ 0.5.
#[inline(always)]
pub fn sin_cos_poly(x: f64) -> (f64, f64) {
    sin_cos_terms::<8>(x)
}

/// sin x and cos x from the Taylor series: the first `K` terms of sin (K ≤ 8) and `K + 1` of
/// cos, by Horner's rule in x² with fused multiply-adds (one rounding a term).
#[inline(always)]
pub fn sin_cos_terms<const K: usize>(x: f64) -> (f64, f64) {
    const S: [f64; 8] = [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0, -1.0 / 39_916_800.0, 1.0 / 6_227_020_800.0, -1.0 / 1_307_674_368_000.0];
    const C: [f64; 9] = [1.0, -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0, 1.0 / 479_001_600.0, -1.0 / 87_178_291_200.0, 1.0 / 20_922_789_888_000.0];
    let x2 = x * x;
    let ks = K.min(8);
    let mut s = S[ks - 1];
    for k in (0..ks - 1).rev() {
        s = s.mul_add(x2, S[k]);
    }
    let kc = (K + 1).min(9);
    let mut c = C[kc - 1];
    for k in (0..kc - 1).rev() {
        c = c.mul_add(x2, C[k]);
    }
    (x * s, c)
}
