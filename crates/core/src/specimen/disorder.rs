//! `[disorder]`: scatter drawn on a specimen's lattice after its topology — wall thickness,
//! missing walls, strength — each kind from its own stream (a jump of the table's seed, so
//! adding one kind never changes another's draws).
//!
//! A correlated field (`[disorder.field]`) is drawn spectrally with `rustfft` and scales the
//! walls' width or the beams' Ψ0 by a log-normal factor of the asked CV.
//!
//! Missing walls keep the specimen one piece by construction: a random spanning tree of the
//! walls (Kruskal's over the walls in a random order) is protected and the walls removed are
//! drawn from the rest, so at most E − V + 1 of E walls can go (about a third of a honeycomb's,
//! half of a square grid's).

use super::model::{DisorderDef, FieldDef, FieldTarget};
use crate::error::CoreError;
use crate::lattice::Grid;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_distr::{Distribution, LogNormal, Weibull};
use rand_xoshiro::Xoshiro256PlusPlus;

/// The stream of one kind of scatter: the seed's `k`-th jump (2¹²⁸ draws apart).
fn stream(seed: u64, k: usize) -> Xoshiro256PlusPlus {
    let mut r = Xoshiro256PlusPlus::seed_from_u64(seed);
    for _ in 0..k {
        r.jump();
    }
    r
}

const THICKNESS_STREAM: usize = 1;
const MISSING_STREAM: usize = 2;
const STRENGTH_STREAM: usize = 3;
const FIELD_STREAM: usize = 4;

/// Check the table's numbers.
pub fn check(d: &DisorderDef) -> Result<(), CoreError> {
    if let Some(cv) = d.thickness_cv {
        if !(cv.is_finite() && (0.0..=2.0).contains(&cv)) {
            return Err(CoreError::bad("disorder.thickness_cv", format!("{cv} must lie in [0, 2]")));
        }
    }
    if let Some(f) = d.missing_walls {
        if !(f.is_finite() && (0.0..1.0).contains(&f)) {
            return Err(CoreError::bad("disorder.missing_walls", format!("{f} must lie in [0, 1)")));
        }
    }
    if let Some(m) = d.weibull_modulus {
        if !(m.is_finite() && m > 0.0) {
            return Err(CoreError::bad("disorder.weibull_modulus", format!("{m} must be positive")));
        }
    }
    if let Some(f) = &d.field {
        let l = f.correlation_length_m;
        if !(l.is_finite() && l > 0.0) {
            return Err(CoreError::bad("disorder.field.correlation_length_m", format!("{l} must be a positive length")));
        }
        if !(f.cv.is_finite() && (0.0..=2.0).contains(&f.cv)) {
            return Err(CoreError::bad("disorder.field.cv", format!("{} must lie in [0, 2]", f.cv)));
        }
    }
    if d.weibull_length_scaling.is_some() && d.weibull_modulus.is_none() {
        return Err(CoreError::bad("disorder.weibull_length_scaling", "goes with a weibull_modulus"));
    }
    Ok(())
}

/// Scatter the walls' widths and remove the missing walls of `grid`.
pub fn apply_to_grid(d: &DisorderDef, grid: &mut Grid) -> Result<(), CoreError> {
    if let Some(cv) = d.thickness_cv.filter(|&cv| cv > 0.0) {
        // ln w ~ N(μ, σ²) with σ² = ln(1 + cv²), μ = −σ²/2: mean 1, coefficient of variation cv.
        let s2 = (1.0 + cv * cv).ln();
        let dist = LogNormal::new(-0.5 * s2, s2.sqrt()).map_err(|e| CoreError::bad("disorder.thickness_cv", e.to_string()))?;
        let mut r = stream(d.seed, THICKNESS_STREAM);
        for w in &mut grid.walls {
            w.width_m *= dist.sample(&mut r);
        }
    }
    if let Some(f) = d.field.as_ref().filter(|f| f.onto == FieldTarget::Thickness) {
        let field = correlated(d, f, super::regions::bounds(grid))?;
        for w in &mut grid.walls {
            let (i, j) = (w.i as usize, w.j as usize);
            w.width_m *= log_normal_factor(f.cv, field.at(0.5 * (grid.x[i] + grid.x[j]), 0.5 * (grid.y[i] + grid.y[j])));
        }
    }
    if let Some(f) = d.missing_walls.filter(|&f| f > 0.0) {
        remove_walls(grid, f, &mut stream(d.seed, MISSING_STREAM))?;
    }
    Ok(())
}

