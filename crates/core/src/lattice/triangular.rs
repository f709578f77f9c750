//! The triangular (continuum) grid: particles in rows l0 apart along x, rows (√3/2)·l0 apart,
//! odd rows shifted by l0/2, each joined to its six neighbours — the isotropic lattice (its
//! moduli are the same in every direction, which the square grid's are not).
//!
//! Every beam is (√3/2)·l0 wide, the width at which axial springs alone would give the material's
//! E (and ν = 1/3). The model's beams also resist shear (GA) and bending, which a uniform shear
//! of the lattice engages, so the lattice measures E* = 1.227·E, ν* = 0.182 (`brittle
//! properties`); with six-fold symmetry it is isotropic all the same (G12 = E*/(2(1 + ν*)),
//! tested on its periodic cell), which the square grid (ν = 0, G12 = E/5.2) is not. The beams
//! along the top and bottom rows are half as wide (the strip of material they stand for), as the
//! square grid's edge beams are.

use super::{Grid, LatticeKind, Wall};
use crate::error::CoreError;

/// Beam width over l0: the width at which axial springs alone would hold the material's E.
pub const TRIANGULAR_WIDTH_OVER_L0: f64 = 0.866_025_403_784_438_6;

/// The row pitch over l0, √3/2.
pub const ROW_PITCH_OVER_L0: f64 = 0.866_025_403_784_438_6;

/// `nx` particles across `width_m` (l0 = w/(nx − 1); odd rows, shifted by l0/2, one fewer),
/// the rows that best fill `height_m`, no pre-crack.
pub fn triangular_grid(nx: usize, width_m: f64, height_m: f64) -> Result<Grid, CoreError> {
    if nx < 3 {
        return Err(CoreError::Invalid(format!("nx = {nx}: a triangular grid needs at least 3 particles across")));
    }
    let l0 = width_m / (nx - 1) as f64;
    let pitch = ROW_PITCH_OVER_L0 * l0;
    let ny = ((height_m / pitch).round() as usize).max(2) + 1;
    // Row r has nx particles when even, nx − 1 when odd (shifted half a spacing).
    let count = |r: usize| if r % 2 == 0 { nx } else { nx - 1 };
    let mut start = vec![0usize; ny + 1];
    for r in 0..ny {
        start[r + 1] = start[r] + count(r);
    }
    let (mut x, mut y) = (Vec::with_capacity(start[ny]), Vec::with_capacity(start[ny]));
    for r in 0..ny {
        let shift = if r % 2 == 1 { 0.5 * l0 } else { 0.0 };
        for c in 0..count(r) {
            x.push(shift + c as f64 * l0);
            y.push(r as f64 * pitch);
        }
    }
    let id = |r: usize, c: usize| (start[r] + c) as u32;
    let width = TRIANGULAR_WIDTH_OVER_L0 * l0;
    let wall = |i: u32, j: u32, w: f64| Wall { i, j, width_m: w, cut: false, crosses_crack_line: false };
    let (mut walls, mut cell_start, mut cell_nodes) = (Vec::new(), vec![0u32], Vec::new());
    let mut tri = |a: u32, b: u32, c: u32| {
        cell_nodes.extend([a, b, c]);
        cell_start.push(cell_nodes.len() as u32);
    };
    for r in 0..ny {
        for c in 0..count(r) {
            if c + 1 < count(r) {
                let edge = r == 0 || r + 1 == ny;
                walls.push(wall(id(r, c), id(r, c + 1), if edge { 0.5 * width } else { width }));
            }
            if r + 1 == ny {
                continue;
            }
            // The row above: an even row's particle c sits below the gap between its c − 1
            // and c; an odd row's below the gap between c and c + 1.
            let (left, right) = if r % 2 == 0 { (c.checked_sub(1), (c < count(r + 1)).then_some(c)) } else { (Some(c), Some(c + 1)) };
            for up in [left, right].into_iter().flatten() {
                walls.push(wall(id(r, c), id(r + 1, up), width));
            }
            // Triangles with their base on this row (counter-clockwise): up-pointing between c
            // and c + 1, down-pointing between the row above's neighbours.
            if c + 1 < count(r) {
                let apex = if r % 2 == 0 { c } else { c + 1 };
                tri(id(r, c), id(r, c + 1), id(r + 1, apex));
            }
            if let (Some(l), Some(rr)) = (left, right) {
                tri(id(r, c), id(r + 1, rr), id(r + 1, l));
            }
        }
    }
    let ymax = (ny - 1) as f64 * pitch;
    let tol = 1e-9 * l0;
    let xmax = x.iter().copied().fold(0.0, f64::max);
    Ok(Grid {
        kind: LatticeKind::Triangular,
        bottom_edge: y.iter().map(|&v| v < tol).collect(),
        top_edge: y.iter().map(|&v| v > ymax - tol).collect(),
        x,
        y,
        walls,
        cell_start,
        cell_nodes,
        spacing_m: l0,
        crack_y_m: f64::NAN,
        height_m: ymax,
        width_m: xmax,
        tip0_x_m: f64::NAN,
        a0_m: 0.0,
        cut_walls: 0,
    })
}

/// The triangular strip of [`triangular_grid`] with its crack line midway between the two middle
/// rows and a pre-crack cutting the first `crack_walls` diagonals across it from the left (two a
/// spacing: a0 = crack_walls·l0/2).
pub fn triangular_strip(nx: usize, width_m: f64, height_m: f64, crack_walls: usize) -> Result<Grid, CoreError> {
    let mut g = triangular_grid(nx, width_m, height_m)?;
    let rows = ((g.height_m / (ROW_PITCH_OVER_L0 * g.spacing_m)).round() as usize).max(1);
    g.crack_y_m = (0.5 * rows as f64).floor().max(0.5) * ROW_PITCH_OVER_L0 * g.spacing_m + 0.5 * ROW_PITCH_OVER_L0 * g.spacing_m;
    if rows % 2 == 0 {
        g.crack_y_m -= 0.5 * ROW_PITCH_OVER_L0 * g.spacing_m;
    }
    let cy = g.crack_y_m;
    for k in 0..g.walls.len() {
        let (i, j) = (g.walls[k].i as usize, g.walls[k].j as usize);
        g.walls[k].crosses_crack_line = (g.y[i] - cy) * (g.y[j] - cy) < 0.0;
    }
    let a0 = super::pre_crack_length_m(LatticeKind::Triangular, crack_walls, g.spacing_m);
    super::cut_pre_crack(&mut g, crack_walls, a0)?;
    Ok(g)
}
