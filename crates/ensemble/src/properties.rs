//! `brittle properties`: a scene's or study's lattice measured by static tests of periodic
//! cells of it ([`brittle_core::properties`]), at each perturbation level over seeded
//! realisations, at several cell sizes so the size convergence is in the table.
//!
//! The cell has the scene's spacing (l0 = w/(nx − 1), or L = w/(nx·√3)), wall width, beams per
//! wall, material and mass rule. A regular lattice's constants are exact for any whole number of
//! repeat units, so its rows at every size agree to round-off; a perturbed cell's constants are
//! a sample whose mean converges and whose scatter falls with the cell's size.

use crate::perturb::{perturb_cell, RealisationKey};
use crate::scene_file::SceneKeys;
use crate::EnsembleError;
use brittle_core::properties::closed_form::{regular_honeycomb, regular_triangular, square_grid, Isotropic, WallTheory};
use brittle_core::properties::homogenize::effective_density_with;
use brittle_core::properties::{gradient_stiffness_with, honeycomb_cell, square_cell, Constants, PeriodicCell, Rotations, WaveSpeeds};
use brittle_core::{LatticeKind, MassRule, Material};
use rayon::prelude::*;
use serde::Serialize;

/// Cell sizes measured when none are asked for: repeat units across (the cells are about
/// square).
pub const DEFAULT_CELLS: [usize; 4] = [4, 8, 16, 32];

/// The smallest perturbed cell measured: fewer repeat units across leave the perturbation too
/// few walls to average over (and a node's images too close to each other).
pub const MIN_PERTURBED_CELLS: usize = 2;

/// What to measure: the lattice of one scene at several levels.
#[derive(Clone, Debug)]
pub struct Request {
    /// Grid family.
    pub kind: LatticeKind,
    /// l0 or L, m.
    pub spacing_m: f64,
    /// Honeycomb wall width over L.
    pub wall_width_over_l: f64,
    /// Beams per wall.
    pub wall_segments: u32,
    /// The walls' element.
    pub element: brittle_core::lattice::ElementSpec,
    /// The square or triangular grid's beams' width over l0, when the file gives one (their
    /// default: l0 and (√3/2)·l0).
    pub beam_width_over_l: Option<f64>,
    /// Bulk material.
    pub material: Material,
    /// Out-of-plane thickness B, m.
    pub thickness_m: f64,
    /// Mass rule.
    pub mass_rule: MassRule,
    /// Perturbation levels r̃Δ/l0.
    pub levels: Vec<f64>,
    /// Realisations per perturbed level.
    pub realisations: u32,
    /// Study seed of the realisations.
    pub seed: u64,
    /// Cell sizes, repeat units across.
    pub cells: Vec<usize>,
    /// A foam's seeds: realisation k is the foam of seed `seed + k` (the levels are then its
    /// regularity or jitter, for the table).
    pub voronoi: Option<brittle_core::lattice::voronoi::VoronoiSpec>,
}

/// Realisations of a foam measured when none are asked for.
pub const DEFAULT_FOAM_REALISATIONS: u32 = 10;

impl Request {
    /// The lattice of a strip scene file's keys, at `levels` (the scene's own perturbation when
    /// empty).
    pub fn from_scene(keys: &SceneKeys, path: &str, levels: Vec<f64>, realisations: u32, seed: u64, cells: Vec<usize>) -> Result<Request, EnsembleError> {
        let built = keys.build(path, None)?;
        let s = &built.scene;
        let wall_width_over_l = keys.wall_width_over_l;
        let levels = if levels.is_empty() { vec![keys.perturbation] } else { levels };
        for &c in &cells {
            if c < MIN_PERTURBED_CELLS {
                return Err(EnsembleError::bad(path, "--cells", format!("{c} repeat units across is too small to measure (at least {MIN_PERTURBED_CELLS})")));
            }
        }
        Ok(Request {
            kind: s.grid.kind,
            spacing_m: s.grid.spacing_m,
            wall_width_over_l,
            wall_segments: s.wall_segments,
            element: s.element,
            beam_width_over_l: None,
            material: s.material,
            thickness_m: s.thickness_m,
            mass_rule: s.mass_rule,
            levels,
            realisations: realisations.max(1),
            seed,
            cells: if cells.is_empty() { DEFAULT_CELLS.to_vec() } else { cells },
            voronoi: None,
        })
    }

