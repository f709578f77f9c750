//! From a [`SpecimenDef`] to what a run needs: every value checked (errors name the key), the
//! grid generated over the domain's bounding box by the built-in generators, carved to the
//! domain, its holes and notches, the pre-cracks cut, the regions resolved, the lattice built,
//! and the specimen checked to be one loaded body.
//!
//! The order is the built-in experiments' (generator, cuts, lattice), so a specimen file that
//! describes one of them gives its grid, its cut walls and its node sets bit for bit.

use super::checks::{time_fn, TimeFn};
use super::geometry::{carve, crosses_line, cut_by, node, polygon, Shape};
use super::model::*;
use super::regions::{bounds, checked_corners, circle, resolve, Region};
use crate::cluster::CrackFrame;
use crate::error::CoreError;
use crate::lattice::voronoi::{voronoi_grid, SeedRule, VoronoiSpec};
use crate::lattice::{honeycomb::honeycomb_grid, pre_crack_length_m, square::square_grid, Alpha, Grid, Lattice, LatticeKind};
use crate::material::Material;
use std::collections::HashMap;
use crate::scene::{check_step_and_alpha, TimeStep};

/// Largest grid across: square particles, honeycomb cells (the Kalthoff–Winkler limits).
pub const MAX_NX_SQUARE: usize = 4001;
/// See [`MAX_NX_SQUARE`].
pub const MAX_NX_HONEYCOMB: usize = 2000;

/// A pre-crack on the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct BuiltPreCrack {
    /// Its name.
    pub name: String,
    /// Mouth and tip, m (after snapping).
    pub from_m: Point,
    /// See `from_m`.
    pub to_m: Point,
    /// Cut walls (grid wall indices, ascending).
    pub walls: Vec<u32>,
    /// Its frame: origin at the mouth, along towards the tip, across to the left.
    pub frame: CrackFrame,
    /// The tip's `along`, m.
    pub tip_along_m: f64,
    /// The first intact wall crossing the line beyond the tip: where the front starts, m.
    pub front0_m: f64,
    /// Its length a, m, as the critical opening counts it: the cut walls times the cell pitch
    /// (a network's: its segment's length; a strip scene's: its grid's a0).
    pub length_m: f64,
}

/// A specimen ready to run.
#[derive(Clone, Debug)]
pub struct Built {
    /// What the file said.
    pub def: SpecimenDef,
    /// The carved grid, pre-cracks cut.
    pub grid: Grid,
    /// Its lattice.
    pub lattice: Lattice,
    /// Regions, in file order.
    pub regions: Vec<Region>,
    /// Pre-cracks, in file order.
    pub precracks: Vec<BuiltPreCrack>,
    /// Bulk material.
    pub material: Material,
    /// Rotational inertia.
    pub alpha: Alpha,
    /// Time step policy.
    pub time_step: TimeStep,
    /// The domain's outline, m.
    pub outline: Vec<Point>,
    /// Outlines of the holes and notches, m.
    pub cutouts: Vec<Vec<Point>>,
    /// Grid nodes the domain, holes and notches removed.
    pub removed_nodes: usize,
    /// Each load's u(t), in file order.
    pub load_fns: Vec<TimeFn>,
    /// Per lattice particle, which `[[materials]]` entry it belongs to (0: the bulk; k: entry
    /// k − 1). A beam is of entry k when both its ends are: see [`Built::stiffness_scales`].
    pub material_of: Vec<u16>,
    /// Per lattice bond, the factor on Ψ0 of `[disorder] weibull_modulus` (1 without).
    pub psi0_factor: Vec<f64>,
    /// A file network's own moduli: per particle pair (lower first) of a beam the file gives an
    /// `E_pa`, that E over the bulk's (empty otherwise).
    pub beam_scale: HashMap<(u32, u32), f64>,
}

impl Built {
    /// The beams of `s` (a system of this specimen's lattice, or of the uncut one it is cut
    /// from: the same particles) that `[[materials]]` makes stiffer or softer, with their
    /// factor E_region/E.
    /// A region's `[[materials]]` entry wins over a file network's own `E_pa`.
    pub fn stiffness_scales(&self, s: &crate::system::System) -> Vec<(usize, f64)> {
        if self.def.materials.is_empty() && self.beam_scale.is_empty() {
            return Vec::new();
        }
        (0..s.slots())
            .filter_map(|k| {
                let (i, j) = s.ends(k);
                let m = self.material_of[i];
                if m != 0 && self.material_of[j] == m {
                    return Some((k, self.def.materials[m as usize - 1].e_pa / self.material.e_pa));
                }
                self.beam_scale.get(&(i.min(j) as u32, i.max(j) as u32)).map(|&f| (k, f))
            })
            .collect()
    }

    /// The region named `name`.
    pub fn region(&self, name: &str) -> Option<&Region> {
        self.regions.iter().find(|r| r.name == name)
    }
}

fn positive(key: &str, v: f64) -> Result<f64, CoreError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(CoreError::bad(key, format!("{v} must be a positive finite number")))
    }
}

fn not_negative(key: &str, v: f64) -> Result<f64, CoreError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(CoreError::bad(key, format!("{v} must be a finite number >= 0")))
    }
}

/// Check the numbers that need no geometry.
/// Whether the generator makes the grid ([`build`]) or it comes made ([`on_grid`]), where a
/// foam needs no `[lattice.voronoi]` table to be drawn from.
#[derive(Clone, Copy, PartialEq, Eq)]
enum GridFrom {
    Generator,
    Given,
}

/// Every value of `d` checked as [`build`] checks them, with the material and α they give:
/// for commands that build their own lattice from a specimen file's (the K-field test).
pub fn checked_values(d: &SpecimenDef) -> Result<(Material, Alpha), CoreError> {
    check_values(d, GridFrom::Generator).map(|(m, a, _)| (m, a))
}

