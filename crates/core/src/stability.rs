//! The stable time step Δt_crit = 2/ω_max of the semi-implicit Euler scheme, where ω_max² is
//! the largest eigenvalue of M⁻¹K over the free degrees of freedom, rotations included.
//!
//! ω_max² comes from a Lanczos iteration on the symmetric M^(−½)·K·M^(−½) with K the exact tangent
//! at the current state. Ritz values never exceed the true largest eigenvalue and the largest one
//! converges fast, so a modest number of steps gives the limit to well under a per cent.
//!
//! **Removing beams never raises ω_max.** The mass matrix M is diagonal and does not depend on
//! which beams are intact (a cut beam's material stays lumped on its ends, see
//! [`crate::lattice::MassRule`]). At the reference state every beam's stiffness K_b is the
//! linear beam's, positive semi-definite, and K = Σ K_b over the intact beams. So for a
//! lattice with beams removed, xᵀK'x ≤ xᵀKx for every x, and by Courant–Fischer
//! λ_max(M^(−½)K'M^(−½)) ≤ λ_max(M^(−½)KM^(−½)): the uncut lattice's Δt_crit is a lower bound
//! for every crack cut into it, and a step chosen from it is stable for all of them. The strip
//! therefore takes Δt_crit from its uncut lattice, and a study computes it once per
//! realisation ([`StabilityMemo`]) instead of once per crack length.

use crate::statics::free_dof_map;
use crate::tangent::Tangent;
use crate::system::System;

/// Estimate of ω_max² (1/s²) and Δt_crit (s) for the free dofs of `s` at its current state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StabilityLimit {
    /// Largest eigenvalue of M⁻¹K, 1/s².
    pub omega_max_sq: f64,
    /// 2/ω_max, s.
    pub dt_crit_s: f64,
    /// Lanczos steps taken.
    pub lanczos_steps: usize,
}

/// Remembers Δt_crit by the fingerprint of the system it was computed on, so runs on the same
/// lattice (a study's crack lengths of one realisation) compute it once. The value is a pure
/// function of the fingerprinted system, so who computes it first changes nothing.
pub trait StabilityMemo: Sync {
    /// Δt_crit of the system with fingerprint `key`, s: remembered, or `compute()`d now.
    fn dt_crit_s(&self, key: u128, compute: &mut dyn FnMut() -> f64) -> f64;
}

/// Computes every time (a single run).
pub struct NoMemo;

impl StabilityMemo for NoMemo {
    fn dt_crit_s(&self, _key: u128, compute: &mut dyn FnMut() -> f64) -> f64 {
        compute()
    }
}

/// A 128-bit fingerprint of everything [`stability_limit`] reads from `s`: the held
/// particles, masses and inertias, the intact bonds' ends, frames and stiffnesses, and the
/// state. Two SipHash streams with different leading words; a collision needs two different
/// systems with equal 128-bit hashes.
pub fn fingerprint(s: &System) -> u128 {
    use std::hash::{Hash, Hasher};
    let mut hs = [std::collections::hash_map::DefaultHasher::new(), std::collections::hash_map::DefaultHasher::new()];
    hs[0].write_u64(0x5eed_0001);
    hs[1].write_u64(0x5eed_0002);
    let bits = |h: &mut std::collections::hash_map::DefaultHasher, v: &[f64]| v.iter().for_each(|x| h.write_u64(x.to_bits()));
    for h in hs.iter_mut() {
        s.particles().hash(h);
        for p in 0..s.particles() {
            h.write_u8(s.is_prescribed(p) as u8);
        }
        bits(h, &s.mass);
        bits(h, &s.inertia);
        bits(h, &s.ux);
        bits(h, &s.uy);
        bits(h, &s.phi);
        h.write_u64(s.g_over_e.to_bits());
        for k in s.intact() {
            let (i, j) = s.ends(k);
            let (f, sec) = (s.frame(k), s.section(k));
            h.write_usize(i);
            h.write_usize(j);
            bits(h, &[f.l_m, f.cos_b, f.sin_b, sec.ea_n, sec.ei_nm2, sec.ga_n]);
        }
    }
    (u128::from(hs[0].finish()) << 64) | u128::from(hs[1].finish())
}

/// The tangent of `s` at its current state over the free dofs `map`.
fn tangent_at(s: &System, map: &[u32], n: usize) -> Tangent {
    let mut k = Tangent::pattern(s, map, n);
    k.assemble(s, map);
    k
}