    /// The lattice of a specimen file: its kind, spacing, walls, material and mass rule; a
    /// foam's periodic cells are drawn with its `[lattice.voronoi]` keys.
    pub fn from_specimen(built: &brittle_core::specimen::Built, path: &str, realisations: Option<u32>, cells: Vec<usize>) -> Result<Request, EnsembleError> {
        let d = &built.def;
        for &c in &cells {
            if c < MIN_PERTURBED_CELLS {
                return Err(EnsembleError::bad(path, "--cells", format!("{c} repeat units across is too small to measure (at least {MIN_PERTURBED_CELLS})")));
            }
        }
        let voronoi = match &d.lattice.voronoi {
            Some(v) => Some(brittle_core::specimen::voronoi_spec(v).map_err(|e| EnsembleError::bad(path, "lattice.voronoi", e.to_string()))?),
            None => None,
        };
        let level = match voronoi.as_ref().map(|v| &v.seeds) {
            Some(brittle_core::lattice::voronoi::SeedRule::HardCore { regularity }) => *regularity,
            Some(brittle_core::lattice::voronoi::SeedRule::Jittered { amplitude }) => *amplitude,
            Some(brittle_core::lattice::voronoi::SeedRule::Given(_)) => {
                return Err(EnsembleError::bad(path, "lattice.voronoi.seeds", "a foam of seeds from a file does not repeat: brittle properties draws periodic foams (give hard-core, jittered or poisson seeds)"));
            }
            _ => 0.0,
        };
        let seed = voronoi.as_ref().map(|v| v.seed).unwrap_or(0);
        Ok(Request {
            kind: d.lattice.kind,
            spacing_m: built.grid.spacing_m,
            wall_width_over_l: built.grid.walls.first().map(|w| w.width_m / built.grid.spacing_m).unwrap_or(d.lattice.width_over_l()),
            wall_segments: d.lattice.segments(),
            element: d.lattice.element_spec(),
            beam_width_over_l: d.lattice.wall_width_over_l.filter(|_| matches!(d.lattice.kind, LatticeKind::Square | LatticeKind::Triangular)),
            material: built.material,
            thickness_m: d.material.thickness_m,
            mass_rule: d.numerics.mass_rule,
            levels: vec![level],
            realisations: if voronoi.is_some() { realisations.unwrap_or(DEFAULT_FOAM_REALISATIONS).max(1) } else { 1 },
            seed,
            cells: if cells.is_empty() { DEFAULT_CELLS.to_vec() } else { cells },
            voronoi,
        })
    }

    /// True when `other` measures the same lattice (the sweep may vary keys the lattice does
    /// not depend on, such as α or the damping).
    pub fn same_lattice(&self, other: &Request) -> bool {
        self.kind == other.kind
            && self.spacing_m == other.spacing_m
            && self.wall_width_over_l == other.wall_width_over_l
            && self.wall_segments == other.wall_segments
            && self.element == other.element
            && self.beam_width_over_l == other.beam_width_over_l
            && self.material == other.material
            && self.thickness_m == other.thickness_m
            && self.mass_rule == other.mass_rule
            && self.levels == other.levels
            && self.cells == other.cells
            && self.realisations == other.realisations
    }

    /// The regular periodic cell `n` repeat units across.
    pub fn cell(&self, n: usize) -> Result<PeriodicCell, brittle_core::CoreError> {
        let mut cell = self.cell_of_default_beams(n)?;
        if let Some(w) = self.beam_width_over_l {
            cell.walls.iter_mut().for_each(|wall| wall.width_m = w * self.spacing_m);
        }
        Ok(cell)
    }

