//! Break-log statistics of a study, per sweep point and level: how many bursts the break logs
//! hold,
//! the exponent of a power law fitted to their sizes, and the mean waiting time between them
//! with its interval — the avalanche-size and waiting-time statistics of random-fuse and
//! beam-lattice studies of disordered fracture — the crack paths' mean Hurst exponent, and
//! the energy released per unit of new surface over the velocity window against γf.
//!
//! Sizes (breaks per burst, whole numbers from 1) take the discrete power law's exact
//! maximum-likelihood exponent over the fit range s ≥ s_min = 1 (every burst): the α that
//! maximises −n·ln ζ(α, s_min) − α·Σ ln s (Clauset, Shalizi & Newman 2009, eq. 3.5; their
//! closed-form approximation is biased by tens of per cent at s_min = 1), with the standard
//! error from the likelihood's curvature. The Hurwitz ζ is summed directly to [`ZETA_TERMS`]
//! and its tail taken by Euler–Maclaurin (no crate of the workspace has it). The waits take the
//! exponential's maximum likelihood (their mean) with its exact interval, 2n·w̄/χ²(2n). Both
//! fits are reported with their ranges, never a verdict that the data follow them.

use crate::journal::RunRecord;
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The power-law fit's lower end: every burst, a single break included.
pub const SIZE_MIN: f64 = 1.0;

/// One cell's burst statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BurstStats {
    /// Sweep point.
    pub sweep_index: u32,
    /// Its values, as shown.
    pub sweep: Vec<String>,
    /// Perturbation level.
    pub level: f64,
    /// Runs with a break log.
    pub runs: u32,
    /// Bursts in them.
    pub bursts: u32,
    /// Largest burst, breaks.
    pub size_max: u32,
    /// Power-law exponent of the sizes (fit range: sizes ≥ [`SIZE_MIN`]), with its 95 % interval.
    pub size_alpha: Option<f64>,
    /// See `size_alpha`.
    pub size_alpha_lo: Option<f64>,
    /// See `size_alpha`.
    pub size_alpha_hi: Option<f64>,
    /// Waits between bursts in these runs.
    pub waits: u32,
    /// Mean wait (the exponential's maximum likelihood), s, with its exact 95 % interval.
    pub mean_wait_s: Option<f64>,
    /// See `mean_wait_s`.
    pub mean_wait_lo_s: Option<f64>,
    /// See `mean_wait_s`.
    pub mean_wait_hi_s: Option<f64>,
    /// Runs whose crack path gave a Hurst exponent ([`brittle_core::roughness`]).
    pub hurst_runs: u32,
    /// Their mean exponent, sd and Student-t 95 % half-width.
    pub hurst_mean: Option<f64>,
    /// See `hurst_mean`.
    pub hurst_sd: Option<f64>,
    /// See `hurst_mean`.
    pub hurst_ci95: Option<f64>,
    /// Runs with G over their velocity window.
    pub g_runs: u32,
    /// Their mean G/γf (γf the lattice's own), sd and Student-t 95 % half-width.
    pub g_over_gamma_f_mean: Option<f64>,
    /// See `g_over_gamma_f_mean`.
    pub g_over_gamma_f_sd: Option<f64>,
    /// See `g_over_gamma_f_mean`.
    pub g_over_gamma_f_ci95: Option<f64>,
}

/// Terms of the Hurwitz ζ summed before its Euler–Maclaurin tail (the tail's error is then
/// below 1e-12 of the sum for every exponent fitted).
pub const ZETA_TERMS: usize = 1000;

/// ζ(α, q) = Σ_{k≥0} (k + q)^−α for α > 1, q ≥ 1.
pub fn hurwitz_zeta(alpha: f64, q: f64) -> f64 {
    let head: f64 = (0..ZETA_TERMS).map(|k| (k as f64 + q).powf(-alpha)).sum();
    let x = ZETA_TERMS as f64 + q;
    // Euler–Maclaurin from x: the integral, half the first term, and two derivative terms.
    head + x.powf(1.0 - alpha) / (alpha - 1.0) + 0.5 * x.powf(-alpha) + alpha / 12.0 * x.powf(-alpha - 1.0) - alpha * (alpha + 1.0) * (alpha + 2.0) / 720.0 * x.powf(-alpha - 3.0)
}

