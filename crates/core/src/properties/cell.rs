//! Periodic cells of the two grids: nodes in a rectangle of the lattice's periods, walls that
//! may cross its edge to a neighbouring copy (an image shift), and cell loops for the
//! perturbation's inversion check.

use crate::error::CoreError;
use crate::lattice::LatticeKind;
use std::collections::BTreeMap;

/// One wall of a periodic cell: from node `i` to the copy of node `j` shifted by
/// `shift` periods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeriodicWall {
    /// First node.
    pub i: u32,
    /// Second node.
    pub j: u32,
    /// Periods (x, y) to add to node j's position.
    pub shift: [i32; 2],
    /// In-plane width h of the wall, m.
    pub width_m: f64,
}

/// A rectangle of a lattice, repeated periodically in x and y.
#[derive(Clone, Debug, PartialEq)]
pub struct PeriodicCell {
    /// Grid family.
    pub kind: LatticeKind,
    /// Node x positions, m.
    pub x: Vec<f64>,
    /// Node y positions, m.
    pub y: Vec<f64>,
    /// Walls.
    pub walls: Vec<PeriodicWall>,
    /// Lattice cells as counter-clockwise loops of (node, image shift).
    pub cells: Vec<Vec<(u32, [i32; 2])>>,
    /// The periods (x, y), m.
    pub period_m: [f64; 2],
    /// Nominal spacing: l0 (square) or the wall length L (honeycomb), m.
    pub spacing_m: f64,
}

impl PeriodicCell {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when the cell has no nodes.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Position of node `p` shifted by `shift` periods, m.
    pub fn image(&self, p: u32, shift: [i32; 2]) -> (f64, f64) {
        (self.x[p as usize] + shift[0] as f64 * self.period_m[0], self.y[p as usize] + shift[1] as f64 * self.period_m[1])
    }

    /// The vector of wall `w` from its first node to its second, m.
    pub fn wall_vector(&self, w: &PeriodicWall) -> (f64, f64) {
        let (xj, yj) = self.image(w.j, w.shift);
        (xj - self.x[w.i as usize], yj - self.y[w.i as usize])
    }

    /// Area of the periodic rectangle, m².
    pub fn area_m2(&self) -> f64 {
        self.period_m[0] * self.period_m[1]
    }

    /// Wall material area per cell area: the relative density of a cellular lattice.
    pub fn wall_area_fraction(&self) -> f64 {
        self.walls.iter().map(|w| {
            let (dx, dy) = self.wall_vector(w);
            dx.hypot(dy) * w.width_m
        }).sum::<f64>() / self.area_m2()
    }

    /// The same cell with new node positions, checked as [`crate::Grid::with_positions`]:
    /// no wall shorter than 0.25 of the spacing, no cell inverted.
    pub fn with_positions(&self, x: Vec<f64>, y: Vec<f64>) -> Result<PeriodicCell, CoreError> {
        let mut c = self.clone();
        c.x = x;
        c.y = y;
        for (k, w) in c.walls.iter().enumerate() {
            let (dx, dy) = c.wall_vector(w);
            if dx.hypot(dy) < 0.25 * c.spacing_m || !dx.is_finite() || !dy.is_finite() {
                return Err(CoreError::Topology(format!("wall {k} is {:.3} of the spacing long, below the 0.25 limit", dx.hypot(dy) / c.spacing_m)));
            }
        }
        for (k, lp) in c.cells.iter().enumerate() {
            let pts: Vec<(f64, f64)> = lp.iter().map(|&(p, s)| c.image(p, s)).collect();
            let n = pts.len();
            let convex = (0..n).all(|a| {
                let (p, q, r) = (pts[a], pts[(a + 1) % n], pts[(a + 2) % n]);
                (q.0 - p.0) * (r.1 - q.1) - (q.1 - p.1) * (r.0 - q.0) > 0.0
            });
            if !convex {
                return Err(CoreError::Topology(format!("cell {k} is inverted")));
            }
        }
        Ok(c)
    }
}