fn check_values(d: &SpecimenDef, from: GridFrom) -> Result<(Material, Alpha, TimeStep), CoreError> {
    if d.scene != "specimen" {
        return Err(CoreError::bad("scene", format!("{:?}: a specimen file says scene = \"specimen\"", d.scene)));
    }
    let m = d.material;
    for (k, v) in [("material.E_pa", m.e_pa), ("material.rho_kg_m3", m.rho_kg_m3), ("material.kc_pa_sqrt_m", m.kc_pa_sqrt_m), ("material.thickness_m", m.thickness_m)] {
        positive(k, v)?;
    }
    if !(m.nu.is_finite() && m.nu > -1.0 && m.nu < 0.5) {
        return Err(CoreError::bad("material.nu", format!("{} must lie in (-1, 0.5)", m.nu)));
    }
    if d.domain.debris_max_nodes == Some(0) {
        return Err(CoreError::bad("domain.debris_max_nodes", "must be at least 1 (leave it out to refuse every loose piece)"));
    }
    let l = &d.lattice;
    let given_seeds = l.voronoi.as_ref().is_some_and(|v| v.seeds.as_deref() == Some("file"));
    if given_seeds && l.kind == LatticeKind::Voronoi {
        if l.nx.is_some() || l.spacing_m.is_some() {
            return Err(CoreError::bad("lattice", "a foam of seeds from a file has the cells its seeds give: give neither nx nor spacing_m"));
        }
        if l.angle_deg != 0.0 {
            return Err(CoreError::bad("lattice.angle_deg", "seeds from a file lie as their coordinates say: turn them in the file"));
        }
    }
    match (l.nx, l.spacing_m, l.kind) {
        (None, None, LatticeKind::File) => {}
        (None, None, LatticeKind::Voronoi) if given_seeds => {}
        (_, _, LatticeKind::File) => return Err(CoreError::bad("lattice", "a network read from a file has its own spacing: give neither nx nor spacing_m")),
        (Some(_), None, _) => {}
        (None, Some(s), _) => {
            positive("lattice.spacing_m", s)?;
        }
        _ => return Err(CoreError::bad("lattice", "give exactly one of nx and spacing_m")),
    }
    match (l.kind, &l.file) {
        (LatticeKind::File, Some(f)) if f.loaded.is_some() => {}
        (LatticeKind::File, Some(_)) => return Err(CoreError::bad("lattice.file", "the network's files were not read (give nodes and beams, or network)")),
        (LatticeKind::File, None) => return Err(CoreError::bad("lattice.file", "a file lattice needs its [lattice.file] table: nodes and beams (CSV) or network (JSON)")),
        (_, Some(_)) => return Err(CoreError::bad("lattice.file", format!("applies to kind = \"file\" only, not {:?}", l.kind.name()))),
        (_, None) => {}
    }
    if l.kind == LatticeKind::File && l.angle_deg != 0.0 {
        return Err(CoreError::bad("lattice.angle_deg", "a network read from a file lies as its coordinates say: turn them in the file"));
    }
    if let Some(w) = l.wall_width_over_l {
        positive("lattice.wall_width_over_l", w)?;
    }
    if l.kappa.is_some() && l.element != crate::lattice::Element::Frame {
        return Err(CoreError::bad("lattice.kappa", "is the frame element's shear factor: give element = \"frame\" or leave kappa out"));
    }
    if let Some(k) = l.kappa {
        if !(k > 0.0 && k <= 1.0) {
            return Err(CoreError::bad("lattice.kappa", format!("{k}: the shear factor must lie in (0, 1]")));
        }
    }
    if l.element == crate::lattice::Element::Frame && l.wall_segments.is_some_and(|n| n != 1) {
        return Err(CoreError::bad("lattice.wall_segments", "a frame wall is one element (exact for a wall loaded at its ends): give wall_segments = 1 or leave it out"));
    }
    if !(l.angle_deg.is_finite() && l.angle_deg.abs() <= 360.0) {
        return Err(CoreError::bad("lattice.angle_deg", format!("{} must be a finite angle within ±360°", l.angle_deg)));
    }
    if l.segments() < 1 || (l.kind == LatticeKind::Square && l.segments() != 1 && l.element == crate::lattice::Element::Paper) {
        return Err(CoreError::bad("lattice.wall_segments", "must be 1 on square grids and at least 1 on honeycombs and foams"));
    }
    match (l.kind, &l.voronoi) {
        (LatticeKind::Voronoi, None) if from == GridFrom::Given => {}
        (LatticeKind::Voronoi, None) => return Err(CoreError::bad("lattice.voronoi", "a Voronoi lattice needs its [lattice.voronoi] table (at least its seed and regularity)")),
        (LatticeKind::Voronoi, Some(v)) => {
            voronoi_spec(v)?;
        }
        (_, Some(_)) => return Err(CoreError::bad("lattice.voronoi", format!("applies to kind = \"voronoi\" only, not {:?}", l.kind.name()))),
        (_, None) => {}
    }
    if let Some(dis) = &d.disorder {
        super::disorder::check(dis)?;
    }
    let n = &d.numerics;
    positive("numerics.ledger_bound", n.ledger_bound)?;
    not_negative("numerics.damping_rate_per_s", n.damping_rate_per_s)?;
    let alpha = match &n.alpha {
        AlphaDef::Number(a) => Alpha::Fixed(positive("numerics.alpha", *a)?),
        AlphaDef::Name(s) if s == "physical" => Alpha::Physical,
        AlphaDef::Name(s) => return Err(CoreError::bad("numerics.alpha", format!("{s:?} must be a positive number of m² or \"physical\""))),
    };
    let ts = TimeStep::FractionOfCritical(n.dt_fraction);
    check_step_and_alpha(ts, alpha).map_err(|e| match e {
        CoreError::Bad { key, reason } => CoreError::bad(&format!("numerics.{key}"), reason),
        e => e,
    })?;
    positive("stop.time_s", d.stop.time_s)?;
    if let Some(a) = d.stop.arrested_after_s {
        positive("stop.arrested_after_s", a)?;
    }
    let material = Material { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m };
    Ok((material, alpha, ts))
}