/// Largest exponent the fit searches up to.
pub const ALPHA_MAX: f64 = 8.0;

/// The discrete power law's maximum-likelihood exponent of `sizes` (whole numbers ≥ `s_min`)
/// and its standard error; none with fewer than two sizes or all at `s_min`.
pub fn power_law_alpha(sizes: &[f64], s_min: f64) -> Option<(f64, f64)> {
    let n = sizes.len() as f64;
    let sum_ln: f64 = sizes.iter().map(|s| s.ln()).sum();
    if n < 2.0 || sizes.iter().all(|&s| s <= s_min) {
        return None;
    }
    let ll = |a: f64| -n * hurwitz_zeta(a, s_min).ln() - a * sum_ln;
    // Golden-section search on the concave log-likelihood.
    let (mut lo, mut hi) = (1.0 + 1e-6, ALPHA_MAX);
    let g = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..100 {
        let (c, d) = (hi - g * (hi - lo), lo + g * (hi - lo));
        if ll(c) > ll(d) {
            hi = d;
        } else {
            lo = c;
        }
    }
    let a = 0.5 * (lo + hi);
    let h = 1e-4 * a;
    let curvature = (ll(a + h) - 2.0 * ll(a) + ll(a - h)) / (h * h);
    (curvature < 0.0).then(|| (a, (-1.0 / curvature).sqrt()))
}

/// The mean of exponential `waits` and its exact 95 % interval (lo, hi).
pub fn exponential_mean(waits: &[f64]) -> Option<(f64, f64, f64)> {
    let n = waits.len();
    if n == 0 {
        return None;
    }
    let total: f64 = waits.iter().sum();
    let chi = ChiSquared::new(2.0 * n as f64).ok()?;
    Some((total / n as f64, 2.0 * total / chi.inverse_cdf(0.975), 2.0 * total / chi.inverse_cdf(0.025)))
}

/// Mean (none without values), sd (none below two) and Student-t 95 % half-width of `x`.
pub(crate) fn mean_sd_half(x: &[f64]) -> (Option<f64>, Option<f64>, Option<f64>) {
    if x.is_empty() {
        return (None, None, None);
    }
    let (m, sd) = crate::aggregate::mean_sd(x);
    (Some(m), (x.len() > 1).then_some(sd), crate::aggregate::ci95(x).map(|(lo, hi)| 0.5 * (hi - lo)))
}

