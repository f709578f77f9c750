//! The specimen's geometry on its grid, with `geo` doing every containment, distance and
//! orientation test: which nodes a shape holds, which walls a pre-crack's segment crosses,
//! and the grid carved to the domain (nodes outside it or inside a hole or notch removed with
//! their walls and cells).
//!
//! Orientation tests use `geo`'s robust predicates, so a wall lying exactly on a pre-crack's
//! line is never cut by rounding, and an axis-aligned cut gives the same walls as the built-in
//! experiments' coordinate comparisons.

use super::model::Point;
use crate::lattice::{Grid, LatticeKind};
use geo::algorithm::kernels::RobustKernel;
use geo::{Contains, Coord, Distance, Euclidean, Intersects, Kernel, LineString, Orientation, Polygon};

/// A closed shape of the domain or a region.
#[derive(Clone, Debug)]
pub enum Shape {
    /// A circle.
    Circle { centre: Point, radius_m: f64 },
    /// A polygon (boundary included).
    Polygon(Polygon<f64>),
    /// The points within `half_width_m` of a segment (a slot, a band).
    Stadium { from: Point, to: Point, half_width_m: f64 },
}

/// A `geo` polygon from corners, m.
pub fn polygon(corners: &[Point]) -> Polygon<f64> {
    Polygon::new(LineString::from(corners.iter().map(|&[x, y]| (x, y)).collect::<Vec<_>>()), vec![])
}

fn coord([x, y]: Point) -> Coord<f64> {
    Coord { x, y }
}

impl Shape {
    /// True when the point lies in the shape or on its boundary.
    pub fn holds(&self, p: Point) -> bool {
        match self {
            Shape::Circle { centre, radius_m } => Euclidean.distance(geo::Point::from(coord(*centre)), geo::Point::from(coord(p))) <= *radius_m,
            Shape::Polygon(poly) => poly.intersects(&geo::Point::from(coord(p))),
            Shape::Stadium { from, to, half_width_m } => {
                let line = geo::Line::new(coord(*from), coord(*to));
                Euclidean.distance(&line, &geo::Point::from(coord(p))) <= *half_width_m
            }
        }
    }

    /// True when the point lies strictly inside (a node on a hole's edge stays).
    pub fn holds_strictly(&self, p: Point) -> bool {
        match self {
            Shape::Circle { centre, radius_m } => Euclidean.distance(geo::Point::from(coord(*centre)), geo::Point::from(coord(p))) < *radius_m,
            Shape::Polygon(poly) => poly.contains(&geo::Point::from(coord(p))),
            Shape::Stadium { from, to, half_width_m } => {
                let line = geo::Line::new(coord(*from), coord(*to));
                Euclidean.distance(&line, &geo::Point::from(coord(p))) < *half_width_m
            }
        }
    }

    /// Distance of a point outside the shape from its edge (0 inside), m.
    pub fn distance_m(&self, p: Point) -> f64 {
        let q = geo::Point::from(coord(p));
        match self {
            Shape::Circle { centre, radius_m } => (Euclidean.distance(geo::Point::from(coord(*centre)), q) - radius_m).max(0.0),
            Shape::Polygon(poly) => Euclidean.distance(poly, &q),
            Shape::Stadium { from, to, half_width_m } => (Euclidean.distance(&geo::Line::new(coord(*from), coord(*to)), &q) - half_width_m).max(0.0),
        }
    }

    /// Its outline as a closed loop of points (a circle or slot as 64 chords), for pictures.
    pub fn outline(&self) -> Vec<Point> {
        const CHORDS: usize = 64;
        match self {
            Shape::Circle { centre, radius_m } => (0..=CHORDS)
                .map(|k| {
                    let a = std::f64::consts::TAU * k as f64 / CHORDS as f64;
                    [centre[0] + radius_m * a.cos(), centre[1] + radius_m * a.sin()]
                })
                .collect(),
            Shape::Polygon(poly) => poly.exterior().coords().map(|c| [c.x, c.y]).collect(),
            Shape::Stadium { from, to, half_width_m } => {
                let (dx, dy) = (to[0] - from[0], to[1] - from[1]);
                let a0 = dy.atan2(dx);
                let half = |c: Point, start: f64| (0..=CHORDS / 2).map(move |k| {
                    let a = start + std::f64::consts::PI * k as f64 / (CHORDS / 2) as f64;
                    [c[0] + half_width_m * a.cos(), c[1] + half_width_m * a.sin()]
                });
                let mut pts: Vec<Point> = half(*to, a0 - std::f64::consts::FRAC_PI_2).chain(half(*from, a0 + std::f64::consts::FRAC_PI_2)).collect();
                pts.push(pts[0]);
                pts
            }
        }
    }
}