    fn cell_of_default_beams(&self, n: usize) -> Result<PeriodicCell, brittle_core::CoreError> {
        match self.kind {
            LatticeKind::Square => square_cell(n, n, self.spacing_m),
            // Rows of pitch 1.5 L against cells of √3 L: the even row count nearest a square.
            LatticeKind::Honeycomb => {
                let rows = ((n as f64 * 3f64.sqrt() / 1.5 / 2.0).round() as usize).max(1) * 2;
                honeycomb_cell(n, rows, self.spacing_m, self.wall_width_over_l)
            }
            LatticeKind::Triangular => {
                // Rows of pitch (√3/2)·l0: the even row count nearest a square.
                let rows = ((n as f64 / brittle_core::lattice::triangular::ROW_PITCH_OVER_L0 / 2.0).round() as usize).max(1) * 2;
                brittle_core::properties::triangular_cell(n, rows, self.spacing_m)
            }
            LatticeKind::File => Err(brittle_core::CoreError::bad("lattice", "a network read from a file has no periodic cell to measure: brittle properties measures generated lattices")),
            LatticeKind::Voronoi => Err(brittle_core::CoreError::bad("lattice", "a Voronoi foam has no periodic cell: its moduli are measured on a specimen (brittle properties SPECIMEN)")),
        }
    }
}

/// What one cell measures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Measured {
    /// Young's modulus along x (the crack's direction), Pa.
    pub e1_pa: f64,
    /// Young's modulus along y, Pa.
    pub e2_pa: f64,
    /// Poisson's ratio ν12.
    pub nu12: f64,
    /// Poisson's ratio ν21.
    pub nu21: f64,
    /// Shear modulus, Pa.
    pub g12_pa: f64,
    /// Mass per volume over the bulk density (the relative density of a cellular lattice).
    pub relative_density: f64,
    /// Longitudinal wave speed along x, m/s (rotations free).
    pub c1_x_m_s: f64,
    /// Shear wave speed along x, m/s (rotations free).
    pub c2_x_m_s: f64,
    /// Longitudinal wave speed along y, m/s.
    pub c1_y_m_s: f64,
    /// Shear wave speed along y, m/s.
    pub c2_y_m_s: f64,
    /// Shear wave speed along x with rotations held (a large rotational inertia), m/s.
    pub c2_x_held_m_s: f64,
    /// Shear wave speed along y with rotations held, m/s.
    pub c2_y_held_m_s: f64,
}

impl Measured {
    const FIELDS: usize = 12;

    fn to_array(self) -> [f64; Self::FIELDS] {
        [self.e1_pa, self.e2_pa, self.nu12, self.nu21, self.g12_pa, self.relative_density, self.c1_x_m_s, self.c2_x_m_s, self.c1_y_m_s, self.c2_y_m_s, self.c2_x_held_m_s, self.c2_y_held_m_s]
    }

    fn from_array(a: [f64; Self::FIELDS]) -> Measured {
        let [e1_pa, e2_pa, nu12, nu21, g12_pa, relative_density, c1_x_m_s, c2_x_m_s, c1_y_m_s, c2_y_m_s, c2_x_held_m_s, c2_y_held_m_s] = a;
        Measured { e1_pa, e2_pa, nu12, nu21, g12_pa, relative_density, c1_x_m_s, c2_x_m_s, c1_y_m_s, c2_y_m_s, c2_x_held_m_s, c2_y_held_m_s }
    }
}

/// Measure one periodic cell.
pub fn measure_cell(req: &Request, cell: &PeriodicCell) -> Result<Measured, brittle_core::CoreError> {
    let free = gradient_stiffness_with(cell, req.wall_segments, req.element, &req.material, req.thickness_m, Rotations::Free)?;
    let held = gradient_stiffness_with(cell, req.wall_segments, req.element, &req.material, req.thickness_m, Rotations::Held)?;
    let c = Constants::from_stiffness(&free)?;
    let rho = effective_density_with(cell, &req.material, req.mass_rule, req.element.element);
    let w = WaveSpeeds::from_stiffness(&free, rho);
    let h = WaveSpeeds::from_stiffness(&held, rho);
    Ok(Measured {
        e1_pa: c.e1_pa,
        e2_pa: c.e2_pa,
        nu12: c.nu12,
        nu21: c.nu21,
        g12_pa: c.g12_pa,
        relative_density: rho / req.material.rho_kg_m3,
        c1_x_m_s: w.c1_x_m_s,
        c2_x_m_s: w.c2_x_m_s,
        c1_y_m_s: w.c1_y_m_s,
        c2_y_m_s: w.c2_y_m_s,
        c2_x_held_m_s: h.c2_x_m_s,
        c2_y_held_m_s: h.c2_y_m_s,
    })
}

