//! Named node sets, resolved once on the carved grid to ascending node indices (the order the
//! reaction sums and the built-in experiments use), so a perturbation that moves the nodes
//! keeps every set.

use super::geometry::{node, polygon, Shape};
use super::model::{Edge, RegionDef};
use crate::error::CoreError;
use crate::lattice::Grid;

/// A node within this many spacings of a bounding-box edge is on it.
pub const EDGE_TOLERANCE_SPACINGS: f64 = 0.25;
/// ... on a turned lattice (`lattice.angle_deg`), whose edge nodes scatter up to a spacing in.
pub const TURNED_EDGE_TOLERANCE_SPACINGS: f64 = 1.0;

/// A resolved region.
#[derive(Clone, Debug, PartialEq)]
pub struct Region {
    /// Its name.
    pub name: String,
    /// Grid node indices, ascending.
    pub nodes: Vec<u32>,
}

/// The bounding box (x0, y0, x1, y1) of `g`'s nodes, m.
pub fn bounds(g: &Grid) -> [f64; 4] {
    bounds_of(&g.x, &g.y)
}

/// The bounding box [x0, y0, x1, y1] of points, m.
pub fn bounds_of(x: &[f64], y: &[f64]) -> [f64; 4] {
    let f = |v: &[f64], init: f64, m: fn(f64, f64) -> f64| v.iter().copied().fold(init, m);
    [f(x, f64::INFINITY, f64::min), f(y, f64::INFINITY, f64::min), f(x, f64::NEG_INFINITY, f64::max), f(y, f64::NEG_INFINITY, f64::max)]
}

fn positive(key: &str, v: f64) -> Result<f64, CoreError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CoreError::bad(key, format!("{v} must be a positive finite number")))
    }
}

/// Resolve every region in file order (a union may name only regions before it). `holes` are
/// the domain's holes, for `near_hole`; `tol_m` how near an edge a node is on it.
pub fn resolve(defs: &[RegionDef], g: &Grid, holes: &[Shape], tol_m: f64) -> Result<Vec<Region>, CoreError> {
    let mut out: Vec<Region> = Vec::new();
    let [x0, y0, x1, y1] = bounds(g);
    let tol = tol_m;
    for d in defs {
        let key = format!("regions.{}", d.name);
        if d.name.is_empty() {
            return Err(CoreError::bad("regions.name", "a region needs a name"));
        }
        if out.iter().any(|r| r.name == d.name) {
            return Err(CoreError::bad(&key, "a region of this name is given twice"));
        }
        let given = [d.edge.is_some(), d.box_m.is_some(), d.circle.is_some(), d.polygon_m.is_some(), d.band.is_some(), d.near_hole.is_some(), d.union.is_some()];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(CoreError::bad(&key, "give exactly one of edge, box_m, circle, polygon_m, band, near_hole, union"));
        }
        let select = |f: &dyn Fn([f64; 2]) -> bool| -> Vec<u32> { (0..g.len()).filter(|&p| f(node(g, p))).map(|p| p as u32).collect() };
        let mut nodes: Vec<u32> = if let Some(e) = d.edge {
            select(&|[x, y]| match e {
                Edge::Left => x <= x0 + tol,
                Edge::Right => x >= x1 - tol,
                Edge::Bottom => y <= y0 + tol,
                Edge::Top => y >= y1 - tol,
            })
        } else if let Some([[a, b], [c, e]]) = d.box_m {
            if !(a.is_finite() && b.is_finite() && c.is_finite() && e.is_finite() && a < c && b < e) {
                return Err(CoreError::bad(&format!("{key}.box_m"), "needs finite corners [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1"));
            }
            select(&|[x, y]| x >= a && x <= c && y >= b && y <= e)
        } else if let Some(c) = &d.circle {
            let shape = circle(&format!("{key}.circle"), c)?;
            select(&|p| shape.holds(p))
        } else if let Some(poly) = &d.polygon_m {
            let shape = Shape::Polygon(polygon(&checked_corners(&format!("{key}.polygon_m"), poly)?));
            select(&|p| shape.holds(p))
        } else if let Some(b) = d.band {
            let hw = positive(&format!("{key}.band.half_width_m"), b.half_width_m)?;
            let shape = Shape::Stadium { from: b.from_m, to: b.to_m, half_width_m: hw };
            select(&|p| shape.holds(p))
        } else if let Some(h) = d.near_hole {
            let hole = holes.get(h.hole).ok_or_else(|| CoreError::bad(&format!("{key}.near_hole.hole"), format!("{} is not a hole: the domain has {}", h.hole, holes.len())))?;
            let within = positive(&format!("{key}.near_hole.within_m"), h.within_m)?;
            select(&|p| hole.distance_m(p) <= within)
        } else {
            let names = d.union.as_deref().unwrap_or_default();
            let mut all = Vec::new();
            for n in names {
                let r = out.iter().find(|r| &r.name == n).ok_or_else(|| CoreError::bad(&format!("{key}.union"), format!("{n:?} is not a region named before this one")))?;
                all.extend_from_slice(&r.nodes);
            }
            all.sort_unstable();
            all.dedup();
            all
        };
        if let Some(w) = &d.within {
            let r = out.iter().find(|r| &r.name == w).ok_or_else(|| CoreError::bad(&format!("{key}.within"), format!("{w:?} is not a region named before this one")))?;
            nodes.retain(|p| r.nodes.binary_search(p).is_ok());
        }
        if nodes.is_empty() {
            return Err(CoreError::bad(&key, "selects no particle"));
        }
        out.push(Region { name: d.name.clone(), nodes });
    }
    Ok(out)
}

/// A circle's centre and radius, checked.
pub fn circle(key: &str, c: &super::model::ShapeDef) -> Result<Shape, CoreError> {
    match (c.centre_m, c.radius_m, &c.polygon_m) {
        (Some(centre), Some(r), None) if centre.iter().all(|v| v.is_finite()) => Ok(Shape::Circle { centre, radius_m: positive(&format!("{key}.radius_m"), r)? }),
        _ => Err(CoreError::bad(key, "a circle needs a finite centre_m and a radius_m")),
    }
}

/// At least three finite corners enclosing an area.
pub fn checked_corners(key: &str, corners: &[[f64; 2]]) -> Result<Vec<[f64; 2]>, CoreError> {
    use geo::Area;
    if corners.len() < 3 || corners.iter().flatten().any(|v| !v.is_finite()) {
        return Err(CoreError::bad(key, "a polygon needs at least three finite corners"));
    }
    if !(polygon(corners).unsigned_area() > 0.0) {
        return Err(CoreError::bad(key, "the polygon encloses no area"));
    }
    Ok(corners.to_vec())
}