/// Orientation of r with respect to the directed line p → q: +1 left, −1 right, 0 on it.
pub fn side(p: Point, q: Point, r: Point) -> i8 {
    match RobustKernel::orient2d(coord(p), coord(q), coord(r)) {
        Orientation::CounterClockwise => 1,
        Orientation::Clockwise => -1,
        Orientation::Collinear => 0,
    }
}

/// The wall from a to b crosses the line through the pre-crack (its ends strictly on opposite
/// sides).
pub fn crosses_line(from: Point, to: Point, a: Point, b: Point) -> bool {
    side(from, to, a) * side(from, to, b) < 0
}

/// The wall from a to b is cut by the segment from → to: it crosses the segment's line, and the
/// segment's ends lie on opposite sides of (or on) the wall's line.
pub fn cut_by(from: Point, to: Point, a: Point, b: Point) -> bool {
    crosses_line(from, to, a, b) && side(a, b, from) * side(a, b, to) <= 0
}

/// Node `p` of `g`.
pub fn node(g: &Grid, p: usize) -> Point {
    [g.x[p], g.y[p]]
}

/// `g` with only the nodes `keep` marks: walls with a removed end, and cells with a removed
/// corner, go with them; on a square grid (whose masses are its cells') a wall left with no
/// cell goes too, and then every node left with no wall. Returns the carved grid and, per old
/// node, its new index (`u32::MAX`: removed).
pub fn carve(g: &Grid, keep: &[bool]) -> (Grid, Vec<u32>) {
    let mut keep = keep.to_vec();
    let wall_cells = g.wall_cells();
    let cell_kept: Vec<bool> = (0..g.cells()).map(|c| g.cell(c).iter().all(|&p| keep[p as usize])).collect();
    let wall_kept: Vec<bool> = g
        .walls
        .iter()
        .enumerate()
        .map(|(k, w)| {
            let ends = keep[w.i as usize] && keep[w.j as usize];
            let has_cell = wall_cells[k].iter().any(|&c| c != crate::cluster::NO_CELL && cell_kept[c as usize]);
            ends && (g.kind != LatticeKind::Square || has_cell)
        })
        .collect();
    let mut degree = vec![0u32; g.len()];
    for (w, _) in g.walls.iter().zip(&wall_kept).filter(|(_, &k)| k) {
        degree[w.i as usize] += 1;
        degree[w.j as usize] += 1;
    }
    for p in 0..g.len() {
        keep[p] &= degree[p] > 0;
    }
    let mut index = vec![u32::MAX; g.len()];
    let mut n = 0u32;
    for p in 0..g.len() {
        if keep[p] {
            index[p] = n;
            n += 1;
        }
    }
    let pick = |v: &[bool]| -> Vec<bool> { (0..g.len()).filter(|&p| keep[p]).map(|p| v[p]).collect() };
    let mut out = g.clone();
    out.x = (0..g.len()).filter(|&p| keep[p]).map(|p| g.x[p]).collect();
    out.y = (0..g.len()).filter(|&p| keep[p]).map(|p| g.y[p]).collect();
    out.bottom_edge = pick(&g.bottom_edge);
    out.top_edge = pick(&g.top_edge);
    out.walls = g
        .walls
        .iter()
        .zip(&wall_kept)
        .filter(|(_, &k)| k)
        .map(|(w, _)| crate::lattice::Wall { i: index[w.i as usize], j: index[w.j as usize], ..*w })
        .collect();
    out.cell_start = vec![0];
    out.cell_nodes = Vec::new();
    for c in (0..g.cells()).filter(|&c| cell_kept[c]) {
        out.cell_nodes.extend(g.cell(c).iter().map(|&p| index[p as usize]));
        out.cell_start.push(out.cell_nodes.len() as u32);
    }
    (out, index)
}
