//! Networks given as data (`kind = "file"`): nodes and beams read from a file by the caller (a
//! skeleton segmented from a CT scan, a fibre network, a foam from another generator), turned
//! into a [`Grid`] like the built-in generators' so every experiment, measurement and study
//! runs on it unchanged.
//!
//! Reading and checking the file (ids, duplicates, dangling ids, zero lengths, disconnected
//! pieces, each naming the line) is the caller's: `core` does no I/O. What is done here is what
//! needs only the numbers: the nodes renumbered band by band for locality (the kernel's tiles and
//! the sparse solver see a banded graph, as on a Voronoi foam), and the cells found when the
//! network is planar — the faces of a planar straight-line graph, traced by turning to the next
//! beam clockwise at every node — so the crack cluster knows which cells a broken beam opens.
//! A network whose beams cross (fibres lying over each other) has no cells; a crack measurement
//! on it is refused by name.

use super::{Grid, LatticeKind, Wall};
use crate::error::CoreError;
use geo::algorithm::sweep::{Cross, Intersections};
use geo::line_intersection::LineIntersection;
use serde::{Deserialize, Serialize};

/// A network as read: node positions and beams by node index.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Network {
    /// Node x, m.
    pub x_m: Vec<f64>,
    /// Node y, m.
    pub y_m: Vec<f64>,
    /// Beam first node (an index into `x_m`).
    pub i: Vec<u32>,
    /// Beam second node.
    pub j: Vec<u32>,
    /// Beam in-plane thickness (the wall's width h), m.
    pub thickness_m: Vec<f64>,
    /// Beam Young's modulus, Pa, where the file gives one (NaN: the bulk's); empty when the
    /// file has no such column.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub e_pa: Vec<f64>,
}

impl Network {
    /// Number of beams.
    pub fn beams(&self) -> usize {
        self.i.len()
    }

    /// Length of beam `b`, m.
    pub fn length_m(&self, b: usize) -> f64 {
        let (p, q) = (self.i[b] as usize, self.j[b] as usize);
        (self.x_m[q] - self.x_m[p]).hypot(self.y_m[q] - self.y_m[p])
    }

    /// The median beam length: the network's spacing (edge tolerances, the crack band, the
    /// physical rotational inertia), m.
    pub fn median_length_m(&self) -> f64 {
        let mut l: Vec<f64> = (0..self.beams()).map(|b| self.length_m(b)).collect();
        l.sort_by(f64::total_cmp);
        l.get(l.len() / 2).copied().unwrap_or(f64::NAN)
    }

    /// The invariants every reader must have established, re-checked without line numbers.
    fn check(&self) -> Result<(), CoreError> {
        let n = self.x_m.len();
        let bad = |r: String| Err(CoreError::bad("lattice.file", r));
        if self.y_m.len() != n || self.j.len() != self.i.len() || self.thickness_m.len() != self.i.len() || !(self.e_pa.is_empty() || self.e_pa.len() == self.i.len()) {
            return bad("the network's columns differ in length".into());
        }
        if n < 2 || self.beams() == 0 {
            return bad("a network needs at least two nodes and one beam".into());
        }
        if let Some(p) = (0..n).find(|&p| !(self.x_m[p].is_finite() && self.y_m[p].is_finite())) {
            return bad(format!("node {p} has a non-finite position"));
        }
        for b in 0..self.beams() {
            let (p, q) = (self.i[b] as usize, self.j[b] as usize);
            if p >= n || q >= n || p == q {
                return bad(format!("beam {b} joins nodes {p} and {q} of {n}"));
            }
            if !(self.length_m(b) > 0.0) {
                return bad(format!("beam {b} has zero length"));
            }
            if !(self.thickness_m[b].is_finite() && self.thickness_m[b] > 0.0) {
                return bad(format!("beam {b} has thickness {}", self.thickness_m[b]));
            }
        }
        Ok(())
    }
}

/// Per beam, whether another beam crosses it at a point inside both (a shared end is not a
/// crossing): a planar network has none.
pub fn crossing_beams(net: &Network) -> Vec<(usize, usize)> {
    #[derive(Clone)]
    struct Beam(usize, geo::Line<f64>);
    impl Cross for Beam {
        type Scalar = f64;
        fn line(&self) -> geo::Line<f64> {
            self.1
        }
    }
    let lines = (0..net.beams()).map(|b| {
        let (p, q) = (net.i[b] as usize, net.j[b] as usize);
        Beam(b, geo::Line::new((net.x_m[p], net.y_m[p]), (net.x_m[q], net.y_m[q])))
    });
    let shares_end = |a: usize, b: usize| [net.i[a], net.j[a]].iter().any(|e| *e == net.i[b] || *e == net.j[b]);
    let mut out: Vec<(usize, usize)> = Intersections::from_iter(lines)
        .filter(|(a, b, x)| match x {
            LineIntersection::SinglePoint { is_proper, .. } => *is_proper || !shares_end(a.0, b.0),
            // Two beams along one line over a stretch.
            LineIntersection::Collinear { .. } => true,
        })
        .map(|(a, b, _)| (a.0.min(b.0), a.0.max(b.0)))
        .collect();
    out.sort_unstable();
    out
}

