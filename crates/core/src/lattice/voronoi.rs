//! Voronoi foams: the cells of seeded points, clipped to a rectangle, as a [`Grid`] of walls
//! that meet three at a junction — the irregular cellular solid of the beam-network literature.
//!
//! The seeds come from one seeded stream ([`SeedRule`]): a Poisson field, a hard-core field of
//! regularity δ (the closest two seeds at least δ times the hexagonal packing's distance; 0 is
//! Poisson, 1 the regular honeycomb) or a hexagonal seed lattice jittered by α. The
//! tessellation is `voronoice`'s (Delaunay by `delaunator`); this module only turns its cells
//! into nodes, walls and cell loops: vertices shared by neighbouring cells become one node,
//! walls shorter than a fraction of the honeycomb's wall length are merged into one junction,
//! and the edges lying on the rectangle are not walls (a foam cut from a block has open cells at
//! its sides, as the strip's honeycomb does) unless the foam has a skin. Nodes are numbered row band by row band, x within
//! a band, so the kernel's tiles and the sparse solver see a banded graph.
//!
//! The hard-core field is made the way hard disks are equilibrated: from the hexagonal seed
//! lattice (every pair at the packing distance d0), [`HARD_CORE_SWEEPS`] sweeps of random moves,
//! each kept only when no seed comes closer than δ·d0 to another. At δ = 0 every move is kept and
//! the field forgets the lattice; near 1 it cannot leave it. Random sequential addition, the
//! other common recipe, jams at δ ≈ 0.77 and cannot give the δ = 0.9 foams.

use super::{Grid, LatticeKind, Wall};
use crate::error::CoreError;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use petgraph::unionfind::UnionFind;
use std::collections::HashMap;
use voronoice::{BoundingBox, ClipBehavior, Point, VoronoiBuilder};

/// Sweeps of the hard-core field's random moves (each seed tried once a sweep).
pub const HARD_CORE_SWEEPS: usize = 100;
/// A hard-core move's largest step along x and y, in units of the packing distance d0.
pub const HARD_CORE_STEP: f64 = 0.5;
/// Walls shorter than this fraction of the honeycomb wall length L are merged by default: the
/// topology check's floor for every lattice ([`Grid::check_topology`]).
pub const DEFAULT_MERGE_BELOW: f64 = 0.25;
/// Cells above this many are refused (memory, and the time to tessellate).
pub const MAX_CELLS: usize = 2_000_000;

/// How the seeds are drawn.
#[derive(Clone, Debug, PartialEq)]
pub enum SeedRule {
    /// Independent uniform seeds.
    Poisson,
    /// Hard-core seeds of regularity δ ∈ [0, 1].
    HardCore { regularity: f64 },
    /// The hexagonal seed lattice, each seed moved uniformly within α·d0 of its place.
    Jittered { amplitude: f64 },
    /// The user's own seeds (x, y in metres, in the foam's box: its lower-left corner at the
    /// origin), as a file gives them: nothing is drawn, and the seeds set the cell size.
    Given(Vec<[f64; 2]>),
}

/// The honeycomb wall length L whose cells have the mean area of `n` seeds' cells in a
/// `w` × `h` box (a hexagon of wall L has area (3√3/2)·L²).
pub fn wall_length_of_seeds(n: usize, w: f64, h: f64) -> f64 {
    (2.0 * w * h / (3.0 * 3f64.sqrt() * n as f64)).sqrt()
}

/// A Voronoi foam's description.
#[derive(Clone, Debug, PartialEq)]
pub struct VoronoiSpec {
    /// The seeds' rule.
    pub seeds: SeedRule,
    /// The stream's seed.
    pub seed: u64,
    /// Lloyd relaxation steps after the seeds are drawn (each moves every seed to its cell's
    /// centroid: more regular cells).
    pub lloyd_steps: usize,
    /// Cells elongated along y by this factor (an affine stretch of the tessellation, wood's
    /// grain along y when > 1); 1 for none.
    pub stretch_y: f64,
    /// Walls shorter than this fraction of L are merged ([`DEFAULT_MERGE_BELOW`]).
    pub merge_below: f64,
    /// The cells' edges on the rectangle are walls too: a skin of the walls' width around the
    /// foam (a core bonded to its face sheets), so no wall ends free at a side and a pre-crack
    /// from a side never cuts a dangling wall off. Without it the cells at the sides are open,
    /// as in a block cut from a larger foam.
    pub skin: bool,
}