/// The domain's outline and bounding box.
fn outline(d: &DomainDef) -> Result<(Vec<Point>, [f64; 4], bool), CoreError> {
    match (&d.rectangle_m, &d.polygon_m) {
        (Some([[x0, y0], [x1, y1]]), None) => {
            if !([x0, y0, x1, y1].iter().all(|v| v.is_finite()) && x0 < x1 && y0 < y1) {
                return Err(CoreError::bad("domain.rectangle_m", "needs finite corners [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1"));
            }
            Ok((vec![[*x0, *y0], [*x1, *y0], [*x1, *y1], [*x0, *y1], [*x0, *y0]], [*x0, *y0, *x1, *y1], true))
        }
        (None, Some(p)) => {
            let c = checked_corners("domain.polygon_m", p)?;
            let f = |i: usize, init: f64, m: fn(f64, f64) -> f64| c.iter().map(|q| q[i]).fold(init, m);
            let mut loop_ = c.clone();
            loop_.push(c[0]);
            Ok((loop_, [f(0, f64::INFINITY, f64::min), f(1, f64::INFINITY, f64::min), f(0, f64::NEG_INFINITY, f64::max), f(1, f64::NEG_INFINITY, f64::max)], false))
        }
        _ => Err(CoreError::bad("domain", "give exactly one of rectangle_m and polygon_m")),
    }
}

/// A Voronoi table's spec, checked key by key.
pub fn voronoi_spec(v: &VoronoiDef) -> Result<VoronoiSpec, CoreError> {
    let unit = |key: &str, x: Option<f64>| match x {
        Some(a) if (0.0..=1.0).contains(&a) => Ok(Some(a)),
        Some(a) => Err(CoreError::bad(&format!("lattice.voronoi.{key}"), format!("{a} must lie in [0, 1]"))),
        None => Ok(None),
    };
    let (regularity, jitter) = (unit("regularity", v.regularity)?, unit("jitter", v.jitter)?);
    let seeds = match (v.seeds.as_deref().unwrap_or("hard-core"), regularity, jitter) {
        ("hard-core", Some(d), None) => SeedRule::HardCore { regularity: d },
        ("hard-core", None, _) => return Err(CoreError::bad("lattice.voronoi.regularity", "hard-core seeds need a regularity δ in [0, 1]")),
        ("jittered", None, Some(a)) => SeedRule::Jittered { amplitude: a },
        ("jittered", _, None) => return Err(CoreError::bad("lattice.voronoi.jitter", "jittered seeds need a jitter α in [0, 1]")),
        ("poisson", None, None) => SeedRule::Poisson,
        ("file", None, None) => match (&v.seeds_file, &v.sites_m) {
            (Some(_), Some(s)) => SeedRule::Given(s.clone()),
            (Some(_), None) => return Err(CoreError::bad("lattice.voronoi.seeds_file", "the seeds' file was not read")),
            (None, _) => return Err(CoreError::bad("lattice.voronoi.seeds_file", "seeds = \"file\" needs the file: seeds_file = \"seeds.csv\" (columns x_m, y_m)")),
        },
        ("hard-core" | "jittered" | "poisson" | "file", _, _) => return Err(CoreError::bad("lattice.voronoi", "give regularity with hard-core seeds, jitter with jittered ones, neither with poisson or file seeds")),
        (other, _, _) => return Err(CoreError::bad("lattice.voronoi.seeds", format!("{other:?} is none of \"hard-core\", \"poisson\", \"jittered\", \"file\""))),
    };
    if v.seeds_file.is_some() && !matches!(seeds, SeedRule::Given(_)) {
        return Err(CoreError::bad("lattice.voronoi.seeds_file", "applies to seeds = \"file\" only"));
    }
    let stretch_y = v.stretch_y.unwrap_or(1.0);
    positive("lattice.voronoi.stretch_y", stretch_y)?;
    let merge_below = v.merge_below.unwrap_or(crate::lattice::voronoi::DEFAULT_MERGE_BELOW);
    if !(merge_below >= crate::lattice::voronoi::DEFAULT_MERGE_BELOW && merge_below < 1.0) {
        return Err(CoreError::bad("lattice.voronoi.merge_below", format!("{merge_below} must lie in [0.25, 1): shorter walls than a quarter of L fail the topology check")));
    }
    if let Some(r) = v.relative_density {
        if !(r > 0.0 && r < 0.5) {
            return Err(CoreError::bad("lattice.voronoi.relative_density", format!("{r} must lie in (0, 0.5): walls as beams need slender walls")));
        }
    }
    Ok(VoronoiSpec { seeds, seed: v.seed, lloyd_steps: v.lloyd_steps.unwrap_or(0), stretch_y, merge_below, skin: v.skin.unwrap_or(false) })
}

/// The foam over a `w` × `h` box of honeycomb wall length `l`, walls of the file's width (or of
/// the width that gives its relative density over the box).
fn voronoi_over(l: &LatticeDef, v: &VoronoiDef, w: f64, h: f64, wall_length_m: f64) -> Result<Grid, CoreError> {
    let mut g = voronoi_grid(&voronoi_spec(v)?, w, h, wall_length_m, l.width_over_l() * wall_length_m)?;
    if let Some(rho) = v.relative_density {
        let total: f64 = g.walls.iter().map(|wl| (g.x[wl.j as usize] - g.x[wl.i as usize]).hypot(g.y[wl.j as usize] - g.y[wl.i as usize])).sum();
        let width = rho * w * h / total;
        g.walls.iter_mut().for_each(|wl| wl.width_m = width);
    }
    Ok(g)
}

