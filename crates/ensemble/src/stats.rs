//! Tests on counts and families of tests: the Wilson interval of a proportion, Fisher's exact
//! test of two proportions, and Holm's step-down adjustment.
//!
//! They let a study count every run: how many of a level's runs propagated is itself a result
//! (Wilson, Fisher), and a table of many tests is read with its family-wise error held (Holm).
//! Distributions come from statrs.

use statrs::distribution::{ContinuousCDF, Discrete, Hypergeometric, Normal};

/// Relative tolerance under which two table probabilities count as equal in Fisher's test
/// (the convention of R's `fisher.test`), so ties from rounding are not lost.
pub const FISHER_TIE_REL: f64 = 1e-7;

/// Wilson score 95 % interval of the proportion `x` of `n`; `None` for n = 0.
pub fn wilson95(x: usize, n: usize) -> Option<(f64, f64)> {
    if n == 0 {
        return None;
    }
    let z = Normal::new(0.0, 1.0).ok()?.inverse_cdf(0.975);
    let (nf, p) = (n as f64, x as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = z / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    Some(((centre - half).max(0.0), (centre + half).min(1.0)))
}

/// Two-sided Fisher exact test of the 2×2 table [[a, b], [c, d]] (rows: two samples; columns:
/// success, failure): the probability, with the margins fixed, of every table at most as
/// likely as the one observed. `None` when a margin is empty (nothing to compare).
pub fn fisher_exact(a: u64, b: u64, c: u64, d: u64) -> Option<f64> {
    let (n, successes, draws) = (a + b + c + d, a + c, a + b);
    if draws == 0 || draws == n {
        return None;
    }
    let h = Hypergeometric::new(n, successes, draws).ok()?;
    let lo = draws.saturating_sub(n - successes);
    let hi = draws.min(successes);
    let observed = h.pmf(a);
    let p: f64 = (lo..=hi).map(|k| h.pmf(k)).filter(|&q| q <= observed * (1.0 + FISHER_TIE_REL)).sum();
    Some(p.min(1.0))
}

/// Holm's step-down adjustment of a family of p-values; `None` entries are not tests and are
/// left out of the family (and stay `None`).
pub fn holm(p: &[Option<f64>]) -> Vec<Option<f64>> {
    let mut idx: Vec<usize> = (0..p.len()).filter(|&i| p[i].is_some()).collect();
    idx.sort_by(|&i, &j| p[i].unwrap().total_cmp(&p[j].unwrap()).then(i.cmp(&j)));
    let m = idx.len();
    let mut out = vec![None; p.len()];
    let mut running: f64 = 0.0;
    for (rank, &i) in idx.iter().enumerate() {
        let adj = ((m - rank) as f64 * p[i].unwrap()).min(1.0);
        running = running.max(adj);
        out[i] = Some(running);
    }
    out
}