/// The foam of cells of mean area (3√3/2)·L² (the regular honeycomb's of wall length
/// `wall_length_m`) filling `[0, width_m] × [0, height_m]`, walls `wall_width_m` wide.
pub fn voronoi_grid(spec: &VoronoiSpec, width_m: f64, height_m: f64, wall_length_m: f64, wall_width_m: f64) -> Result<Grid, CoreError> {
    let l = wall_length_m;
    let stretch = spec.stretch_y;
    if !(stretch.is_finite() && stretch > 0.0) {
        return Err(CoreError::bad("lattice.stretch_y", format!("{stretch} must be positive")));
    }
    if !(spec.merge_below >= 0.0 && spec.merge_below < 1.0) {
        return Err(CoreError::bad("lattice.merge_below", format!("{} must lie in [0, 1)", spec.merge_below)));
    }
    // The tessellation is made in the unstretched frame, where the cells are round on average.
    let h0 = height_m / stretch;
    let (cols, rows) = ((width_m / (3f64.sqrt() * l)).round().max(1.0) as usize, (h0 / (1.5 * l)).round().max(1.0) as usize);
    if cols * rows > MAX_CELLS {
        return Err(CoreError::bad("lattice", format!("{} cells: at most {MAX_CELLS}", cols * rows)));
    }
    let sites = match &spec.seeds {
        SeedRule::Given(given) => given_sites(given, width_m, height_m, stretch)?,
        rule => draw_sites(rule, &mut Xoshiro256PlusPlus::seed_from_u64(spec.seed), cols, rows, width_m, h0, false)?,
    };
    let v = VoronoiBuilder::default()
        .set_sites(sites)
        .set_bounding_box(BoundingBox::new(Point { x: 0.5 * width_m, y: 0.5 * h0 }, width_m, h0))
        .set_clip_behavior(ClipBehavior::Clip)
        .set_lloyd_relaxation_iterations(spec.lloyd_steps)
        .build()
        .ok_or_else(|| CoreError::bad("lattice", "the seeds could not be tessellated (fewer than 3, or all on one line)".to_string()))?;
    // The tessellation lists each cell's corners clockwise; the grid's loops run counter-clockwise.
    let loops: Vec<Vec<(f64, f64)>> = v
        .iter_cells()
        .map(|c| {
            let mut lp: Vec<(f64, f64)> = c.iter_vertices().map(|p| (p.x, p.y * stretch)).collect();
            lp.reverse();
            lp
        })
        .collect();
    network(&loops, width_m, height_m, l, wall_width_m, spec.merge_below, spec.skin)
}

/// The user's seeds in the tessellation's unstretched frame, each checked to lie in the box
/// (on its edge allowed).
fn given_sites(given: &[[f64; 2]], w: f64, h: f64, stretch: f64) -> Result<Vec<Point>, CoreError> {
    if given.len() < 3 {
        return Err(CoreError::bad("lattice.voronoi.seeds_file", format!("{} seed(s): a Voronoi foam needs at least 3", given.len())));
    }
    given
        .iter()
        .map(|&[x, y]| {
            if !((0.0..=w).contains(&x) && (0.0..=h).contains(&y)) {
                return Err(CoreError::bad("lattice.voronoi.seeds_file", format!("the seed at ({x}, {y}) m lies outside the domain's bounding box")));
            }
            Ok(Point { x, y: y / stretch })
        })
        .collect()
}