/// The foam of the user's seeds (specimen coordinates) over the bounding box, in the box's
/// frame (its lower-left corner at the origin): its wall length the honeycomb's of the seeds'
/// mean cell area.
fn foam_of_given_seeds(l: &LatticeDef, sites: &[[f64; 2]], [x0, y0, x1, y1]: [f64; 4]) -> Result<Grid, CoreError> {
    let (w, h) = (x1 - x0, y1 - y0);
    let v = l.voronoi.as_ref().expect("a Voronoi lattice has its table");
    let stretch = v.stretch_y.unwrap_or(1.0);
    if let Some([x, y]) = sites.iter().find(|&&[x, y]| !((x0..=x1).contains(&x) && (y0..=y1).contains(&y))) {
        return Err(CoreError::bad("lattice.voronoi.seeds_file", format!("the seed at ({x}, {y}) m lies outside the domain's bounding box [{x0}, {x1}] × [{y0}, {y1}] m")));
    }
    let wall_length_m = crate::lattice::voronoi::wall_length_of_seeds(sites.len(), w, h / stretch);
    let shifted = VoronoiDef { sites_m: Some(sites.iter().map(|&[x, y]| [x - x0, y - y0]).collect()), ..v.clone() };
    voronoi_over(l, &shifted, w, h, wall_length_m)
}

/// The lattice `l` generated over the box `[x0, y0, x1, y1]` by the built-in generators (its
/// width, element and seeds as a specimen file gives them), uncarved: the K-field test's disc
/// is cut from it.
pub fn generate_over(l: &LatticeDef, bbox: [f64; 4]) -> Result<Grid, CoreError> {
    generate(l, bbox)
}

/// The regular grid over the bounding box, by the built-in generators.
fn generate(l: &LatticeDef, [x0, y0, x1, y1]: [f64; 4]) -> Result<Grid, CoreError> {
    let (w, h) = (x1 - x0, y1 - y0);
    let given = l.voronoi.as_ref().and_then(|v| v.sites_m.as_ref()).filter(|_| l.kind == LatticeKind::Voronoi);
    let mut g = match given {
        Some(sites) => foam_of_given_seeds(l, sites, [x0, y0, x1, y1])?,
        None => generated_at_origin(l, w, h)?,
    };
    // Shift only when the box does not start at the origin (adding 0 would still be exact).
    if x0 != 0.0 || y0 != 0.0 {
        g.x.iter_mut().for_each(|x| *x += x0);
        g.y.iter_mut().for_each(|y| *y += y0);
        g.crack_y_m += y0;
    }
    // The generator's middle row stays (what `preload_start = "stretch"` stretches about); a
    // specimen has no crack of its own until its pre-cracks are cut.
    g.tip0_x_m = f64::NAN;
    g.a0_m = 0.0;
    g.cut_walls = 0;
    Ok(g)
}

/// The built-in generator's grid of `l` over `[0, w] × [0, h]`.
fn generated_at_origin(l: &LatticeDef, w: f64, h: f64) -> Result<Grid, CoreError> {
    let nx = match (l.nx, l.spacing_m, l.kind) {
        (Some(n), _, _) => n,
        (None, Some(s), LatticeKind::Square | LatticeKind::Triangular) => (w / s).round() as usize + 1,
        (None, Some(s), LatticeKind::Honeycomb | LatticeKind::Voronoi) => (w / (3f64.sqrt() * s)).round() as usize,
        _ => unreachable!("checked: one of nx and spacing_m"),
    };
    let (least, most) = match l.kind {
        LatticeKind::Square | LatticeKind::Triangular => (3, MAX_NX_SQUARE),
        LatticeKind::Honeycomb | LatticeKind::Voronoi => (2, MAX_NX_HONEYCOMB),
        LatticeKind::File => unreachable!("a file lattice is not generated"),
    };
    if !(least..=most).contains(&nx) {
        return Err(CoreError::bad("lattice", format!("{nx} {} across the domain: must lie in {least}..={most}", if matches!(l.kind, LatticeKind::Square | LatticeKind::Triangular) { "particles" } else { "cells" })));
    }
    match l.kind {
        LatticeKind::Square => square_grid(nx, w, h, 0, true).map(|g| g.with_wall_width_over_l(l.wall_width_over_l)),
        LatticeKind::Triangular => crate::lattice::triangular::triangular_grid(nx, w, h).map(|g| g.with_wall_width_over_l(l.wall_width_over_l)),
        LatticeKind::Honeycomb => honeycomb_grid(nx, w, h, 0, l.width_over_l()),
        LatticeKind::Voronoi => voronoi_over(l, l.voronoi.as_ref().expect("checked: a Voronoi lattice has its table"), w, h, w / (3f64.sqrt() * nx as f64)),
        LatticeKind::File => unreachable!("a file lattice is not generated"),
    }
}