/// The network's grid: nodes renumbered band by band (bands [`BAND_SPACINGS`] median beam
/// lengths high, x within a band), walls sorted by their ends, the cells when the network is
/// planar, edge flags against the nodes' bounding box; and per wall, the network's beam it is.
pub fn network_grid(net: &Network) -> Result<(Grid, Vec<u32>), CoreError> {
    net.check()?;
    let spacing = net.median_length_m();
    let n = net.x_m.len();
    let band = BAND_SPACINGS * spacing;
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.sort_by(|&p, &q| {
        let (p, q) = (p as usize, q as usize);
        let (bp, bq) = ((net.y_m[p] / band).floor(), (net.y_m[q] / band).floor());
        bp.total_cmp(&bq).then(net.x_m[p].total_cmp(&net.x_m[q])).then(net.y_m[p].total_cmp(&net.y_m[q])).then(p.cmp(&q))
    });
    let mut new_id = vec![0u32; n];
    for (k, &p) in order.iter().enumerate() {
        new_id[p as usize] = k as u32;
    }
    let x: Vec<f64> = order.iter().map(|&p| net.x_m[p as usize]).collect();
    let y: Vec<f64> = order.iter().map(|&p| net.y_m[p as usize]).collect();
    let mut walls: Vec<(Wall, u32)> = (0..net.beams())
        .map(|b| {
            let (p, q) = (new_id[net.i[b] as usize], new_id[net.j[b] as usize]);
            (Wall { i: p.min(q), j: p.max(q), width_m: net.thickness_m[b], cut: false, crosses_crack_line: false }, b as u32)
        })
        .collect();
    walls.sort_by_key(|(w, _)| (w.i, w.j));
    let (walls, source): (Vec<Wall>, Vec<u32>) = walls.into_iter().unzip();
    let planar = crossing_beams(net).is_empty();
    let (cell_start, cell_nodes) = if planar { faces(&x, &y, &walls) } else { (vec![0], Vec::new()) };
    let fold = |v: &[f64], init: f64, f: fn(f64, f64) -> f64| v.iter().copied().fold(init, f);
    let (x0, y0, x1, y1) = (fold(&x, f64::INFINITY, f64::min), fold(&y, f64::INFINITY, f64::min), fold(&x, f64::NEG_INFINITY, f64::max), fold(&y, f64::NEG_INFINITY, f64::max));
    let tol = super::super::specimen::regions::EDGE_TOLERANCE_SPACINGS * spacing;
    let grid = Grid {
        kind: LatticeKind::File,
        bottom_edge: y.iter().map(|&v| v <= y0 + tol).collect(),
        top_edge: y.iter().map(|&v| v >= y1 - tol).collect(),
        x,
        y,
        walls,
        cell_start,
        cell_nodes,
        spacing_m: spacing,
        crack_y_m: f64::NAN,
        height_m: y1 - y0,
        width_m: x1 - x0,
        tip0_x_m: f64::NAN,
        a0_m: 0.0,
        cut_walls: 0,
    };
    Ok((grid, source))
}

/// Bands of the locality order, in median beam lengths (a honeycomb row's 1.5 L).
pub const BAND_SPACINGS: f64 = 1.5;

/// The bounded faces of a planar straight-line graph as counter-clockwise loops: from every
/// directed beam u→v, the next is v→w with w the neighbour of v next clockwise from u, which
/// walks the face on the beam's left; faces of positive area are the cells (the outer face runs
/// clockwise). A beam ending free inside a cell is walked out and back: that spike is dropped
/// from the loop, so every loop is simple.
fn faces(x: &[f64], y: &[f64], walls: &[Wall]) -> (Vec<u32>, Vec<u32>) {
    let n = x.len();
    // Neighbours of every node, counter-clockwise by angle.
    let mut adj: Vec<Vec<u32>> = vec![Vec::new(); n];
    for w in walls {
        adj[w.i as usize].push(w.j);
        adj[w.j as usize].push(w.i);
    }
    let angle = |p: usize, q: u32| (y[q as usize] - y[p]).atan2(x[q as usize] - x[p]);
    for (p, a) in adj.iter_mut().enumerate() {
        a.sort_by(|&q, &r| angle(p, q).total_cmp(&angle(p, r)).then(q.cmp(&r)));
    }
    let slot = |p: usize, q: u32| adj[p].iter().position(|&r| r == q).expect("a neighbour of its neighbour");
    let mut used: Vec<Vec<bool>> = adj.iter().map(|a| vec![false; a.len()]).collect();
    let (mut cell_start, mut cell_nodes) = (vec![0u32], Vec::new());
    for start in 0..n {
        for s0 in 0..adj[start].len() {
            if used[start][s0] {
                continue;
            }
            let mut face = Vec::new();
            let (mut u, mut s) = (start, s0);
            while !used[u][s] {
                used[u][s] = true;
                face.push(u as u32);
                let v = adj[u][s] as usize;
                // Next clockwise from u around v: the previous one counter-clockwise.
                let k = slot(v, u as u32);
                s = (k + adj[v].len() - 1) % adj[v].len();
                u = v;
            }
            let face = without_spikes(face);
            if face.len() >= 3 && super::polygon_area(&face, x, y) > 0.0 {
                cell_nodes.extend(face);
                cell_start.push(cell_nodes.len() as u32);
            }
        }
    }
    (cell_start, cell_nodes)
}

/// A closed walk with its out-and-back excursions (a, b, a → a) removed, repeatedly.
fn without_spikes(mut f: Vec<u32>) -> Vec<u32> {
    loop {
        let m = f.len();
        if m < 3 {
            return f;
        }
        let Some(k) = (0..m).find(|&k| f[k] == f[(k + 2) % m]) else { return f };
        // Drop the tip (k + 1) and one copy of the base (k + 2).
        let (tip, base) = ((k + 1) % m, (k + 2) % m);
        let mut drop = [tip, base];
        drop.sort_unstable();
        f.remove(drop[1]);
        f.remove(drop[0]);
    }
}