/// Largest eigenvalue of the symmetric tridiagonal (alpha on the diagonal, beta off it), by
/// Sturm-sequence bisection.
fn tridiagonal_max_eigenvalue(alpha: &[f64], beta: &[f64]) -> f64 {
    let m = alpha.len();
    let mut hi: f64 = f64::MIN;
    let mut lo: f64 = f64::MAX;
    for i in 0..m {
        let r = if i > 0 { beta[i - 1].abs() } else { 0.0 } + if i + 1 < m { beta[i].abs() } else { 0.0 };
        hi = hi.max(alpha[i] + r);
        lo = lo.min(alpha[i] - r);
    }
    // Count of eigenvalues below x.
    let count_below = |x: f64| {
        let mut c = 0;
        let mut d = 1.0;
        for i in 0..m {
            let b2 = if i > 0 { beta[i - 1] * beta[i - 1] } else { 0.0 };
            d = alpha[i] - x - if i > 0 { b2 / d } else { 0.0 };
            if d == 0.0 {
                d = f64::MIN_POSITIVE;
            }
            if d < 0.0 {
                c += 1;
            }
        }
        c
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if count_below(mid) >= m {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-14 * hi.abs() {
            break;
        }
    }
    hi
}

/// Estimate the stability limit of `s` with at most `max_steps` Lanczos steps.
pub fn stability_limit(s: &System, max_steps: usize) -> StabilityLimit {
    let (map, n) = free_dof_map(s);
    if n == 0 {
        return StabilityLimit { omega_max_sq: 0.0, dt_crit_s: f64::INFINITY, lanczos_steps: 0 };
    }
    let mut inv_sqrt_m = vec![0.0; n];
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            let p = d / 3;
            let m = if d % 3 == 2 { s.inertia[p] } else { s.mass[p] };
            inv_sqrt_m[f as usize] = 1.0 / m.sqrt();
        }
    }
    let k = tangent_at(s, &map, n);
    // A deterministic start vector with every component present.
    let mut q: Vec<f64> = (0..n).map(|i| 1.0 + 0.5 * ((i as f64 * 0.618_033_988_75).fract() - 0.5)).collect();
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    q.iter_mut().for_each(|v| *v /= norm);
    let mut q_prev = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut tmp = vec![0.0; n];
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let steps = max_steps.min(n);
    let mut last = 0.0;
    let mut taken = 0;
    for it in 0..steps {
        for i in 0..n {
            tmp[i] = q[i] * inv_sqrt_m[i];
        }
        k.mul(&tmp, &mut w);
        for i in 0..n {
            w[i] *= inv_sqrt_m[i];
        }
        let a: f64 = w.iter().zip(&q).map(|(x, y)| x * y).sum();
        let b_prev = if it > 0 { beta[it - 1] } else { 0.0 };
        for i in 0..n {
            w[i] -= a * q[i] + b_prev * q_prev[i];
        }
        alpha.push(a);
        taken = it + 1;
        let b = w.iter().map(|v| v * v).sum::<f64>().sqrt();
        if it % 10 == 9 || b == 0.0 || it + 1 == steps {
            let est = tridiagonal_max_eigenvalue(&alpha, &beta);
            if b == 0.0 || (est - last).abs() <= 1e-10 * est {
                last = est;
                break;
            }
            last = est;
        }
        beta.push(b);
        std::mem::swap(&mut q_prev, &mut q);
        for i in 0..n {
            q[i] = w[i] / b;
        }
    }
    let lam = if alpha.len() == beta.len() + 1 { tridiagonal_max_eigenvalue(&alpha, &beta) } else { last };
    let lam = lam.max(last);
    StabilityLimit { omega_max_sq: lam, dt_crit_s: 2.0 / lam.sqrt(), lanczos_steps: taken }
}

