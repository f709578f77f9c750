//! The rectangular (continuum) grid of the strip: particles at grid intersections, bonds
//! along grid lines, the crack line midway between two rows.

use super::{cut_pre_crack, Grid, LatticeKind, Wall};
use crate::error::CoreError;

/// Square grid of `nx` particles across `width_m`, rows filling `height_m` (2h): the number of
/// row spacings is the odd integer nearest 2h/l0, so the crack line lies between two rows.
/// `crack_spacings` bonds across the crack line are cut from the left edge.
/// `edge_half_width`: bonds along an edge of the grid get h = l0/2 (the strip they stand for).
pub fn square_grid(
    nx: usize,
    width_m: f64,
    height_m: f64,
    crack_spacings: usize,
    edge_half_width: bool,
) -> Result<Grid, CoreError> {
    if nx < 3 {
        return Err(CoreError::Invalid(format!("nx = {nx}: a square grid needs at least 3 particles across")));
    }
    let l0 = width_m / (nx - 1) as f64;
    let ratio = height_m / l0;
    // Odd integer nearest 2h/l0.
    let mut rows = (2.0 * ((ratio - 1.0) / 2.0).round() + 1.0).max(1.0) as usize;
    if rows < 3 {
        rows = 3;
    }
    let ny = rows + 1;
    let n = nx * ny;
    let mut x = Vec::with_capacity(n);
    let mut y = Vec::with_capacity(n);
    for r in 0..ny {
        for c in 0..nx {
            x.push(c as f64 * l0);
            y.push(r as f64 * l0);
        }
    }
    let id = |r: usize, c: usize| (r * nx + c) as u32;
    let crack_y = 0.5 * rows as f64 * l0;
    let mid_row = rows / 2; // crack between mid_row and mid_row + 1
    let mut walls = Vec::with_capacity(2 * n);
    for r in 0..ny {
        for c in 0..nx {
            if c + 1 < nx {
                let edge = r == 0 || r + 1 == ny;
                walls.push(Wall {
                    i: id(r, c),
                    j: id(r, c + 1),
                    width_m: if edge && edge_half_width { 0.5 * l0 } else { l0 },
                    cut: false,
                    crosses_crack_line: false,
                });
            }
            if r + 1 < ny {
                let edge = c == 0 || c + 1 == nx;
                walls.push(Wall {
                    i: id(r, c),
                    j: id(r + 1, c),
                    width_m: if edge && edge_half_width { 0.5 * l0 } else { l0 },
                    cut: false,
                    crosses_crack_line: r == mid_row,
                });
            }
        }
    }
    let mut cell_start = vec![0u32];
    let mut cell_nodes = Vec::with_capacity(4 * (nx - 1) * rows);
    for r in 0..rows {
        for c in 0..nx - 1 {
            cell_nodes.extend_from_slice(&[id(r, c), id(r, c + 1), id(r + 1, c + 1), id(r + 1, c)]);
            cell_start.push(cell_nodes.len() as u32);
        }
    }
    let bottom_edge = (0..n).map(|p| p / nx == 0).collect();
    let top_edge = (0..n).map(|p| p / nx == ny - 1).collect();
    let mut grid = Grid {
        kind: LatticeKind::Square,
        x,
        y,
        walls,
        cell_start,
        cell_nodes,
        bottom_edge,
        top_edge,
        spacing_m: l0,
        crack_y_m: crack_y,
        height_m: rows as f64 * l0,
        width_m: (nx - 1) as f64 * l0,
        tip0_x_m: 0.0,
        a0_m: 0.0,
        cut_walls: 0,
    };
    cut_pre_crack(&mut grid, crack_spacings, super::pre_crack_length_m(LatticeKind::Square, crack_spacings, l0))?;
    Ok(grid)
}