/// The hexagonal seed lattice: `rows` rows of `cols` seeds, odd rows shifted half a pitch.
fn hexagonal_sites(cols: usize, rows: usize, w: f64, h: f64) -> Vec<Point> {
    let (px, py) = (w / cols as f64, h / rows as f64);
    let mut s = Vec::with_capacity(cols * rows);
    for r in 0..rows {
        for c in 0..cols {
            let shift = if r % 2 == 1 { 0.5 } else { 0.0 };
            s.push(Point { x: (c as f64 + 0.25 + shift) * px, y: (r as f64 + 0.5) * py });
        }
    }
    s
}

/// The seeds of `cols` × `rows` cells in `w` × `h`; `periodic`: the box repeats (a seed moved
/// out of it comes back on the other side, distances are to the nearest image).
pub(crate) fn draw_sites(rule: &SeedRule, rng: &mut Xoshiro256PlusPlus, cols: usize, rows: usize, w: f64, h: f64, periodic: bool) -> Result<Vec<Point>, CoreError> {
    let n = cols * rows;
    if n < 3 {
        return Err(CoreError::bad("lattice", format!("{n} cells: a Voronoi foam needs at least 3 seeds")));
    }
    // The hexagonal packing's nearest-seed distance at this density.
    let d0 = (2.0 * w * h / (3f64.sqrt() * n as f64)).sqrt();
    match *rule {
        SeedRule::Given(_) => Err(CoreError::bad("lattice.voronoi.seeds", "seeds from a file are not drawn")),
        SeedRule::Poisson => Ok((0..n).map(|_| Point { x: rng.random::<f64>() * w, y: rng.random::<f64>() * h }).collect()),
        SeedRule::Jittered { amplitude } => {
            if !(0.0..=1.0).contains(&amplitude) {
                return Err(CoreError::bad("lattice.jitter", format!("{amplitude} must lie in [0, 1]")));
            }
            let mut s = hexagonal_sites(cols, rows, w, h);
            for p in &mut s {
                loop {
                    let (dx, dy) = (2.0 * rng.random::<f64>() - 1.0, 2.0 * rng.random::<f64>() - 1.0);
                    let (x, y) = (p.x + amplitude * d0 * dx, p.y + amplitude * d0 * dy);
                    if dx * dx + dy * dy <= 1.0 && (periodic || ((0.0..=w).contains(&x) && (0.0..=h).contains(&y))) {
                        (p.x, p.y) = if periodic { (x.rem_euclid(w), y.rem_euclid(h)) } else { (x, y) };
                        break;
                    }
                }
            }
            Ok(s)
        }
        SeedRule::HardCore { regularity } => {
            if !(0.0..=1.0).contains(&regularity) {
                return Err(CoreError::bad("lattice.regularity", format!("{regularity} must lie in [0, 1]")));
            }
            Ok(hard_core(rng, hexagonal_sites(cols, rows, w, h), regularity * d0, HARD_CORE_STEP * d0, w, h, periodic))
        }
    }
}