/// Smallest Ritz value of M⁻¹K (1/s²) over the span of `trials` (each 3 values per particle;
/// prescribed dofs are ignored): an upper bound on ω_min², close to it when the trials span
/// the shape of the lowest mode. Used for the slowest relaxation time of a damped lattice.
pub fn lowest_ritz_omega_sq(s: &System, trials: &[Vec<f64>]) -> f64 {
    let (map, n) = free_dof_map(s);
    let m = trials.len();
    if n == 0 || m == 0 {
        return f64::INFINITY;
    }
    let k = tangent_at(s, &map, n);
    let free: Vec<Vec<f64>> = trials
        .iter()
        .map(|t| {
            let mut v = vec![0.0; n];
            for (d, &f) in map.iter().enumerate() {
                if f != u32::MAX {
                    v[f as usize] = t[d];
                }
            }
            v
        })
        .collect();
    let mut mass = vec![0.0; n];
    for (d, &f) in map.iter().enumerate() {
        if f != u32::MAX {
            mass[f as usize] = if d % 3 == 2 { s.inertia[d / 3] } else { s.mass[d / 3] };
        }
    }
    let kv: Vec<Vec<f64>> = free
        .iter()
        .map(|v| {
            let mut w = vec![0.0; n];
            k.mul(v, &mut w);
            w
        })
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let mut kr = vec![vec![0.0; m]; m];
    let mut mr = vec![vec![0.0; m]; m];
    for a in 0..m {
        for b in 0..m {
            kr[a][b] = dot(&free[a], &kv[b]);
            mr[a][b] = free[a].iter().zip(&free[b]).zip(&mass).map(|((x, y), w)| x * y * w).sum();
        }
    }
    smallest_generalized_eigenvalue(kr, mr)
}

/// Smallest λ of K v = λ M v for a small symmetric K and positive definite M: Cholesky of M,
/// then cyclic Jacobi rotations on L⁻¹ K L⁻ᵀ.
fn smallest_generalized_eigenvalue(k: Vec<Vec<f64>>, m: Vec<Vec<f64>>) -> f64 {
    let n = k.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|p| l[i][p] * l[j][p]).sum();
            if i == j {
                let d = m[i][i] - s;
                if !(d > 0.0) {
                    return f64::INFINITY;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (m[i][j] - s) / l[j][j];
            }
        }
    }
    // A = L⁻¹ K L⁻ᵀ by forward substitution on columns, then on rows.
    let solve_lower = |b: &[f64]| {
        let mut x = vec![0.0; n];
        for i in 0..n {
            x[i] = (b[i] - (0..i).map(|p| l[i][p] * x[p]).sum::<f64>()) / l[i][i];
        }
        x
    };
    let y: Vec<Vec<f64>> = (0..n).map(|c| solve_lower(&(0..n).map(|r| k[r][c]).collect::<Vec<_>>())).collect(); // y[c] = L⁻¹ K[:, c]
    let mut a: Vec<Vec<f64>> = (0..n).map(|r| solve_lower(&(0..n).map(|c| y[c][r]).collect::<Vec<_>>())).collect();
    for _sweep in 0..50 {
        let off: f64 = (0..n).flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j))).map(|(i, j)| a[i][j] * a[i][j]).sum();
        if off <= 1e-30 * (0..n).map(|i| a[i][i] * a[i][i]).sum::<f64>() {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q] == 0.0 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for r in 0..n {
                    let (arp, arq) = (a[r][p], a[r][q]);
                    a[r][p] = c * arp - s * arq;
                    a[r][q] = s * arp + c * arq;
                }
                for r in 0..n {
                    let (apr, aqr) = (a[p][r], a[q][r]);
                    a[p][r] = c * apr - s * aqr;
                    a[q][r] = s * apr + c * aqr;
                }
            }
        }
    }
    (0..n).map(|i| a[i][i]).fold(f64::INFINITY, f64::min)
}

/// Slowest decay time, s, of a mode of frequency ω (ω² = `omega_sq`) under mass-proportional
/// damping at `rate_per_s`: u'' + r·u' + ω²·u = 0 decays as exp(−t/τ) with
/// 1/τ = r/2 − √(r²/4 − ω²) when overdamped (r > 2ω) and r/2 otherwise. Infinite when undamped.
pub fn relaxation_time_s(omega_sq: f64, rate_per_s: f64) -> f64 {
    if !(rate_per_s > 0.0) {
        return f64::INFINITY;
    }
    let half = 0.5 * rate_per_s;
    let disc = half * half - omega_sq;
    // r/2 − √(r²/4 − ω²) = ω² / (r/2 + √(r²/4 − ω²)), without cancellation.
    let decay = if disc > 0.0 { omega_sq / (half + disc.sqrt()) } else { half };
    1.0 / decay
}
