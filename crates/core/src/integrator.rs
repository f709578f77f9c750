//! The hot loop: bond forces, fracture, and the semi-implicit Euler step of paper eq. (5).
//!
//! `forces::<FRACTURE>` and `integrate::<DAMPING>` are monomorphized, so an effect a scene does
//! not call for costs nothing: no break test without fracture, no damping multiply at zero rate.
//!
//! Energy bookkeeping uses the scheme's own conserved quantity. With velocities living at half
//! steps (u_n = v_{n+½}), H_n = ½·u_{n−1}·M·u_n + V(x_n) is exactly conserved by the undamped
//! scheme for a linear system, and the damping removes exactly ½·λ·u_n·M·(u_n + u_{n−1}) per
//! step. Those are the per-step sums the ledger adds up.

use crate::system::System;

/// Bond forces at the current state. Bonds whose energy reaches their break energy
/// (Ψ ≥ Ψ0) exert no force in this step and are listed in `broken` (indices into the intact
/// bond arrays, ascending). `dt_s` is the step, used to book a broken bond's energy
/// consistently with the scheme. Returns (strain energy of the bonds that stay, energy of those
/// that broke), J.
#[inline(never)]
pub fn forces<const FRACTURE: bool>(s: &mut System, dt_s: f64, broken: &mut Vec<u32>) -> (f64, f64) {
    broken.clear();
    s.fx.fill(0.0);
    s.fy.fill(0.0);
    s.fphi.fill(0.0);
    let nb = s.bi.len();
    let (bi, bj) = (&s.bi[..nb], &s.bj[..nb]);
    let (bl, bc, bs) = (&s.bl[..nb], &s.bc[..nb], &s.bs[..nb]);
    // The step is memory-bound on large grids: a division is cheaper than another array.
    let g_over_e = s.g_over_e;
    let (bea, bei, bcrit) = (&s.bea[..nb], &s.bei[..nb], &s.bphi_crit[..nb]);
    let np = s.ux.len();
    let (ux, uy, phi, sh, ch) = (&s.ux[..np], &s.uy[..np], &s.phi[..np], &s.sh[..np], &s.ch[..np]);
    let (vx, vy, vphi) = (&s.vx[..np], &s.vy[..np], &s.vphi[..np]);
    let (fx, fy, fphi) = (&mut s.fx[..np], &mut s.fy[..np], &mut s.fphi[..np]);
    let mut energy = 0.0;
    let mut broken_energy = 0.0;
    for k in 0..nb {
        let i = bi[k] as usize;
        let j = bj[k] as usize;
        // One check per bond instead of one per array access below.
        assert!(i < np && j < np);
        let dux = ux[j] - ux[i];
        let duy = uy[j] - uy[i];
        let (c, sn, il) = (bc[k], bs[k], 1.0 / bl[k]);
        let chi = (dux * c + duy * sn) * il;
        let eta = (duy * c - dux * sn) * il;
        // θ = (φ_i + φ_j)/2 from the half angles kept per particle.
        let t1 = sh[i] * ch[j] + ch[i] * sh[j];
        let t2 = ch[i] * ch[j] - sh[i] * sh[j];
        let a = 1.0 + chi;
        let eps = a * t2 + eta * t1 - 1.0;
        let zeta = eta * t2 - a * t1;
        let kappa = (phi[j] - phi[i]) * il;
        let n = bea[k] * eps;
        let q = g_over_e * bea[k] * zeta;
        let m = bei[k] * kappa;
        let e = 0.5 * bl[k] * (n * eps + q * zeta + m * kappa);
        let gx = n * t2 - q * t1;
        let gy = n * t1 + q * t2;
        let gxg = gx * c - gy * sn;
        let gyg = gx * sn + gy * c;
        let mt = 0.5 * bl[k] * (n * zeta - q * (1.0 + eps));
        if FRACTURE && e >= bcrit[k] {
            broken.push(k as u32);
            // The scheme conserves the trapezoid of the forces at x_{n−1} and x_n; a bond
            // dropped at x_n leaves out half its force over the last step, ½·Δx·f_b. Booking
            // it with the bond keeps the ledger closed through any number of breaks.
            let half_work = 0.5
                * dt_s
                * (vx[i] * gxg + vy[i] * gyg + vphi[i] * (m - mt) - vx[j] * gxg - vy[j] * gyg - vphi[j] * (m + mt));
            broken_energy += e + half_work;
            continue;
        }
        energy += e;
        fx[i] += gxg;
        fy[i] += gyg;
        fx[j] -= gxg;
        fy[j] -= gyg;
        fphi[i] += m - mt;
        fphi[j] -= m + mt;
    }
    (energy, broken_energy)
}