/// One row of the table: a level at a cell size, over its realisations.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// r̃Δ/l0.
    pub level: f64,
    /// Repeat units across the cell.
    pub cells_across: usize,
    /// Nodes of the cell (before walls are split).
    pub nodes: usize,
    /// Realisations measured.
    pub realisations: u32,
    /// Realised mean |Δ| over the realisations, in spacings.
    pub level_realised: f64,
    /// Means.
    pub mean: Measured,
    /// Sample standard deviations (zero for one realisation).
    pub sd: Measured,
}

/// Measure every level at every cell size. Realisation k of a level is keyed by (seed, lattice,
/// level, k): the same draws for any thread count.
pub fn measure(req: &Request, path: &str) -> Result<Vec<Row>, EnsembleError> {
    if let Some(spec) = &req.voronoi {
        return measure_foam(req, spec, path);
    }
    let mut rows = Vec::new();
    for &level in &req.levels {
        for &n in &req.cells {
            let base = req.cell(n).map_err(|e| EnsembleError::of_core(path, "lattice", e))?;
            let count = if level == 0.0 { 1 } else { req.realisations };
            let each: Vec<Result<(Measured, f64), EnsembleError>> = (0..count)
                .into_par_iter()
                .map(|k| {
                    let key = RealisationKey { study_seed: req.seed, kind: req.kind, level, index: k };
                    let (cell, realised) = perturb_cell(&base, level, &key).map_err(|e| EnsembleError::bad(path, "perturbation", e))?;
                    let m = measure_cell(req, &cell).map_err(|e| EnsembleError::of_core(path, "lattice", e))?;
                    Ok((m, realised))
                })
                .collect();
            let each: Vec<(Measured, f64)> = each.into_iter().collect::<Result<_, _>>()?;
            let arrays: Vec<[f64; Measured::FIELDS]> = each.iter().map(|(m, _)| m.to_array()).collect();
            let (mean, sd) = mean_sd(&arrays);
            rows.push(Row {
                level,
                cells_across: n,
                nodes: base.len(),
                realisations: count,
                level_realised: each.iter().map(|e| e.1).sum::<f64>() / count as f64,
                mean: Measured::from_array(mean),
                sd: Measured::from_array(sd),
            });
        }
    }
    Ok(rows)
}

/// A foam at every cell size: realisation k the periodic foam of seed `spec.seed + k`.
fn measure_foam(req: &Request, spec: &brittle_core::lattice::voronoi::VoronoiSpec, path: &str) -> Result<Vec<Row>, EnsembleError> {
    let mut rows = Vec::new();
    for &n in &req.cells {
        let rows_n = ((n as f64 * 3f64.sqrt() / 1.5 / 2.0).round() as usize).max(1) * 2;
        let each: Vec<Result<(Measured, usize), EnsembleError>> = (0..req.realisations)
            .into_par_iter()
            .map(|k| {
                let s = brittle_core::lattice::voronoi::VoronoiSpec { seed: spec.seed.wrapping_add(k as u64), ..spec.clone() };
                let width = req.wall_width_over_l * req.spacing_m;
                let cell = brittle_core::lattice::voronoi::voronoi_cell(&s, n, rows_n, req.spacing_m, width).map_err(|e| EnsembleError::bad(path, "lattice.voronoi", e.to_string()))?;
                Ok((measure_cell(req, &cell).map_err(|e| EnsembleError::of_core(path, "lattice", e))?, cell.len()))
            })
            .collect();
        let each: Vec<(Measured, usize)> = each.into_iter().collect::<Result<_, _>>()?;
        let arrays: Vec<[f64; Measured::FIELDS]> = each.iter().map(|(m, _)| m.to_array()).collect();
        let (mean, sd) = mean_sd(&arrays);
        rows.push(Row {
            level: req.levels[0],
            cells_across: n,
            nodes: each.iter().map(|e| e.1).sum::<usize>() / each.len(),
            realisations: req.realisations,
            level_realised: req.levels[0],
            mean: Measured::from_array(mean),
            sd: Measured::from_array(sd),
        });
    }
    Ok(rows)
}