/// Per sweep point and level (in that order), over the runs with a break log.
pub fn burst_stats(records: &[RunRecord]) -> Vec<BurstStats> {
    let mut keys: Vec<(u32, u64)> = records.iter().filter(|r| r.result.as_ref().is_some_and(|x| x.bursts.is_some())).map(|r| (r.sweep_index, r.level.to_bits())).collect();
    keys.sort_by(|a, b| a.0.cmp(&b.0).then(f64::from_bits(a.1).total_cmp(&f64::from_bits(b.1))));
    keys.dedup();
    keys.into_iter()
        .map(|(sweep_index, level)| {
            let mut mine: Vec<&RunRecord> = records.iter().filter(|r| r.sweep_index == sweep_index && r.level.to_bits() == level && r.result.as_ref().is_some_and(|x| x.bursts.is_some())).collect();
            // In run order, whatever order the journal holds them in (runs end in any order on
            // several threads; sums in another order differ in their last digits, and the
            // likelihood's flat top turns that into the eighth digit of α).
            mine.sort_by(|a, b| a.id.cmp(&b.id));
            let bursts: Vec<&brittle_core::breaks::Burst> = mine.iter().flat_map(|r| r.result.as_ref().and_then(|x| x.bursts.as_ref()).into_iter().flatten()).collect();
            let sizes: Vec<f64> = bursts.iter().map(|b| b.breaks as f64).collect();
            let waits: Vec<f64> = bursts.iter().filter_map(|b| b.wait_s).collect();
            let alpha = power_law_alpha(&sizes, SIZE_MIN);
            let hurst: Vec<f64> = mine.iter().filter_map(|r| r.result.as_ref()?.roughness.as_ref()?.hurst).collect();
            let (hm, hsd, half) = mean_sd_half(&hurst);
            let g: Vec<f64> = mine.iter().filter_map(|r| { let x = r.result.as_ref()?; Some(x.g_window_j_m2? / x.gamma_f_lattice_j_m2) }).collect();
            let (gm, gsd, ghalf) = mean_sd_half(&g);
            let wait = exponential_mean(&waits);
            BurstStats {
                sweep_index,
                sweep: mine.first().map(|r| r.sweep.clone()).unwrap_or_default(),
                level: f64::from_bits(level),
                runs: mine.len() as u32,
                bursts: bursts.len() as u32,
                size_max: bursts.iter().map(|b| b.breaks).max().unwrap_or(0),
                size_alpha: alpha.map(|a| a.0),
                size_alpha_lo: alpha.map(|a| a.0 - 1.96 * a.1),
                size_alpha_hi: alpha.map(|a| a.0 + 1.96 * a.1),
                waits: waits.len() as u32,
                mean_wait_s: wait.map(|w| w.0),
                mean_wait_lo_s: wait.map(|w| w.1),
                mean_wait_hi_s: wait.map(|w| w.2),
                hurst_runs: hurst.len() as u32,
                hurst_mean: hm,
                hurst_sd: hsd,
                hurst_ci95: half,
                g_runs: g.len() as u32,
                g_over_gamma_f_mean: gm,
                g_over_gamma_f_sd: gsd,
                g_over_gamma_f_ci95: ghalf,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Seeded synthetic samples of known laws: sizes from the discrete power law of exponent
    /// 2.5 on s ≥ 1 (drawn exactly, by inverting its cumulative sum) and exponential waits of
    /// mean 40 µs. Over 400 samples of 2000 each, the 95 % intervals cover the truth in
    /// 0.93–0.97 of them (the binomial's ±2σ about 0.95 at 400 trials is ±0.022), and the
    /// exponent's mean error is under a fifth of its standard error; ζ(2) = π²/6 to 1e-12.
    #[test]
    fn the_fits_recover_known_exponents_and_means_with_honest_intervals() {
        assert!((hurwitz_zeta(2.0, 1.0) - std::f64::consts::PI.powi(2) / 6.0).abs() < 1e-12);
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(24);
        // The discrete law's cumulative probabilities, far enough that the rest is below 1e-7.
        let z = hurwitz_zeta(2.5, 1.0);
        let mut cdf = Vec::new();
        let mut acc = 0.0;
        for k in 1..200_000u32 {
            acc += (k as f64).powf(-2.5) / z;
            cdf.push(acc);
        }
        let (trials, n) = (400, 2000);
        let (mut a_cover, mut w_cover, mut a_err) = (0, 0, 0.0);
        let mut se = 0.0;
        for _ in 0..trials {
            let sizes: Vec<f64> = (0..n).map(|_| { let u = rng.random::<f64>(); (cdf.partition_point(|&c| c < u) + 1) as f64 }).collect();
            let (a, s) = power_law_alpha(&sizes, SIZE_MIN).unwrap();
            a_cover += ((a - 1.96 * s)..=(a + 1.96 * s)).contains(&2.5) as u32;
            a_err += a - 2.5;
            se = s;
            let waits: Vec<f64> = (0..n).map(|_| -40e-6 * (1.0 - rng.random::<f64>()).ln()).collect();
            let (_, lo, hi) = exponential_mean(&waits).unwrap();
            w_cover += (lo..=hi).contains(&40e-6) as u32;
        }
        let (ac, wc) = (a_cover as f64 / trials as f64, w_cover as f64 / trials as f64);
        assert!((0.93..=0.97).contains(&ac), "exponent coverage {ac}");
        assert!((0.93..=0.97).contains(&wc), "wait coverage {wc}");
        assert!((a_err / trials as f64).abs() < se / 5.0, "bias {} against se {se}", a_err / trials as f64);
    }
}