/// One semi-implicit Euler step of every particle with per-step damping factor `lambda`:
/// v ← (1 − λ)·v + a·Δt, u ← u + v·Δt. Returns (kinetic energy ½·u_{n−1}·M·u_n, energy removed
/// by damping in this step), J.
#[inline(never)]
pub fn integrate<const DAMPING: bool>(s: &mut System, dt_s: f64, lambda: f64) -> (f64, f64) {
    let n = s.ux.len();
    let keep = 1.0 - lambda;
    let mut ke = 0.0;
    let mut loss = 0.0;
    let (ux, uy, phi) = (&mut s.ux[..n], &mut s.uy[..n], &mut s.phi[..n]);
    let (vx, vy, vphi) = (&mut s.vx[..n], &mut s.vy[..n], &mut s.vphi[..n]);
    let (fx, fy, fphi) = (&s.fx[..n], &s.fy[..n], &s.fphi[..n]);
    let (mass, inertia, inv_m, inv_j) = (&s.mass[..n], &s.inertia[..n], &s.inv_m[..n], &s.inv_j[..n]);
    let (sh, ch) = (&mut s.sh[..n], &mut s.ch[..n]);
    for p in 0..n {
        let (ox, oy, ow) = (vx[p], vy[p], vphi[p]);
        let (nx, ny, nw) = if DAMPING {
            (keep * ox + fx[p] * inv_m[p] * dt_s, keep * oy + fy[p] * inv_m[p] * dt_s, keep * ow + fphi[p] * inv_j[p] * dt_s)
        } else {
            (ox + fx[p] * inv_m[p] * dt_s, oy + fy[p] * inv_m[p] * dt_s, ow + fphi[p] * inv_j[p] * dt_s)
        };
        ke += 0.5 * (mass[p] * (ox * nx + oy * ny) + inertia[p] * ow * nw);
        if DAMPING {
            loss += 0.5 * lambda * (mass[p] * (nx * (nx + ox) + ny * (ny + oy)) + inertia[p] * nw * (nw + ow));
        }
        vx[p] = nx;
        vy[p] = ny;
        vphi[p] = nw;
        ux[p] += nx * dt_s;
        uy[p] += ny * dt_s;
        phi[p] += nw * dt_s;
        let (s_, c_) = sin_cos_fast(0.5 * phi[p]);
        sh[p] = s_;
        ch[p] = c_;
    }
    (ke, loss)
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
    let x2 = x * x;
    // sin: x·Σ (−1)^k x^{2k}/(2k+1)!, k ≤ 7;  cos: Σ (−1)^k x^{2k}/(2k)!, k ≤ 8.
    let s = x * (1.0
        + x2 * (-1.0 / 6.0
            + x2 * (1.0 / 120.0
                + x2 * (-1.0 / 5040.0
                    + x2 * (1.0 / 362_880.0
                        + x2 * (-1.0 / 39_916_800.0 + x2 * (1.0 / 6_227_020_800.0 + x2 * (-1.0 / 1_307_674_368_000.0))))))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0
                    + x2 * (1.0 / 40_320.0
                        + x2 * (-1.0 / 3_628_800.0
                            + x2 * (1.0 / 479_001_600.0 + x2 * (-1.0 / 87_178_291_200.0 + x2 * (1.0 / 20_922_789_888_000.0))))))));
    (s, c)
}