/// Random moves of hard disks of diameter `core_m`, seeds kept inside the box; a bucket grid
/// of `core_m`-or-more-sized cells finds the neighbours.
fn hard_core(rng: &mut Xoshiro256PlusPlus, mut s: Vec<Point>, core_m: f64, step_m: f64, w: f64, h: f64, periodic: bool) -> Vec<Point> {
    // Buckets at least a core wide (whole buckets across a periodic box, so the wrap-around
    // neighbours are the next bucket over).
    let cell = core_m.max(step_m);
    let (nx, ny) = if periodic { ((w / cell).floor().max(1.0) as usize, (h / cell).floor().max(1.0) as usize) } else { ((w / cell).ceil().max(1.0) as usize, (h / cell).ceil().max(1.0) as usize) };
    let (cw, ch) = if periodic { (w / nx as f64, h / ny as f64) } else { (cell, cell) };
    let bucket = |p: &Point| ((p.x / cw).floor().clamp(0.0, (nx - 1) as f64) as usize, (p.y / ch).floor().clamp(0.0, (ny - 1) as f64) as usize);
    // The separation along one axis, to the nearest image when the box repeats.
    let sep = |d: f64, period: f64| if periodic { d - period * (d / period).round() } else { d };
    // The buckets around one: its neighbours, wrapped when periodic (each once).
    let around = |b: usize, n: usize| -> Vec<usize> {
        let mut v: Vec<usize> = if periodic { [b + n - 1, b, b + 1].iter().map(|&k| k % n).collect() } else { (b.saturating_sub(1)..=(b + 1).min(n - 1)).collect() };
        v.sort_unstable();
        v.dedup();
        v
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    for (k, p) in s.iter().enumerate() {
        let (bx, by) = bucket(p);
        grid[by * nx + bx].push(k as u32);
    }
    let core2 = core_m * core_m;
    for _ in 0..HARD_CORE_SWEEPS {
        for k in 0..s.len() {
            let (dx, dy) = ((2.0 * rng.random::<f64>() - 1.0) * step_m, (2.0 * rng.random::<f64>() - 1.0) * step_m);
            let mut q = Point { x: s[k].x + dx, y: s[k].y + dy };
            if periodic {
                (q.x, q.y) = (q.x.rem_euclid(w), q.y.rem_euclid(h));
            } else if !((0.0..=w).contains(&q.x) && (0.0..=h).contains(&q.y)) {
                continue;
            }
            let (bx, by) = bucket(&q);
            let clear = around(by, ny).into_iter().all(|gy| {
                around(bx, nx).into_iter().all(|gx| {
                    grid[gy * nx + gx].iter().all(|&o| o as usize == k || sep(s[o as usize].x - q.x, w).powi(2) + sep(s[o as usize].y - q.y, h).powi(2) >= core2)
                })
            });
            if clear {
                let (ox, oy) = bucket(&s[k]);
                let from = &mut grid[oy * nx + ox];
                from.retain(|&o| o as usize != k);
                grid[by * nx + bx].push(k as u32);
                s[k] = q;
            }
        }
    }
    s
}

/// Nodes, walls and cells from the cells' corner loops (counter-clockwise, in the stretched
/// frame) on `[0, w] × [0, h]`.
fn network(loops: &[Vec<(f64, f64)>], w: f64, h: f64, l: f64, wall_width_m: f64, merge_below: f64, skin: bool) -> Result<Grid, CoreError> {
    let tol = 1e-9 * l;
    let (mut x, mut y, mut cells) = shared_corners(loops, w, h, tol);
    let on_side = |px: f64, py: f64| [px <= tol, px >= w - tol, py <= tol, py >= h - tol];
    let edge_on_box = |x: &[f64], y: &[f64], a: u32, b: u32| {
        let (sa, sb) = (on_side(x[a as usize], y[a as usize]), on_side(x[b as usize], y[b as usize]));
        (0..4).any(|k| sa[k] && sb[k])
    };
    // With a skin the edges on the box are walls and merge like the others.
    let is_wall = |x: &[f64], y: &[f64], a: u32, b: u32| skin || !edge_on_box(x, y, a, b);
    merge_short_walls(&mut x, &mut y, &mut cells, merge_below * l, &on_side, &is_wall);
    // Walls: every cell edge, once; those on the box only with a skin.
    let mut seen: HashMap<(u32, u32), ()> = HashMap::new();
    let mut pairs = Vec::new();
    for c in &cells {
        for k in 0..c.len() {
            let (a, b) = (c[k], c[(k + 1) % c.len()]);
            if a != b && is_wall(&x, &y, a, b) && seen.insert((a.min(b), a.max(b)), ()).is_none() {
                pairs.push((a.min(b), a.max(b)));
            }
        }
    }
    // Keep the foam: the largest connected piece of walls. Clipping can leave a corner's wall
    // joining two sides on its own (a junction merged onto the box), which is not part of it.
    let piece = largest_piece(x.len(), &pairs);
    pairs.retain(|&(a, _)| piece[a as usize]);
    let new_id = band_order(&x, &y, &pairs, 1.5 * l);
    let grid = renumbered(&x, &y, &pairs, &cells, &new_id, [w, h, l, wall_width_m, tol]);
    grid.check_topology()?;
    Ok(grid)
}

/// The cells' corners as nodes: corners shared by neighbouring cells are one node (the clipped
/// ones are repeated by the tessellation, so positions, not its indices, decide), clamped to the
/// box; each cell a loop of them.
type Corners = (Vec<f64>, Vec<f64>, Vec<Vec<u32>>);
fn shared_corners(loops: &[Vec<(f64, f64)>], w: f64, h: f64, tol: f64) -> Corners {
    let mut index: HashMap<(i64, i64), u32> = HashMap::new();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut cells: Vec<Vec<u32>> = Vec::with_capacity(loops.len());
    for lp in loops {
        let mut c = Vec::with_capacity(lp.len());
        for &(px, py) in lp {
            let key = ((px / tol).round() as i64, (py / tol).round() as i64);
            let id = *index.entry(key).or_insert_with(|| {
                x.push(px.clamp(0.0, w));
                y.push(py.clamp(0.0, h));
                (x.len() - 1) as u32
            });
            if c.last() != Some(&id) && c.first() != Some(&id) {
                c.push(id);
            }
        }
        cells.push(c);
    }
    (x, y, cells)
}

/// Each node's new number (`u32::MAX` for a node with no wall): the nodes that carry a wall,
/// band by band (a band of height `band_m`, a honeycomb row), x within a band.
fn band_order(x: &[f64], y: &[f64], pairs: &[(u32, u32)], band_m: f64) -> Vec<u32> {
    let mut used = vec![false; x.len()];
    for &(a, b) in pairs {
        used[a as usize] = true;
        used[b as usize] = true;
    }
    let mut order: Vec<u32> = (0..x.len() as u32).filter(|&p| used[p as usize]).collect();
    order.sort_by(|&p, &q| {
        let (bp, bq) = ((y[p as usize] / band_m).floor(), (y[q as usize] / band_m).floor());
        bp.total_cmp(&bq).then(x[p as usize].total_cmp(&x[q as usize])).then(y[p as usize].total_cmp(&y[q as usize]))
    });
    let mut new_id = vec![u32::MAX; x.len()];
    for (n, &p) in order.iter().enumerate() {
        new_id[p as usize] = n as u32;
    }
    new_id
}

/// The foam's grid in the new numbering: walls sorted by their ends, cells of three or more kept
/// nodes, the crack line at mid-height.
fn renumbered(x: &[f64], y: &[f64], pairs: &[(u32, u32)], cells: &[Vec<u32>], new_id: &[u32], [w, h, l, wall_width_m, tol]: [f64; 5]) -> Grid {
    let n = new_id.iter().filter(|&&k| k != u32::MAX).count();
    let (mut nx, mut ny) = (vec![0.0; n], vec![0.0; n]);
    for (p, &k) in new_id.iter().enumerate() {
        if k != u32::MAX {
            nx[k as usize] = x[p];
            ny[k as usize] = y[p];
        }
    }
    let crack_y = 0.5 * h;
    let mut walls: Vec<Wall> = pairs
        .iter()
        .map(|&(a, b)| {
            let (i, j) = (new_id[a as usize].min(new_id[b as usize]), new_id[a as usize].max(new_id[b as usize]));
            let crosses = (ny[i as usize] - crack_y) * (ny[j as usize] - crack_y) < 0.0;
            Wall { i, j, width_m: wall_width_m, cut: false, crosses_crack_line: crosses }
        })
        .collect();
    walls.sort_by_key(|w| (w.i, w.j));
    let (mut cell_start, mut cell_nodes) = (vec![0u32], Vec::new());
    for c in cells {
        let kept: Vec<u32> = c.iter().map(|&p| new_id[p as usize]).filter(|&p| p != u32::MAX).collect();
        if kept.len() >= 3 {
            cell_nodes.extend(kept);
            cell_start.push(cell_nodes.len() as u32);
        }
    }
    Grid {
        kind: LatticeKind::Voronoi,
        bottom_edge: ny.iter().map(|&v| v <= tol).collect(),
        top_edge: ny.iter().map(|&v| v >= h - tol).collect(),
        x: nx,
        y: ny,
        walls,
        cell_start,
        cell_nodes,
        spacing_m: l,
        crack_y_m: crack_y,
        height_m: h,
        width_m: w,
        tip0_x_m: 0.0,
        a0_m: 0.0,
        cut_walls: 0,
    }
}

/// Whether the edge between two nodes (positions given) is a wall.
type WallTest<'a> = dyn Fn(&[f64], &[f64], u32, u32) -> bool + 'a;

/// Per node: whether it lies in the connected piece of most walls' nodes.
fn largest_piece(n: usize, pairs: &[(u32, u32)]) -> Vec<bool> {
    let mut sets = UnionFind::<usize>::new(n);
    for &(a, b) in pairs {
        sets.union(a as usize, b as usize);
    }
    let mut size = vec![0usize; n];
    let mut touched = vec![false; n];
    for &(a, b) in pairs {
        touched[a as usize] = true;
        touched[b as usize] = true;
    }
    for p in 0..n {
        if touched[p] {
            size[sets.find_mut(p)] += 1;
        }
    }
    let best = (0..n).max_by_key(|&r| (size[r], std::cmp::Reverse(r))).unwrap_or(0);
    (0..n).map(|p| touched[p] && sets.find_mut(p) == best).collect()
}

/// Merge every wall shorter than `min_m` into one junction (union–find over the short walls,
/// the junction at the mean of the members on the most sides of the box), until none is
/// left; the cells' loops follow.
fn merge_short_walls(
    x: &mut [f64],
    y: &mut [f64],
    cells: &mut [Vec<u32>],
    min_m: f64,
    on_side: &dyn Fn(f64, f64) -> [bool; 4],
    is_wall: &WallTest<'_>,
) {
    for _ in 0..8 {
        let mut sets = UnionFind::<u32>::new(x.len());
        let mut any = false;
        for c in cells.iter() {
            for k in 0..c.len() {
                let (a, b) = (c[k], c[(k + 1) % c.len()]);
                let len = (x[a as usize] - x[b as usize]).hypot(y[a as usize] - y[b as usize]);
                if len < min_m && is_wall(x, y, a, b) && sets.union(a, b) {
                    any = true;
                }
            }
        }
        if !any {
            return;
        }
        let mut groups: HashMap<u32, Vec<u32>> = HashMap::new();
        for p in 0..x.len() as u32 {
            groups.entry(sets.find_mut(p)).or_default().push(p);
        }
        for (r, members) in &groups {
            if members.len() < 2 {
                continue;
            }
            // A corner stays a corner and a side node on its side: the junction goes to the
            // members on the most sides of the box.
            let sides = |p: u32| on_side(x[p as usize], y[p as usize]).iter().filter(|&&s| s).count();
            let most = members.iter().map(|&p| sides(p)).max().unwrap_or(0);
            let pick: Vec<u32> = members.iter().copied().filter(|&p| sides(p) == most).collect();
            let n = pick.len() as f64;
            let (mx, my) = (pick.iter().map(|&p| x[p as usize]).sum::<f64>() / n, pick.iter().map(|&p| y[p as usize]).sum::<f64>() / n);
            x[*r as usize] = mx;
            y[*r as usize] = my;
        }
        for c in cells.iter_mut() {
            let mut merged: Vec<u32> = Vec::with_capacity(c.len());
            for &p in c.iter() {
                let r = sets.find_mut(p);
                if merged.last() != Some(&r) {
                    merged.push(r);
                }
            }
            while merged.len() > 1 && merged.first() == merged.last() {
                merged.pop();
            }
            *c = merged;
        }
    }
}


/// A periodic foam of about `cells_x` × `rows` cells (`rows` even) of the honeycomb of wall
/// length `l_m`, for `brittle properties`: the seeds drawn in the repeating box (hard-core moves
/// wrap around, distances to the nearest image), tessellated with their eight neighbouring
/// copies, and the cells of the middle copy kept, their corners folded into the box. Every wall
/// is kept (the literature's networks; a specimen merges the walls under `merge_below`·L).
pub fn voronoi_cell(spec: &VoronoiSpec, cells_x: usize, rows: usize, l_m: f64, wall_width_m: f64) -> Result<crate::properties::PeriodicCell, CoreError> {
    use crate::properties::PeriodicCell;
    if cells_x < 2 || rows < 2 || rows % 2 != 0 {
        return Err(CoreError::Invalid(format!("a periodic foam needs at least 2 cells across and an even number of rows, not {cells_x} × {rows}")));
    }
    let (w, h) = (cells_x as f64 * 3f64.sqrt() * l_m, rows as f64 * 1.5 * l_m);
    if matches!(spec.seeds, SeedRule::Given(_)) {
        return Err(CoreError::bad("lattice.voronoi.seeds", "a foam of seeds from a file does not repeat: its periodic cell cannot be drawn"));
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(spec.seed);
    let sites = draw_sites(&spec.seeds, &mut rng, cells_x, rows, w, h, true)?;
    let n = sites.len();
    let mut all = sites.clone();
    for (ox, oy) in [(-1.0, -1.0), (0.0, -1.0), (1.0, -1.0), (-1.0, 0.0), (1.0, 0.0), (-1.0, 1.0), (0.0, 1.0), (1.0, 1.0)] {
        all.extend(sites.iter().map(|p| Point { x: p.x + ox * w, y: p.y + oy * h }));
    }
    let v = VoronoiBuilder::default()
        .set_sites(all)
        .set_bounding_box(BoundingBox::new(Point { x: 0.5 * w, y: 0.5 * h }, 3.0 * w + 2.0 * l_m, 3.0 * h + 2.0 * l_m))
        .set_clip_behavior(ClipBehavior::Clip)
        .build()
        .ok_or_else(|| CoreError::Invalid("the periodic seeds could not be tessellated".into()))?;
    // A corner folded into the box: its node (by its folded position) and the periods it lies
    // away from the box.
    let tol = 1e-7 * l_m;
    let mut index: HashMap<(i64, i64), u32> = HashMap::new();
    let (mut x, mut y) = (Vec::new(), Vec::new());
    let mut fold = |px: f64, py: f64| -> (u32, [i32; 2]) {
        let (sx, sy) = ((px / w).floor(), (py / h).floor());
        let (mut fx, mut fy) = (px - sx * w, py - sy * h);
        let (mut sx, mut sy) = (sx as i32, sy as i32);
        // A corner within rounding of the box's far side is the near side's.
        if fx > w - tol {
            fx -= w;
            sx += 1;
        }
        if fy > h - tol {
            fy -= h;
            sy += 1;
        }
        let key = ((fx / tol).round() as i64, (fy / tol).round() as i64);
        let id = *index.entry(key).or_insert_with(|| {
            x.push(fx);
            y.push(fy);
            (x.len() - 1) as u32
        });
        (id, [sx, sy])
    };
    let mut cells = Vec::with_capacity(n);
    for site in 0..n {
        let mut lp: Vec<(u32, [i32; 2])> = v.cell(site).iter_vertices().map(|p| fold(p.x, p.y)).collect();
        lp.reverse();
        cells.push(lp);
    }
    let walls = crate::properties::cell::walls_of_loops(&cells, wall_width_m);
    Ok(PeriodicCell { kind: LatticeKind::Voronoi, x, y, walls, cells, period_m: [w, h], spacing_m: l_m })
}