/// The lattice turned by `l.angle_deg` about the centre of `bbox`, covering every point of
/// `outline` (the carving then keeps what lies inside): generated unturned over the outline's
/// bounding box in the lattice's own frame, widened by two spacings on every side and to a
/// whole number of spacings so the spacing is the unturned lattice's, then turned.
fn generate_turned(l: &LatticeDef, bbox: [f64; 4], outline: &[Point]) -> Result<Grid, CoreError> {
    let [x0, y0, x1, y1] = bbox;
    let w = x1 - x0;
    // The unturned lattice's spacing and the along-row pitch of its columns.
    let (spacing, pitch) = match (l.kind, l.nx, l.spacing_m) {
        (LatticeKind::Square | LatticeKind::Triangular, Some(n), _) => (w / (n.max(2) - 1) as f64, w / (n.max(2) - 1) as f64),
        (LatticeKind::Square | LatticeKind::Triangular, None, Some(s)) => (w / ((w / s).round().max(1.0)), w / ((w / s).round().max(1.0))),
        (LatticeKind::Honeycomb | LatticeKind::Voronoi, Some(n), _) => (w / (3f64.sqrt() * n.max(1) as f64), w / n.max(1) as f64),
        (LatticeKind::Honeycomb | LatticeKind::Voronoi, None, Some(s)) => {
            let n = (w / (3f64.sqrt() * s)).round().max(1.0);
            (w / (3f64.sqrt() * n), w / n)
        }
        _ => unreachable!("checked: one of nx and spacing_m"),
    };
    let (c, s) = (l.angle_deg.to_radians().cos(), l.angle_deg.to_radians().sin());
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    // The outline in the lattice's frame (turned back by the angle about the centre).
    let back: Vec<[f64; 2]> = outline.iter().map(|p| [c * (p[0] - cx) + s * (p[1] - cy), -s * (p[0] - cx) + c * (p[1] - cy)]).collect();
    let fold = |k: usize, init: f64, m: fn(f64, f64) -> f64| back.iter().map(|p| p[k]).fold(init, m);
    let margin = 2.0 * spacing.max(pitch);
    let (bx0, by0) = (fold(0, f64::INFINITY, f64::min) - margin, fold(1, f64::INFINITY, f64::min) - margin);
    let columns = ((fold(0, f64::NEG_INFINITY, f64::max) + margin - bx0) / pitch).ceil();
    let height = fold(1, f64::NEG_INFINITY, f64::max) + margin - by0;
    let nx = match l.kind {
        LatticeKind::Square | LatticeKind::Triangular => columns as usize + 1,
        LatticeKind::Honeycomb | LatticeKind::Voronoi => columns as usize,
        LatticeKind::File => unreachable!("a file lattice is not turned"),
    };
    let wide = LatticeDef { nx: Some(nx), spacing_m: None, angle_deg: 0.0, ..l.clone() };
    let mut g = generate(&wide, [bx0, by0, bx0 + columns * pitch, by0 + height])?;
    for p in 0..g.len() {
        let (u, v) = (g.x[p], g.y[p]);
        g.x[p] = cx + c * u - s * v;
        g.y[p] = cy + s * u + c * v;
    }
    // A turned grid has no row along x.
    g.crack_y_m = f64::NAN;
    Ok(g)
}

/// The holes and notches as shapes (holes first, in file order).
fn cutouts(d: &DomainDef) -> Result<(Vec<Shape>, Vec<Shape>), CoreError> {
    let mut holes = Vec::new();
    for (k, h) in d.holes.iter().enumerate() {
        let key = format!("domain.holes[{k}]");
        holes.push(match (&h.polygon_m, h.centre_m.is_some() || h.radius_m.is_some()) {
            (Some(p), false) => Shape::Polygon(polygon(&checked_corners(&key, p)?)),
            (None, true) => circle(&key, h)?,
            _ => return Err(CoreError::bad(&key, "give a centre_m and radius_m, or a polygon_m")),
        });
    }
    let mut notches = Vec::new();
    for (k, n) in d.notches.iter().enumerate() {
        let key = format!("domain.notches[{k}]");
        notches.push(match (&n.polygon_m, n.from_m, n.to_m, n.width_m) {
            (Some(p), None, None, None) => Shape::Polygon(polygon(&checked_corners(&key, p)?)),
            (None, Some(a), Some(b), Some(w)) if a.iter().chain(&b).all(|v| v.is_finite()) && a != b => Shape::Stadium { from: a, to: b, half_width_m: 0.5 * positive(&format!("{key}.width_m"), w)? },
            _ => return Err(CoreError::bad(&key, "give from_m, to_m (distinct, finite) and width_m, or a polygon_m")),
        });
    }
    Ok((holes, notches))
}

/// How near an edge of the domain's bounding box a node must lie to be on it: a quarter
/// spacing for a lattice whose rows run along the edges, whose edge nodes sit on them; a whole
/// spacing for a turned one, whose edge nodes scatter up to a spacing inside.
pub fn edge_tolerance_m(l: &LatticeDef, spacing_m: f64) -> f64 {
    if l.angle_deg.rem_euclid(90.0) == 0.0 {
        super::regions::EDGE_TOLERANCE_SPACINGS * spacing_m
    } else {
        super::regions::TURNED_EDGE_TOLERANCE_SPACINGS * spacing_m
    }
}

/// The network of a file lattice as a grid (checked: a file lattice has its network read), and
/// the moduli its file gives: per wall's ends, the beam's E over the bulk's.
fn file_grid(l: &LatticeDef, e_bulk_pa: f64) -> Result<(Grid, HashMap<(u32, u32), f64>), CoreError> {
    let net = l.file.as_ref().and_then(|f| f.loaded.as_ref()).ok_or_else(|| CoreError::bad("lattice.file", "the network's files were not read"))?;
    let (g, source) = crate::lattice::network::network_grid(net)?;
    let mut scale = HashMap::new();
    if !net.e_pa.is_empty() {
        for (w, &b) in g.walls.iter().zip(&source) {
            let e = net.e_pa[b as usize];
            if e.is_finite() {
                scale.insert((w.i, w.j), e / e_bulk_pa);
            }
        }
    }
    Ok((g, scale))
}

