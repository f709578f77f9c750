//! The stable time step Δt_crit = 2/ω_max of the semi-implicit Euler scheme, where ω_max² is
//! the largest eigenvalue of M⁻¹K over the free degrees of freedom, rotations included.
//!
//! ω_max² comes from a Lanczos iteration on the symmetric M^(−½)·K·M^(−½) with K the exact tangent
//! at the current state. Ritz values never exceed the true largest eigenvalue and the largest one
//! converges fast, so a modest number of steps gives the limit to well under a per cent.

use crate::statics::{free_dof_map, tangent_triplets};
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

/// Sparse symmetric matrix in compressed rows, for the Lanczos products.
struct Csr {
    start: Vec<usize>,
    col: Vec<u32>,
    val: Vec<f64>,
}

impl Csr {
    fn from_triplets(n: usize, mut t: Vec<faer::sparse::Triplet<u32, u32, f64>>) -> Csr {
        t.sort_unstable_by_key(|e| (e.row, e.col));
        let mut start = vec![0usize; n + 1];
        let mut col = Vec::with_capacity(t.len());
        let mut val: Vec<f64> = Vec::with_capacity(t.len());
        let mut last = (u32::MAX, u32::MAX);
        for e in &t {
            if (e.row, e.col) == last {
                *val.last_mut().unwrap() += e.val;
            } else {
                col.push(e.col);
                val.push(e.val);
                start[e.row as usize + 1] = col.len();
                last = (e.row, e.col);
            }
        }
        for r in 0..n {
            start[r + 1] = start[r + 1].max(start[r]);
        }
        Csr { start, col, val }
    }

    fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (r, yr) in y.iter_mut().enumerate() {
            let mut acc = 0.0;
            for k in self.start[r]..self.start[r + 1] {
                acc += self.val[k] * x[self.col[k] as usize];
            }
            *yr = acc;
        }
    }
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
    let k = Csr::from_triplets(n, tangent_triplets(s, &map));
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
