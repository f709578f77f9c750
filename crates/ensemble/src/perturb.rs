//! Seeded random perturbation of grid nodes (paper section 5).
//!
//! Every node moves by a vector drawn uniformly from a disc of radius R = 1.5·r̃Δ, so the
//! expected magnitude is r̃Δ; nodes on the top and bottom edges move only along them. A draw that would
//! invert a cell or make a wall shorter than 0.25·l0 is rejected whole and drawn again from the
//! same stream (counted); a level that keeps failing is refused, never silently reduced.
//! The stream depends only on the realisation key, never on threads or other runs.

use brittle_core::properties::PeriodicCell;
use brittle_core::{Grid, LatticeKind};
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

/// Identity of one realisation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RealisationKey {
    /// The study seed.
    pub study_seed: u64,
    /// Lattice family.
    pub kind: LatticeKind,
    /// Perturbation level r̃Δ/l0.
    pub level: f64,
    /// Realisation index.
    pub index: u32,
}

impl RealisationKey {
    /// The 64-bit seed of this key's stream (SplitMix64 finalizer over the fields).
    pub fn seed(&self) -> u64 {
        let mix = |mut z: u64| {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        };
        let kind = match self.kind {
            LatticeKind::Square => 1u64,
            LatticeKind::Honeycomb => 2u64,
            LatticeKind::Voronoi => 3u64,
            LatticeKind::Triangular => 4u64,
            LatticeKind::File => 5u64,
        };
        let mut h = mix(self.study_seed);
        h = mix(h ^ kind);
        h = mix(h ^ self.level.to_bits());
        mix(h ^ self.index as u64)
    }
}

/// A perturbed grid with what it cost to draw.
#[derive(Clone, Debug)]
pub struct Perturbed {
    /// The grid.
    pub grid: Grid,
    /// Realised mean |Δ| over all nodes, in spacings.
    pub mean_displacement: f64,
    /// Whole-grid draws rejected for breaking the topology.
    pub rejected_draws: u32,
}

/// Draws allowed before a level is refused.
pub const MAX_DRAWS: u32 = 50;

/// Perturb `grid` at `level` (r̃Δ in units of the grid spacing) for `key`.
pub fn perturb(grid: &Grid, level: f64, key: &RealisationKey) -> Result<Perturbed, String> {
    if !(level.is_finite() && level >= 0.0) {
        return Err(format!("perturbation level {level} must be a finite number >= 0"));
    }
    if level == 0.0 {
        return Ok(Perturbed { grid: grid.clone(), mean_displacement: 0.0, rejected_draws: 0 });
    }
    let r_max = 1.5 * level * grid.spacing_m;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(key.seed());
    let mut last_reason = String::new();
    for draw in 0..MAX_DRAWS {
        let mut x = grid.x.clone();
        let mut y = grid.y.clone();
        let mut sum = 0.0;
        for p in 0..grid.len() {
            let (r, dx, dy) = disc_draw(&mut rng, r_max);
            if grid.bottom_edge[p] || grid.top_edge[p] {
                x[p] += dx;
                sum += dx.abs();
            } else {
                x[p] += dx;
                y[p] += dy;
                sum += r;
            }
        }
        match grid.with_positions(x, y) {
            Ok(g) => {
                return Ok(Perturbed { grid: g, mean_displacement: sum / grid.len() as f64 / grid.spacing_m, rejected_draws: draw })
            }
            Err(e) => last_reason = e.to_string(),
        }
    }
    Err(format!(
        "perturbation level {level} cannot keep the topology: {MAX_DRAWS} draws rejected (last: {last_reason})"
    ))
}

/// One draw uniform in the disc of radius `r_max`: (radius, dx, dy). The radius goes as √u so
/// the density is uniform over the area.
fn disc_draw(rng: &mut Xoshiro256PlusPlus, r_max: f64) -> (f64, f64, f64) {
    let r = r_max * rng.random::<f64>().sqrt();
    let a = std::f64::consts::TAU * rng.random::<f64>();
    (r, r * a.cos(), r * a.sin())
}

/// Perturb a periodic cell as [`perturb`] does a grid: every node by a draw uniform in the disc
/// of radius 1.5·r̃Δ (a periodic cell has no edges, so every node moves in both directions),
/// rejected whole and redrawn while a wall gets shorter than 0.25 of the spacing or a cell
/// inverts. Returns the cell and the realised mean |Δ| in spacings.
pub fn perturb_cell(cell: &PeriodicCell, level: f64, key: &RealisationKey) -> Result<(PeriodicCell, f64), String> {
    if !(level.is_finite() && level >= 0.0) {
        return Err(format!("perturbation level {level} must be a finite number >= 0"));
    }
    if level == 0.0 {
        return Ok((cell.clone(), 0.0));
    }
    let r_max = 1.5 * level * cell.spacing_m;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(key.seed());
    let mut last_reason = String::new();
    for _ in 0..MAX_DRAWS {
        let (mut x, mut y, mut sum) = (cell.x.clone(), cell.y.clone(), 0.0);
        for p in 0..cell.len() {
            let (r, dx, dy) = disc_draw(&mut rng, r_max);
            x[p] += dx;
            y[p] += dy;
            sum += r;
        }
        match cell.with_positions(x, y) {
            Ok(c) => return Ok((c, sum / cell.len() as f64 / cell.spacing_m)),
            Err(e) => last_reason = e.to_string(),
        }
    }
    Err(format!("perturbation level {level} cannot keep the topology: {MAX_DRAWS} draws rejected (last: {last_reason})"))
}