/// The file's moduli on the lattice's particle pairs: a wall of `segments` beams runs from its
/// first node through its inner particles (numbered after the grid's nodes, wall by wall) to its
/// second; `index` renumbers the regular grid's nodes to the carved grid's.
fn beam_scales(scale: &HashMap<(u32, u32), f64>, index: &[u32], grid: &Grid, segments: u32) -> HashMap<(u32, u32), f64> {
    let carved: HashMap<(u32, u32), f64> = scale
        .iter()
        .filter(|((i, j), _)| index[*i as usize] != u32::MAX && index[*j as usize] != u32::MAX)
        .map(|(&(i, j), &s)| ((index[i as usize].min(index[j as usize]), index[i as usize].max(index[j as usize])), s))
        .collect();
    let inner = segments.saturating_sub(1);
    let mut out = HashMap::new();
    for (w, wall) in grid.walls.iter().enumerate() {
        let Some(&s) = carved.get(&(wall.i.min(wall.j), wall.i.max(wall.j))) else { continue };
        let chain: Vec<u32> = std::iter::once(wall.i).chain((0..inner).map(|k| grid.len() as u32 + w as u32 * inner + k)).chain(std::iter::once(wall.j)).collect();
        for p in chain.windows(2) {
            out.insert((p[0].min(p[1]), p[0].max(p[1])), s);
        }
    }
    out
}

/// Build the specimen of `def`.
pub fn build(def: &SpecimenDef) -> Result<Built, CoreError> {
    let (material, alpha, time_step) = check_values(def, GridFrom::Generator)?;
    let is_file = def.lattice.kind == LatticeKind::File;
    let (from_file, file_scale) = if is_file {
        let (g, s) = file_grid(&def.lattice, material.e_pa)?;
        (Some(g), s)
    } else {
        (None, HashMap::new())
    };
    if !file_scale.is_empty() && matches!(def.fracture.psi0_from(), Psi0From::Preload | Psi0From::StaticLoad) {
        return Err(CoreError::bad("lattice.file", "a network with its own E_pa cannot go with fracture.psi0_from = \"preload\" or \"static-load\", which read Ψ with the bulk modulus: give psi0_j_m3"));
    }
    let (outline_pts, bbox, is_rect) = match &from_file {
        // A file network without a domain is its nodes' bounding box.
        Some(g) if def.domain.rectangle_m.is_none() && def.domain.polygon_m.is_none() => {
            let [x0, y0, x1, y1] = bounds(g);
            (vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], [x0, y0, x1, y1], true)
        }
        _ => outline(&def.domain)?,
    };
    let turned = def.lattice.angle_deg != 0.0;
    let regular = match from_file {
        Some(g) => g,
        None if turned => generate_turned(&def.lattice, bbox, &outline_pts)?,
        None => generate(&def.lattice, bbox)?,
    };
    let (holes, notches) = cutouts(&def.domain)?;
    let domain = Shape::Polygon(polygon(&outline_pts[..outline_pts.len() - 1]));
    let mut keep = vec![true; regular.len()];
    for (p, k) in keep.iter_mut().enumerate() {
        let q = node(&regular, p);
        // The generators fill the bounding box (a square grid's rows round to an odd count), so
        // a rectangle keeps every node; a polygon keeps those inside or on it.
        *k = ((is_rect && !turned && !is_file) || domain.holds(q)) && !holes.iter().chain(&notches).any(|s| s.holds_strictly(q));
    }
    for (k, s) in holes.iter().enumerate() {
        let inside = (0..regular.len()).filter(|&p| s.holds_strictly(node(&regular, p))).count();
        // A file's network may have its holes already (a generated specimen exported by
        // `brittle export`): the hole then only names them, for regions and cracks.
        if inside == 0 && !is_file {
            return Err(CoreError::bad(&format!("domain.holes[{k}]"), "removes no particle: it lies outside the domain or between the nodes"));
        }
    }
    for (k, s) in notches.iter().enumerate() {
        if !(0..regular.len()).any(|p| s.holds_strictly(node(&regular, p))) {
            return Err(CoreError::bad(&format!("domain.notches[{k}]"), "removes no particle: it lies outside the domain or is narrower than the spacing"));
        }
    }
    let (mut grid, mut index) = carve(&regular, &keep);
    if let Some(dis) = &def.disorder {
        super::disorder::apply_to_grid(dis, &mut grid)?;
    }
    // The uncut grid is kept only when its debris may have to go.
    let uncut = def.domain.debris_max_nodes.map(|_| grid.clone());
    let mut precracks = cut_precracks(def, &mut grid, &domain)?;
    if let (Some(uncut), Some(keep)) = (uncut, debris_of(def, &grid)) {
        // Cut again on the grid without its debris: the pre-cracks' walls are numbered anew.
        let (carved, second) = carve(&uncut, &keep);
        index.iter_mut().for_each(|i| *i = if *i == u32::MAX { u32::MAX } else { second[*i as usize] });
        grid = carved;
        precracks = cut_precracks(def, &mut grid, &domain)?;
    }
    let removed_nodes = regular.len() - grid.len();
    let regions = resolve(&def.regions, &grid, &holes, edge_tolerance_m(&def.lattice, grid.spacing_m))?;
    let made = Made { grid, regions, precracks, outline: outline_pts, cutouts: holes.iter().chain(&notches).map(|s| s.outline()).collect(), removed_nodes };
    assemble(def, made, (material, alpha, time_step), |grid, lattice| Ok((psi0_factors(def, lattice)?, beam_scales(&file_scale, &index, grid, def.lattice.segments()))))
}

/// What the construction has made before the lattice: the carved grid, cut, with its regions
/// and pre-cracks, the outline and cut-outs it draws, the nodes it took away.
struct Made {
    grid: Grid,
    regions: Vec<Region>,
    precracks: Vec<BuiltPreCrack>,
    outline: Vec<Point>,
    cutouts: Vec<Vec<Point>>,
    removed_nodes: usize,
}