/// A periodic square grid of `nx` × `ny` nodes at spacing `l0_m`, every beam l0 wide (a
/// periodic cell has no edges, so no half-width edge beams).
pub fn square_cell(nx: usize, ny: usize, l0_m: f64) -> Result<PeriodicCell, CoreError> {
    if nx < 2 || ny < 2 {
        return Err(CoreError::Invalid(format!("a periodic square cell needs at least 2 × 2 nodes, not {nx} × {ny}")));
    }
    let id = |a: usize, b: usize| (b * nx + a) as u32;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for b in 0..ny {
        for a in 0..nx {
            x.push(a as f64 * l0_m);
            y.push(b as f64 * l0_m);
        }
    }
    let wrap = |a: usize, n: usize| if a + 1 == n { (0, 1) } else { (a + 1, 0) };
    let mut walls = Vec::new();
    let mut cells = Vec::new();
    for b in 0..ny {
        for a in 0..nx {
            let (ar, sx) = wrap(a, nx);
            let (bu, sy) = wrap(b, ny);
            walls.push(PeriodicWall { i: id(a, b), j: id(ar, b), shift: [sx, 0], width_m: l0_m });
            walls.push(PeriodicWall { i: id(a, b), j: id(a, bu), shift: [0, sy], width_m: l0_m });
            cells.push(vec![(id(a, b), [0, 0]), (id(ar, b), [sx, 0]), (id(ar, bu), [sx, sy]), (id(a, bu), [0, sy])]);
        }
    }
    Ok(PeriodicCell { kind: LatticeKind::Square, x, y, walls, cells, period_m: [nx as f64 * l0_m, ny as f64 * l0_m], spacing_m: l0_m })
}

/// The walls of periodic cell loops, each once in the order first met: an edge from node i to
/// node j's image is kept as (i, j, shift) with i < j (or, between a node and its own image, the
/// smaller of the two shifts), so the edge's twin in the neighbouring loop is the same wall.
pub fn walls_of_loops(cells: &[Vec<(u32, [i32; 2])>], width_m: f64) -> Vec<PeriodicWall> {
    let mut seen = std::collections::HashSet::new();
    let mut walls = Vec::new();
    for lp in cells {
        for a in 0..lp.len() {
            let ((i, si), (j, sj)) = (lp[a], lp[(a + 1) % lp.len()]);
            let shift = [sj[0] - si[0], sj[1] - si[1]];
            let back = [-shift[0], -shift[1]];
            let (i, j, shift) = if i < j || (i == j && shift <= back) { (i, j, shift) } else { (j, i, back) };
            if (i, shift) != (j, [0, 0]) && seen.insert((i, j, shift)) {
                walls.push(PeriodicWall { i, j, shift, width_m });
            }
        }
    }
    walls
}

/// A periodic triangular grid of `nx` × `ny` nodes (`ny` even, so the odd rows' half-spacing
/// shift repeats) at spacing `l0_m`, every beam (√3/2)·l0 wide (no edges).
pub fn triangular_cell(nx: usize, ny: usize, l0_m: f64) -> Result<PeriodicCell, CoreError> {
    if nx < 2 || ny < 2 || ny % 2 != 0 {
        return Err(CoreError::Invalid(format!("a periodic triangular cell needs at least 2 nodes across and an even number of rows, not {nx} × {ny}")));
    }
    let pitch = crate::lattice::triangular::ROW_PITCH_OVER_L0 * l0_m;
    let width = crate::lattice::triangular::TRIANGULAR_WIDTH_OVER_L0 * l0_m;
    let id = |a: usize, b: usize| (b * nx + a) as u32;
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for b in 0..ny {
        for a in 0..nx {
            x.push((a as f64 + if b % 2 == 1 { 0.5 } else { 0.0 }) * l0_m);
            y.push(b as f64 * pitch);
        }
    }
    // Node (a, b) and its neighbour `da` along the row, `db` rows up: the node and its shift.
    let at = |a: usize, b: usize, da: i64, db: i64| {
        let (ra, rb) = (a as i64 + da, b as i64 + db);
        (id(ra.rem_euclid(nx as i64) as usize, rb.rem_euclid(ny as i64) as usize), [ra.div_euclid(nx as i64) as i32, rb.div_euclid(ny as i64) as i32])
    };
    let (mut walls, mut cells) = (Vec::new(), Vec::new());
    for b in 0..ny {
        for a in 0..nx {
            // The row above: an even row's node a sits below its a − 1 and a, an odd row's below
            // its a and a + 1.
            let (ul, ur) = if b % 2 == 0 { (-1, 0) } else { (0, 1) };
            let here = (id(a, b), [0, 0]);
            let right = at(a, b, 1, 0);
            let (upl, upr) = (at(a, b, ul, 1), at(a, b, ur, 1));
            for (j, shift) in [right, upl, upr] {
                walls.push(PeriodicWall { i: id(a, b), j, shift, width_m: width });
            }
            cells.push(vec![here, right, upr]);
            cells.push(vec![here, upr, upl]);
        }
    }
    Ok(PeriodicCell { kind: LatticeKind::Triangular, x, y, walls, cells, period_m: [nx as f64 * l0_m, ny as f64 * pitch], spacing_m: l0_m })
}