/// The table's field over `bbox`, refused when ℓ exceeds the specimen.
fn correlated(d: &DisorderDef, f: &FieldDef, bbox: [f64; 4]) -> Result<GaussianField, CoreError> {
    let size = (bbox[2] - bbox[0]).max(bbox[3] - bbox[1]);
    if f.correlation_length_m > size {
        return Err(CoreError::bad("disorder.field.correlation_length_m", format!("{} m is larger than the specimen ({size:.4e} m across)", f.correlation_length_m)));
    }
    GaussianField::draw(bbox, f.correlation_length_m, &mut stream(d.seed, FIELD_STREAM))
}

fn remove_walls(grid: &mut Grid, fraction: f64, r: &mut Xoshiro256PlusPlus) -> Result<(), CoreError> {
    let n = grid.len();
    let mut order: Vec<usize> = (0..grid.walls.len()).collect();
    order.shuffle(r);
    let mut sets = petgraph::unionfind::UnionFind::<usize>::new(n);
    let mut tree = vec![false; grid.walls.len()];
    for &k in &order {
        // Kruskal's: a wall joining two pieces so far is the tree's.
        tree[k] = sets.union(grid.walls[k].i as usize, grid.walls[k].j as usize);
    }
    let want = (fraction * grid.walls.len() as f64).round() as usize;
    let spare: Vec<usize> = order.iter().copied().filter(|&k| !tree[k]).collect();
    if want > spare.len() {
        return Err(CoreError::bad(
            "disorder.missing_walls",
            format!("{fraction} of {} walls is {want}; only {} can go without breaking the specimen into pieces (the walls beyond a spanning tree)", grid.walls.len(), spare.len()),
        ));
    }
    // The spare walls in the shuffled order: the first `want` of them go.
    let mut gone = vec![false; grid.walls.len()];
    for &k in &spare[..want] {
        gone[k] = true;
    }
    let mut k = 0;
    grid.walls.retain(|_| {
        k += 1;
        !gone[k - 1]
    });
    Ok(())
}

/// Each lattice bond's factor on Ψ0 (all 1 without strength disorder): Weibull of modulus m and
/// mean 1, its scale × (l/l̄)^(−1/m) with length scaling; × a correlated field's log-normal
/// factor at the bond's midpoint when the field is onto strength.
pub fn strength_factors(d: &DisorderDef, bond_lengths_m: &[f64], midpoints_m: &[(f64, f64)]) -> Result<Vec<f64>, CoreError> {
    let mut out = weibull_factors(d, bond_lengths_m)?;
    if let Some(f) = d.field.as_ref().filter(|f| f.onto == FieldTarget::Strength) {
        let (xs, ys): (Vec<f64>, Vec<f64>) = midpoints_m.iter().copied().unzip();
        let field = correlated(d, f, super::regions::bounds_of(&xs, &ys))?;
        for (o, &(x, y)) in out.iter_mut().zip(midpoints_m) {
            *o *= log_normal_factor(f.cv, field.at(x, y));
        }
    }
    Ok(out)
}

fn weibull_factors(d: &DisorderDef, bond_lengths_m: &[f64]) -> Result<Vec<f64>, CoreError> {
    let Some(m) = d.weibull_modulus else { return Ok(vec![1.0; bond_lengths_m.len()]) };
    let scale = 1.0 / statrs::function::gamma::gamma(1.0 + 1.0 / m);
    let mean_l = bond_lengths_m.iter().sum::<f64>() / bond_lengths_m.len().max(1) as f64;
    let mut r = stream(d.seed, STRENGTH_STREAM);
    let unit = Weibull::new(1.0, m).map_err(|e| CoreError::bad("disorder.weibull_modulus", e.to_string()))?;
    Ok(bond_lengths_m
        .iter()
        .map(|&l| {
            let size = if d.weibull_length_scaling == Some(true) { (l / mean_l).powf(-1.0 / m) } else { 1.0 };
            scale * size * unit.sample(&mut r)
        })
        .collect())
}

/// A zero-mean, unit-variance Gaussian field of covariance exp(−r²/(2ℓ²)) over a box, drawn
/// spectrally: white noise on a grid of at most ℓ/4 spacing over the box padded by 4ℓ on every
/// side (so the FFT's periodicity correlates nothing inside it), filtered in Fourier space by the
/// square root of the covariance's spectrum, transformed back and scaled to the grid's own
/// unit variance; read by bilinear interpolation.
pub struct GaussianField {
    origin: [f64; 2],
    step_m: f64,
    nx: usize,
    ny: usize,
    values: Vec<f64>,
}