fn mean_sd<const N: usize>(xs: &[[f64; N]]) -> ([f64; N], [f64; N]) {
    use statrs::statistics::Statistics;
    let col = |k: usize| xs.iter().map(|x| x[k]).collect::<Vec<f64>>();
    let mean = std::array::from_fn(|k| col(k).mean());
    let sd = std::array::from_fn(|k| if xs.len() > 1 { col(k).std_dev() } else { 0.0 });
    (mean, sd)
}

/// A closed form the regular lattice is checked against, by name.
#[derive(Clone, Debug, Serialize)]
pub struct ClosedForm {
    /// Which theory.
    pub name: &'static str,
    /// Young's modulus, Pa.
    pub e_pa: f64,
    /// Poisson's ratio.
    pub nu: f64,
    /// Shear modulus, Pa.
    pub g_pa: f64,
}

/// The closed forms for the request's regular lattice: the discrete wall of its beams per wall,
/// Timoshenko and Euler–Bernoulli walls, Gibson & Ashby's bending-only honeycomb; the square
/// grid by construction.
pub fn closed_forms(req: &Request) -> Vec<ClosedForm> {
    let m = &req.material;
    let f = |name, c: Isotropic| ClosedForm { name, e_pa: c.e_pa, nu: c.nu, g_pa: c.g_pa };
    match req.kind {
        LatticeKind::Voronoi | LatticeKind::File => vec![],
        // The reference of axial springs alone at this beam width (the beams' shear and bending
        // stiffen it and lower ν).
        // The reference of axial springs alone at this beam width (the beams' shear and bending
        // stiffen it and lower ν), after the exact form of this element.
        LatticeKind::Triangular => {
            let t = req.beam_width_over_l.unwrap_or(brittle_core::lattice::triangular::ROW_PITCH_OVER_L0);
            let central = regular_triangular(m.e_pa, 0.0, t);
            vec![f("this element (exact)", regular_triangular(m.e_pa, shear_of(req, t), t)), ClosedForm { name: "central forces only (axial springs)", e_pa: central.e_pa, nu: central.nu, g_pa: central.g_pa }]
        }
        LatticeKind::Square => {
            let t = req.beam_width_over_l.unwrap_or(1.0);
            vec![f("square grid by construction", square_grid(m.e_pa, shear_of(req, t), t))]
        }
        LatticeKind::Honeycomb => {
            let t = req.wall_width_over_l;
            let exact = match req.element.element {
                brittle_core::lattice::Element::Paper => WallTheory::Beams(req.wall_segments),
                brittle_core::lattice::Element::Frame => WallTheory::Frame(req.element.kappa),
            };
            vec![
                f("this discretization (exact)", regular_honeycomb(m.e_pa, m.nu, t, exact)),
                f("Timoshenko walls (GA, κ = 1)", regular_honeycomb(m.e_pa, m.nu, t, WallTheory::Timoshenko)),
                f("Euler-Bernoulli walls", regular_honeycomb(m.e_pa, m.nu, t, WallTheory::EulerBernoulli)),
                f("Gibson-Ashby (bending only)", regular_honeycomb(m.e_pa, m.nu, t, WallTheory::BendingOnly)),
            ]
        }
    }
}

/// The shear modulus the request's element carries in ζ for beams `t_over_l0`·l0 wide and l0
/// long: the material's G, or the frame member's series of shear and bending.
fn shear_of(req: &Request, t_over_l0: f64) -> f64 {
    let m = &req.material;
    req.element.shear_over_axial(m.e_pa, m.g_pa(), req.spacing_m, t_over_l0 * req.spacing_m) * m.e_pa
}