/// A periodic honeycomb of `cells_x` × `rows` hexagons (rows even, so the half-cell shift of
/// odd rows repeats) of wall length `l_m`, oriented as the strip's ([`crate::honeycomb_grid`]:
/// pointy-top, vertical walls, rows along x), walls `wall_width_over_l`·L wide.
pub fn honeycomb_cell(cells_x: usize, rows: usize, l_m: f64, wall_width_over_l: f64) -> Result<PeriodicCell, CoreError> {
    if cells_x < 1 || rows < 2 || rows % 2 != 0 {
        return Err(CoreError::Invalid(format!("a periodic honeycomb needs at least 1 cell across and an even number of rows, not {cells_x} × {rows}")));
    }
    // The strip's integer lattice: x in units of √3·L/2, y in units of L/2.
    const OFF: [(i64, i64); 6] = [(1, -1), (1, 1), (0, 2), (-1, 1), (-1, -1), (0, -2)];
    let (px, py) = (2 * cells_x as i64, 3 * rows as i64);
    let wrap = |kx: i64, ky: i64| ((kx.rem_euclid(px), ky.rem_euclid(py)), [kx.div_euclid(px) as i32, ky.div_euclid(py) as i32]);
    let mut keys: BTreeMap<(i64, i64), u32> = BTreeMap::new();
    let mut raw_cells = Vec::new();
    for r in 0..rows {
        for c in 0..cells_x {
            let cx = 2 * c as i64 + 1 + (r % 2) as i64;
            let cy = 3 * r as i64 + 2;
            let lp: Vec<((i64, i64), [i32; 2])> = OFF.iter().map(|&(dx, dy)| wrap(cx + dx, cy + dy)).collect();
            for &(k, _) in &lp {
                keys.insert((k.1, k.0), 0);
            }
            raw_cells.push(lp);
        }
    }
    for (n, v) in keys.values_mut().enumerate() {
        *v = n as u32;
    }
    let (sx, sy) = (3f64.sqrt() * l_m / 2.0, l_m / 2.0);
    let x = keys.keys().map(|&(_, kx)| kx as f64 * sx).collect();
    let y = keys.keys().map(|&(ky, _)| ky as f64 * sy).collect();
    let node = |k: (i64, i64)| keys[&(k.1, k.0)];
    let cells: Vec<Vec<(u32, [i32; 2])>> = raw_cells.iter().map(|lp| lp.iter().map(|&(k, s)| (node(k), s)).collect()).collect();
    let walls = walls_of_loops(&cells, wall_width_over_l * l_m);
    Ok(PeriodicCell {
        kind: LatticeKind::Honeycomb,
        x,
        y,
        walls,
        cells,
        period_m: [px as f64 * sx, py as f64 * sy],
        spacing_m: l_m,
    })
}
