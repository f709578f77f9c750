//! `[disorder]`: scatter drawn on a specimen's lattice after its topology — wall thickness,
//! missing walls, strength — each kind from its own stream (a jump of the table's seed, so
//! adding one kind never changes another's draws).
//!
//! Missing walls keep the specimen one piece by construction: a random spanning tree of the
//! walls (Kruskal's over the walls in a random order) is protected and the walls removed are
//! drawn from the rest, so at most E − V + 1 of E walls can go (about a third of a honeycomb's,
//! half of a square grid's).

use super::model::DisorderDef;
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
    if let Some(f) = d.missing_walls.filter(|&f| f > 0.0) {
        remove_walls(grid, f, &mut stream(d.seed, MISSING_STREAM))?;
    }
    Ok(())
}

fn remove_walls(grid: &mut Grid, fraction: f64, r: &mut Xoshiro256PlusPlus) -> Result<(), CoreError> {
    let n = grid.len();
    let mut order: Vec<usize> = (0..grid.walls.len()).collect();
    order.shuffle(r);
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(parent: &mut [usize], mut p: usize) -> usize {
        while parent[p] != p {
            parent[p] = parent[parent[p]];
            p = parent[p];
        }
        p
    }
    let mut tree = vec![false; grid.walls.len()];
    for &k in &order {
        let (a, b) = (root(&mut parent, grid.walls[k].i as usize), root(&mut parent, grid.walls[k].j as usize));
        if a != b {
            parent[a.max(b)] = a.min(b);
            tree[k] = true;
        }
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

/// Each lattice bond's factor on Ψ0 (all 1 without a Weibull modulus): Weibull of modulus m and
/// mean 1, its scale × (l/l̄)^(−1/m) with length scaling.
pub fn strength_factors(d: &DisorderDef, bond_lengths_m: &[f64]) -> Result<Vec<f64>, CoreError> {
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