/// Everything from the lattice on, the same for [`build`] and [`on_grid`]: the lattice, the
/// loads' u(t) (the critical openings read off the pre-cracks), the materials, the bonds' Ψ0
/// factors and stiffness scales (`scales`), and the checks of names and of one anchored body.
#[allow(clippy::type_complexity)]
fn assemble(def: &SpecimenDef, m: Made, (material, alpha, time_step): (Material, Alpha, TimeStep), scales: impl FnOnce(&Grid, &Lattice) -> Result<(Vec<f64>, HashMap<(u32, u32), f64>), CoreError>) -> Result<Built, CoreError> {
    let Made { grid, regions, precracks, outline, cutouts, removed_nodes } = m;
    let lattice = Lattice::from_grid_with(&grid, def.lattice.segments(), def.material.thickness_m, material.rho_kg_m3, def.numerics.mass_rule, alpha, def.lattice.element_spec())?;
    let opening = |key: &str, c: &CriticalOpeningDef| critical_opening_m(key, c, &precracks, &lattice, &material);
    let load_fns = def.loads.iter().enumerate().map(|(k, l)| time_fn(k, l, opening)).collect::<Result<Vec<_>, _>>()?;
    let material_of = materials_of(def, &grid, &regions, &lattice)?;
    let (psi0_factor, beam_scale) = scales(&grid, &lattice)?;
    let built = Built { beam_scale, psi0_factor, material_of, def: def.clone(), grid, lattice, regions, precracks, material, alpha, time_step, outline, cutouts, removed_nodes, load_fns };
    super::checks::check_references(&built)?;
    super::checks::check_one_body(&built)?;
    Ok(built)
}

/// The specimen of `def` on a grid built elsewhere, its pre-cracks already cut (the strip
/// scene's generated, perhaps perturbed, grid or its foam with the debris of its cut taken
/// away): the generator, the carving and the cutting are skipped, `regions` and `precracks`
/// are the grid's own node sets and cut walls, and everything from the lattice on (the loads'
/// openings, the materials, the checks of names and of one anchored body) is [`build`]'s.
/// `time_step` is the run's own (a strip scene may give Δt in seconds, which `numerics` cannot).
pub fn on_grid(def: &SpecimenDef, grid: Grid, regions: Vec<Region>, precracks: Vec<BuiltPreCrack>, time_step: TimeStep) -> Result<Built, CoreError> {
    let (material, alpha, _) = check_values(def, GridFrom::Given)?;
    let [x0, y0, x1, y1] = grid_bounds(&grid);
    let made = Made { grid, regions, precracks, outline: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]], cutouts: Vec::new(), removed_nodes: 0 };
    assemble(def, made, (material, alpha, time_step), |_, lattice| Ok((psi0_factors(def, lattice)?, HashMap::new())))
}

/// `c.factor` × the opening at which pre-crack `c.precrack` is critical in a Nilsson strip of
/// the lattice's height: v_c = h·K_c(1 − ν²)/(E·√(π·a)), the strip experiment's formula and
/// its count of a (cut walls × cell pitch), m.
fn critical_opening_m(key: &str, c: &CriticalOpeningDef, precracks: &[BuiltPreCrack], lat: &Lattice, m: &Material) -> Result<f64, CoreError> {
    let pc = precracks.iter().find(|p| p.name == c.precrack).ok_or_else(|| CoreError::bad(&format!("{key}.precrack"), format!("{:?} is not a pre-crack", c.precrack)))?;
    if !c.factor.is_finite() {
        return Err(CoreError::bad(&format!("{key}.factor"), format!("{} must be finite", c.factor)));
    }
    Ok(c.factor * crate::strip::nilsson_opening_m(lat.height_m, pc.length_m, m))
}

/// Each lattice particle's `[[materials]]` entry (0: the bulk): a grid node's from the regions
/// it is in, a honeycomb wall's inner particle's from the entry both the wall's ends share.
fn materials_of(def: &SpecimenDef, grid: &Grid, regions: &[Region], lat: &Lattice) -> Result<Vec<u16>, CoreError> {
    let mut of = vec![0u16; lat.particles()];
    for (k, m) in def.materials.iter().enumerate() {
        let key = format!("materials[{k}]");
        positive(&format!("{key}.E_pa"), m.e_pa)?;
        let Some(r) = regions.iter().find(|r| r.name == m.region) else {
            return Err(CoreError::bad(&format!("{key}.region"), format!("names no region (\"{}\")", m.region)));
        };
        if matches!(def.fracture.psi0_from(), Psi0From::Preload | Psi0From::StaticLoad) {
            return Err(CoreError::bad(&format!("{key}"), "cannot go with fracture.psi0_from = \"preload\" or \"static-load\", which read Ψ with the bulk modulus: give psi0_j_m3 or psi0_from = \"strip\""));
        }
        for &p in &r.nodes {
            of[p as usize] = k as u16 + 1;
        }
    }
    // Inner particles of a wall of `segments` beams: segments − 1 a wall, every wall's in order.
    let inner = (def.lattice.segments() as usize).saturating_sub(1);
    if inner > 0 {
        for (w, wall) in grid.walls.iter().enumerate() {
            let (a, b) = (of[wall.i as usize], of[wall.j as usize]);
            let m = if a == b { a } else { 0 };
            for s in 0..inner {
                of[grid.len() + w * inner + s] = m;
            }
        }
    }
    Ok(of)
}

