//! Crack-path roughness: the main path's height h(x) across the crack line, its height–height
//! correlation Δh(ℓ) = ⟨(h(x + ℓ) − h(x))²⟩^½ and the Hurst exponent H of Δh ∝ ℓ^H, the
//! standard observable of disordered fracture (H ≈ 0.8 out of plane in many materials, about
//! 0.5–0.7 for in-plane paths in lattice models).
//!
//! The path is sampled on bins one cell pitch wide along the crack, from the pre-crack's tip to
//! the front: h of a bin is the mean across-coordinate of the crack bonds in it (a branched bin
//! averages its branches, so the path is the crack's centre line there); bins with no crack bond
//! are left out of every difference that needs them. H is the least-squares slope of ln Δh
//! against ln ℓ over ℓ from [`FIT_MIN_PITCHES`] pitches to a quarter of the path (longer lags
//! average too few differences).

use serde::{Deserialize, Serialize};

/// The fit range starts at this many cell pitches (below it the lattice's own steps dominate).
pub const FIT_MIN_PITCHES: usize = 2;
/// Fewest lags in the fit range for an exponent.
pub const MIN_FIT_LAGS: usize = 4;

/// A path's roughness.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Roughness {
    /// Bins along the path with a crack bond.
    pub points: u32,
    /// Δh at one pitch, m (0 for a straight path).
    pub dh_one_pitch_m: f64,
    /// The Hurst exponent, when the path is long and rough enough to fit.
    pub hurst: Option<f64>,
    /// The fit range, m.
    pub fit_from_m: f64,
    /// See `fit_from_m`.
    pub fit_to_m: f64,
}

/// Δh(ℓ) for lags ℓ = 1 … max_lag bins of `h` (None where a bin is empty); None where no pair.
pub fn height_height(h: &[Option<f64>], max_lag: usize) -> Vec<Option<f64>> {
    (1..=max_lag)
        .map(|l| {
            let d: Vec<f64> = (0..h.len().saturating_sub(l)).filter_map(|i| Some((h[i + l]? - h[i]?).powi(2))).collect();
            (!d.is_empty()).then(|| (d.iter().sum::<f64>() / d.len() as f64).sqrt())
        })
        .collect()
}

/// The roughness of the path `points` (along, across), m, from `from_m` to `to_m` in bins of
/// `pitch_m`.
pub fn roughness(points: impl Iterator<Item = (f64, f64)>, from_m: f64, to_m: f64, pitch_m: f64) -> Roughness {
    let bins = ((to_m - from_m) / pitch_m).floor().max(0.0) as usize;
    let mut sum = vec![(0.0, 0u32); bins];
    for (a, c) in points {
        let k = ((a - from_m) / pitch_m).floor();
        if k >= 0.0 && (k as usize) < bins {
            sum[k as usize].0 += c;
            sum[k as usize].1 += 1;
        }
    }
    let h: Vec<Option<f64>> = sum.iter().map(|&(s, n)| (n > 0).then(|| s / n as f64)).collect();
    let max_lag = bins / 4;
    let dh = height_height(&h, max_lag.max(1));
    let fit: Vec<(f64, f64)> = dh.iter().enumerate().skip(FIT_MIN_PITCHES - 1).filter_map(|(i, d)| d.filter(|&d| d > 0.0).map(|d| (((i + 1) as f64).ln(), d.ln()))).collect();
    let hurst = (fit.len() >= MIN_FIT_LAGS).then(|| {
        let n = fit.len() as f64;
        let (mx, my) = (fit.iter().map(|p| p.0).sum::<f64>() / n, fit.iter().map(|p| p.1).sum::<f64>() / n);
        fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum::<f64>() / fit.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>()
    });
    Roughness {
        points: h.iter().filter(|x| x.is_some()).count() as u32,
        dh_one_pitch_m: dh.first().copied().flatten().unwrap_or(0.0),
        hurst,
        fit_from_m: FIT_MIN_PITCHES as f64 * pitch_m,
        fit_to_m: max_lag as f64 * pitch_m,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::Mat;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// Fractional Brownian motion of Hurst exponent `hurst` on `n` points: the cumulative sum of
    /// fractional Gaussian noise drawn exactly through the Cholesky factor of its covariance.
    fn fbm(n: usize, hurst: f64, seed: u64) -> Vec<f64> {
        let g = |k: f64| 0.5 * ((k + 1.0).abs().powf(2.0 * hurst) - 2.0 * k.abs().powf(2.0 * hurst) + (k - 1.0).abs().powf(2.0 * hurst));
        let c = Mat::from_fn(n, n, |i, j| g(i as f64 - j as f64));
        let l = c.llt(faer::Side::Lower).unwrap().L().to_owned();
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(seed);
        let z: Vec<f64> = (0..n).map(|_| StandardNormal.sample(&mut rng)).collect();
        let mut h = 0.0;
        (0..n).map(|i| { h += (0..=i).map(|j| l[(i, j)] * z[j]).sum::<f64>(); h }).collect()
    }

    /// A straight path has no roughness and no exponent; paths of fractional Brownian motion
    /// with H = 0.5 and 0.7 (400 points, 40 seeded paths each) give back H: the mean estimate
    /// within 0.05 of the truth. One path's fit over lags 2 … 100 scatters by 0.16–0.17 (measured
    /// over 12 paths), 0.027 over 40, and the structure function's log-bias at the longer lags
    /// pulls it down by about 0.02 (0.479 and 0.678 over 12).
    #[test]
    fn a_straight_path_is_smooth_and_fractional_brownian_paths_give_back_their_hurst_exponent() {
        let straight = roughness((0..100).map(|k| (k as f64 * 1e-3 + 5e-4, 0.2)), 0.0, 0.1, 1e-3);
        assert_eq!((straight.points, straight.dh_one_pitch_m, straight.hurst), (100, 0.0, None));
        for truth in [0.5, 0.7] {
            let est: Vec<f64> = (0..40)
                .map(|s| {
                    let h = fbm(400, truth, 100 + s);
                    roughness(h.iter().enumerate().map(|(k, &y)| (k as f64 + 0.5, y)), 0.0, 400.0, 1.0).hurst.unwrap()
                })
                .collect();
            let mean = est.iter().sum::<f64>() / est.len() as f64;
            assert!((mean - truth).abs() < 0.05, "H = {truth}: estimated {mean:.3} ({est:?})");
        }
        // The scale: the noise's increments have unit variance, so on paths scaled to metres
        // (heights × 2.5 mm, a pitch of 1 mm) Δh at one pitch is 2.5 mm. One path's rms over
        // 399 increments scatters by 1/√(2·399) = 3.5 %, the mean of 40 by 0.56 %: 2 % asked
        // (a 2× error in Δh, or a pitch taken as two bins, is far outside).
        let (s, pitch) = (2.5e-3, 1e-3);
        let dh: Vec<f64> = (0..40)
            .map(|k| {
                let h = fbm(400, 0.7, 300 + k);
                roughness(h.iter().enumerate().map(|(i, &y)| ((i as f64 + 0.5) * pitch, s * y)), 0.0, 400.0 * pitch, pitch).dh_one_pitch_m
            })
            .collect();
        let mean = dh.iter().sum::<f64>() / dh.len() as f64;
        assert!((mean / s - 1.0).abs() < 0.02, "Δh at one pitch {mean:e} m, the paths' {s:e} m");
    }
}