/// Grid points of a field at most (memory and time; ℓ/4 over the padded box).
pub const MAX_FIELD_POINTS: usize = 1 << 22;

impl GaussianField {
    /// The field over `bbox` ([x0, y0, x1, y1]) of correlation length `ell_m`, from `r`.
    pub fn draw(bbox: [f64; 4], ell_m: f64, r: &mut Xoshiro256PlusPlus) -> Result<GaussianField, CoreError> {
        use rand_distr::StandardNormal;
        use rustfft::{num_complex::Complex, FftPlanner};
        let pad = 4.0 * ell_m;
        let (w, h) = (bbox[2] - bbox[0] + 2.0 * pad, bbox[3] - bbox[1] + 2.0 * pad);
        let step = 0.25 * ell_m;
        let (nx, ny) = ((w / step).ceil() as usize + 1, (h / step).ceil() as usize + 1);
        if nx * ny > MAX_FIELD_POINTS {
            return Err(CoreError::bad("disorder.field.correlation_length_m", format!("{ell_m} m needs {} grid points over the specimen, above {MAX_FIELD_POINTS}: a longer ℓ", nx * ny)));
        }
        let mut a: Vec<Complex<f64>> = (0..nx * ny).map(|_| Complex::new(StandardNormal.sample(r), 0.0)).collect();
        let mut planner = FftPlanner::<f64>::new();
        let (fx, fy) = (planner.plan_fft_forward(nx), planner.plan_fft_forward(ny));
        let (ix, iy) = (planner.plan_fft_inverse(nx), planner.plan_fft_inverse(ny));
        let transform = |a: &mut Vec<Complex<f64>>, px: &std::sync::Arc<dyn rustfft::Fft<f64>>, py: &std::sync::Arc<dyn rustfft::Fft<f64>>| {
            for row in a.chunks_mut(nx) {
                px.process(row);
            }
            let mut col = vec![Complex::new(0.0, 0.0); ny];
            for c in 0..nx {
                for (k, v) in col.iter_mut().enumerate() {
                    *v = a[k * nx + c];
                }
                py.process(&mut col);
                for (k, v) in col.iter().enumerate() {
                    a[k * nx + c] = *v;
                }
            }
        };
        transform(&mut a, &fx, &fy);
        // The Gaussian covariance's spectrum ∝ exp(−k²ℓ²/2): its square root filters the noise.
        let wave = |k: usize, n: usize| 2.0 * std::f64::consts::PI * (if k <= n / 2 { k as f64 } else { k as f64 - n as f64 }) / (n as f64 * step);
        for ky in 0..ny {
            for kx in 0..nx {
                let k2 = wave(kx, nx).powi(2) + wave(ky, ny).powi(2);
                a[ky * nx + kx] *= (-0.25 * k2 * ell_m * ell_m).exp();
            }
        }
        transform(&mut a, &ix, &iy);
        let mut values: Vec<f64> = a.iter().map(|c| c.re).collect();
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd = (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
        values.iter_mut().for_each(|v| *v = (*v - mean) / sd);
        Ok(GaussianField { origin: [bbox[0] - pad, bbox[1] - pad], step_m: step, nx, ny, values })
    }

    /// The field of a file's `seed` (its field stream).
    pub fn of_seed(bbox: [f64; 4], ell_m: f64, seed: u64) -> Result<GaussianField, CoreError> {
        GaussianField::draw(bbox, ell_m, &mut stream(seed, FIELD_STREAM))
    }

    /// The field at (x, y), m (bilinear between its grid points).
    pub fn at(&self, x: f64, y: f64) -> f64 {
        let (u, v) = ((x - self.origin[0]) / self.step_m, (y - self.origin[1]) / self.step_m);
        let (i, j) = ((u.floor() as usize).min(self.nx - 2), (v.floor() as usize).min(self.ny - 2));
        let (fu, fv) = (u - i as f64, v - j as f64);
        let g = |a: usize, b: usize| self.values[b * self.nx + a];
        (1.0 - fu) * (1.0 - fv) * g(i, j) + fu * (1.0 - fv) * g(i + 1, j) + (1.0 - fu) * fv * g(i, j + 1) + fu * fv * g(i + 1, j + 1)
    }
}

/// The log-normal factor exp(σg − σ²/2) of coefficient of variation `cv` at field value g.
pub fn log_normal_factor(cv: f64, g: f64) -> f64 {
    let s2 = (1.0 + cv * cv).ln();
    (s2.sqrt() * g - 0.5 * s2).exp()
}