/// Cut every pre-crack into `grid` and find its tip and front.
fn cut_precracks(def: &SpecimenDef, grid: &mut Grid, domain: &Shape) -> Result<Vec<BuiltPreCrack>, CoreError> {
    let mut out: Vec<BuiltPreCrack> = Vec::new();
    for (k, c) in def.precracks.iter().enumerate() {
        let key = format!("precracks.{}", if c.name.is_empty() { k.to_string() } else { c.name.clone() });
        if c.name.is_empty() || out.iter().any(|o| o.name == c.name) {
            return Err(CoreError::bad(&key, "each pre-crack needs a name of its own"));
        }
        let (mut from, mut to) = (c.from_m, c.to_m);
        if !from.iter().chain(&to).all(|v| v.is_finite()) || from == to {
            return Err(CoreError::bad(&key, "from_m and to_m must be distinct finite points"));
        }
        if c.snap_to_walls {
            let horizontal = from[1] == to[1];
            if !horizontal && from[0] != to[0] {
                return Err(CoreError::bad(&format!("{key}.snap_to_walls"), "snaps only a horizontal or a vertical pre-crack"));
            }
            let (axis, target) = if horizontal { (1, from[1]) } else { (0, from[0]) };
            let line = crate::lattice::nearest_wall_line_on(grid, axis, target);
            from[axis] = line;
            to[axis] = line;
        }
        if !domain.holds(to) {
            return Err(CoreError::bad(&format!("{key}.to_m"), format!("the tip ({}, {}) lies outside the domain", to[0], to[1])));
        }
        let walls: Vec<u32> = (0..grid.walls.len())
            .filter(|&w| cut_by(from, to, node(grid, grid.walls[w].i as usize), node(grid, grid.walls[w].j as usize)))
            .map(|w| w as u32)
            .collect();
        if walls.is_empty() {
            return Err(CoreError::bad(&key, "cuts no beam"));
        }
        let len = (to[0] - from[0]).hypot(to[1] - from[1]);
        let along = ((to[0] - from[0]) / len, (to[1] - from[1]) / len);
        let frame = CrackFrame { origin_m: (from[0], from[1]), along, across: (-along.1, along.0) };
        let tip_along_m = frame.coords((to[0], to[1])).0;
        let front0_m = (0..grid.walls.len())
            .filter(|&w| crosses_line(from, to, node(grid, grid.walls[w].i as usize), node(grid, grid.walls[w].j as usize)))
            .map(|w| {
                let wl = grid.walls[w];
                frame.coords((0.5 * (grid.x[wl.i as usize] + grid.x[wl.j as usize]), 0.5 * (grid.y[wl.i as usize] + grid.y[wl.j as usize]))).0
            })
            .filter(|&a| a > tip_along_m)
            .fold(f64::INFINITY, f64::min);
        for &w in &walls {
            grid.walls[w as usize].cut = true;
        }
        grid.cut_walls += walls.len();
        // A network has no cell pitch to count by: its pre-crack is as long as its segment.
        let length_m = if grid.kind == LatticeKind::File { (to[0] - from[0]).hypot(to[1] - from[1]) } else { pre_crack_length_m(grid.kind, walls.len(), grid.spacing_m) };
        out.push(BuiltPreCrack { name: c.name.clone(), from_m: from, to_m: to, walls, frame, tip_along_m, front0_m: if front0_m.is_finite() { front0_m } else { tip_along_m }, length_m });
    }
    Ok(out)
}

/// The nodes to keep when `domain.debris_max_nodes` takes away the pieces the pre-cracks cut
/// loose (`None`: nothing to take): every piece of the cut grid but the largest with at most
/// that many nodes. A larger loose piece is left for the one-body check to name.
fn debris_of(def: &SpecimenDef, grid: &Grid) -> Option<Vec<bool>> {
    let most = def.domain.debris_max_nodes?;
    let pieces = crate::lattice::Pieces::of_uncut_walls(grid);
    let keep: Vec<bool> = (0..grid.len()).map(|p| pieces.in_largest(p) || pieces.size_of(p) > most).collect();
    (!keep.iter().all(|&k| k)).then_some(keep)
}

/// The regular grid's bounding box, m (for messages).
pub fn grid_bounds(g: &Grid) -> [f64; 4] {
    bounds(g)
}

/// `b` on `grid`, the same topology with its nodes moved (a perturbed realisation): regions,
/// pre-cracks and their frames stay as decided on the regular grid, as the built-in
/// experiments keep theirs; the lattice is rebuilt from the moved nodes.
pub fn with_grid(b: &Built, grid: Grid) -> Result<Built, CoreError> {
    if grid.len() != b.grid.len() || grid.walls.len() != b.grid.walls.len() {
        return Err(CoreError::Topology("a moved grid must keep the specimen's nodes and walls".into()));
    }
    let d = &b.def;
    let lattice = Lattice::from_grid_with(&grid, d.lattice.segments(), d.material.thickness_m, b.material.rho_kg_m3, d.numerics.mass_rule, b.alpha, d.lattice.element_spec())?;
    let psi0_factor = psi0_factors(d, &lattice)?;
    Ok(Built { grid, lattice, psi0_factor, ..b.clone() })
}

/// The bonds' Ψ0 factors of the file's `[disorder]` (the same draw for bond k on every
/// realisation of one seed; the length scaling follows the moved beams).
fn psi0_factors(d: &SpecimenDef, lat: &Lattice) -> Result<Vec<f64>, CoreError> {
    match &d.disorder {
        Some(dis) => {
            let lengths: Vec<f64> = (0..lat.bonds()).map(|k| (lat.x[lat.bj[k] as usize] - lat.x[lat.bi[k] as usize]).hypot(lat.y[lat.bj[k] as usize] - lat.y[lat.bi[k] as usize])).collect();
            let mids: Vec<(f64, f64)> = (0..lat.bonds()).map(|k| lat.bond_midpoint(k)).collect();
            super::disorder::strength_factors(dis, &lengths, &mids)
        }
        None => Ok(vec![1.0; lat.bonds()]),
    }
}
