//! The honeycomb (cellular) grid: regular pointy-top hexagons with wall length L, so rows of
//! cells run along x with pitch √3·L and a horizontal crack through a row cuts one vertical
//! wall per cell. Odd rows are shifted by half a cell.

use super::{cut_pre_crack, Grid, LatticeKind, Wall};
use crate::error::CoreError;
use std::collections::BTreeMap;

/// Honeycomb of `cells_x` cells per row across `width_m` (L = w/(cells_x·√3)), the odd number of
/// rows that best fills `height_m`, walls of width `wall_width_over_l`·L, and a pre-crack of
/// `crack_cells` vertical walls cut along the middle row from the left edge (a0 = n·√3·L).
pub fn honeycomb_grid(
    cells_x: usize,
    width_m: f64,
    height_m: f64,
    crack_cells: usize,
    wall_width_over_l: f64,
) -> Result<Grid, CoreError> {
    if cells_x < 2 {
        return Err(CoreError::Invalid(format!("nx = {cells_x}: a honeycomb needs at least 2 cells across")));
    }
    let l = width_m / (cells_x as f64 * 3f64.sqrt());
    // Height of n rows is (1.5 n + 0.5) L; pick the odd n nearest.
    let exact = (height_m / l - 0.5) / 1.5;
    let rows = ((2.0 * ((exact - 1.0) / 2.0).round() + 1.0).max(3.0)) as usize;
    // Integer lattice: x in units of √3·L/2, y in units of L/2.
    let mut keys: BTreeMap<(i64, i64), u32> = BTreeMap::new();
    let mut cells_keys: Vec<[(i64, i64); 6]> = Vec::new();
    const OFF: [(i64, i64); 6] = [(1, -1), (1, 1), (0, 2), (-1, 1), (-1, -1), (0, -2)]; // CCW from lower right
    for r in 0..rows {
        for c in 0..cells_x {
            let cx = 2 * c as i64 + 1 + (r % 2) as i64;
            let cy = 3 * r as i64 + 2;
            let mut cell = [(0, 0); 6];
            for (k, (dx, dy)) in OFF.iter().enumerate() {
                let key = (cy + dy, cx + dx); // sort by y, then x
                cell[k] = key;
                keys.insert(key, 0);
            }
            cells_keys.push(cell);
        }
    }
    for (n, v) in keys.values_mut().enumerate() {
        *v = n as u32;
    }
    let sx = 3f64.sqrt() * l / 2.0;
    let sy = l / 2.0;
    let (mut x, mut y) = (Vec::with_capacity(keys.len()), Vec::with_capacity(keys.len()));
    for &(ky, kx) in keys.keys() {
        x.push(kx as f64 * sx);
        y.push(ky as f64 * sy);
    }
    let mid_row = rows / 2;
    let crack_y_key = 3 * mid_row as i64 + 2;
    let mut seen = BTreeMap::new();
    let mut walls = Vec::new();
    let mut cell_start = vec![0u32];
    let mut cell_nodes = Vec::new();
    for cell in &cells_keys {
        for k in 0..6 {
            let (a, b) = (cell[k], cell[(k + 1) % 6]);
            let (ia, ib) = (keys[&a], keys[&b]);
            let key = (ia.min(ib), ia.max(ib));
            if seen.insert(key, ()).is_none() {
                let crosses = a.1 == b.1 && (a.0 - crack_y_key) * (b.0 - crack_y_key) < 0;
                walls.push(Wall {
                    i: key.0,
                    j: key.1,
                    width_m: wall_width_over_l * l,
                    cut: false,
                    crosses_crack_line: crosses,
                });
            }
            cell_nodes.push(ia);
        }
        cell_start.push(cell_nodes.len() as u32);
    }
    let ymin = y.iter().cloned().fold(f64::INFINITY, f64::min);
    let ymax = y.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let tol = 1e-9 * l;
    let bottom_edge = y.iter().map(|&v| v < ymin + tol).collect();
    let top_edge = y.iter().map(|&v| v > ymax - tol).collect();
    let xmax = x.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mut grid = Grid {
        kind: LatticeKind::Honeycomb,
        x,
        y,
        walls,
        cell_start,
        cell_nodes,
        bottom_edge,
        top_edge,
        spacing_m: l,
        crack_y_m: crack_y_key as f64 * sy,
        height_m: ymax - ymin,
        width_m: xmax,
        tip0_x_m: 0.0,
        a0_m: 0.0,
        cut_walls: 0,
    };
    cut_pre_crack(&mut grid, crack_cells, super::pre_crack_length_m(LatticeKind::Honeycomb, crack_cells, l))?;
    Ok(grid)
}
