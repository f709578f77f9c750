//! Lattices: where the particles sit and which pairs are joined by beams.
//!
//! A lattice is built in two stages so that perturbed grids can come from outside `core`:
//! a [`Grid`] (nodes, walls, cells, edge flags, the pre-crack cut) is generated
//! regular, may get new node positions (checked by [`Grid::with_positions`]), and is then
//! turned into a [`Lattice`] of particles and bonds (walls split into `wall_segments` beams).

pub mod honeycomb;
pub mod network;
pub mod square;
pub mod triangular;
pub mod voronoi;

use crate::error::CoreError;

/// Which family of grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LatticeKind {
    /// Rectangular continuum grid, bonds along grid lines.
    Square,
    /// Pointy-top regular hexagons, vertical walls.
    Honeycomb,
    /// Particles in rows of equilateral triangles, six neighbours each: the isotropic
    /// continuum lattice ([`triangular`]).
    Triangular,
    /// Voronoi cells of seeded points ([`voronoi`]): an irregular cellular network of
    /// three-wall junctions, walls that bend like a honeycomb's.
    Voronoi,
    /// A network of nodes and beams read from a file (`kind = "file"`, [`network`]): a
    /// skeleton from a scan, a fibre network, another generator's foam.
    File,
}

impl LatticeKind {
    /// Lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            LatticeKind::Square => "square",
            LatticeKind::Honeycomb => "honeycomb",
            LatticeKind::Voronoi => "voronoi",
            LatticeKind::Triangular => "triangular",
            LatticeKind::File => "file",
        }
    }
}

/// One wall (grid edge) between two nodes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wall {
    /// First node.
    pub i: u32,
    /// Second node.
    pub j: u32,
    /// In-plane width h of the beam, m.
    pub width_m: f64,
    /// True when this wall lies on the crack line and is cut by the pre-crack.
    pub cut: bool,
    /// True when the wall crosses the crack line (a candidate for the pre-crack).
    pub crosses_crack_line: bool,
}

/// Generated grid before segmentation, with its topology and boundary information.
#[derive(Clone, Debug)]
pub struct Grid {
    /// Grid family.
    pub kind: LatticeKind,
    /// Node x positions, m.
    pub x: Vec<f64>,
    /// Node y positions, m.
    pub y: Vec<f64>,
    /// Walls between nodes.
    pub walls: Vec<Wall>,
    /// Cells as counter-clockwise node loops, flattened: `cell_nodes[cell_start[c]..cell_start[c+1]]`.
    pub cell_start: Vec<u32>,
    /// Node indices of all cells.
    pub cell_nodes: Vec<u32>,
    /// Per node: on the bottom edge (geometry: the strip clamps these, a perturbation slides
    /// them along the edge).
    pub bottom_edge: Vec<bool>,
    /// Per node: on the top edge.
    pub top_edge: Vec<bool>,
    /// Nominal spacing: l0 for square grids, the wall length L for honeycombs, m.
    pub spacing_m: f64,
    /// y of the crack line, m.
    pub crack_y_m: f64,
    /// Modelled height (2h), m.
    pub height_m: f64,
    /// Modelled width, m.
    pub width_m: f64,
    /// x of the initial crack tip (first intact wall crossing the crack line), m.
    pub tip0_x_m: f64,
    /// Pre-crack length a0, m.
    pub a0_m: f64,
    /// Number of walls cut by the pre-crack.
    pub cut_walls: usize,
}

impl Grid {
    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True for an empty grid.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Nodes of cell `c`.
    pub fn cell(&self, c: usize) -> &[u32] {
        &self.cell_nodes[self.cell_start[c] as usize..self.cell_start[c + 1] as usize]
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.cell_start.len() - 1
    }

    /// Per wall, the cells it borders ([`crate::cluster::NO_CELL`] on a grid edge).
    pub fn wall_cells(&self) -> Vec<[u32; 2]> {
        let index: std::collections::HashMap<(u32, u32), usize> =
            self.walls.iter().enumerate().map(|(k, w)| ((w.i.min(w.j), w.i.max(w.j)), k)).collect();
        let mut out = vec![[crate::cluster::NO_CELL; 2]; self.walls.len()];
        for c in 0..self.cells() {
            let loop_ = self.cell(c);
            for k in 0..loop_.len() {
                let (a, b) = (loop_[k], loop_[(k + 1) % loop_.len()]);
                if let Some(&w) = index.get(&(a.min(b), a.max(b))) {
                    let slot = if out[w][0] == crate::cluster::NO_CELL { 0 } else { 1 };
                    out[w][slot] = c as u32;
                }
            }
        }
        out
    }

    /// Signed area of cell `c` (positive when counter-clockwise), m².
    pub fn cell_area(&self, c: usize) -> f64 {
        polygon_area(self.cell(c), &self.x, &self.y)
    }

    /// The same topology with new node positions, checked: no cell may invert and no wall may be
    /// shorter than 0.25 of the nominal spacing.
    pub fn with_positions(&self, x: Vec<f64>, y: Vec<f64>) -> Result<Grid, CoreError> {
        if x.len() != self.len() || y.len() != self.len() {
            return Err(CoreError::Topology(format!(
                "{} positions given for a grid of {} nodes",
                x.len().min(y.len()),
                self.len()
            )));
        }
        let mut g = self.clone();
        g.x = x;
        g.y = y;
        g.check_topology()?;
        Ok(g)
    }

    /// Every wall `w`·spacing wide when `w` is given (the square and triangular grids' beams at
    /// another density), the grid as it is otherwise.
    pub fn with_wall_width_over_l(mut self, w: Option<f64>) -> Grid {
        if let Some(w) = w {
            let t = w * self.spacing_m;
            self.walls.iter_mut().for_each(|wall| wall.width_m = t);
        }
        self
    }

    /// Check that every cell keeps its orientation and no wall is too short.
    pub fn check_topology(&self) -> Result<(), CoreError> {
        if let Some(p) = (0..self.len()).find(|&p| !(self.x[p].is_finite() && self.y[p].is_finite())) {
            return Err(CoreError::Topology(format!("node {p} has a non-finite position")));
        }
        // A file's network keeps its own short beams (the time step follows them); the
        // generated lattices' walls never fall below a quarter of the spacing.
        let min_len = if self.kind == LatticeKind::File { 0.0 } else { 0.25 * self.spacing_m };
        for (k, w) in self.walls.iter().enumerate() {
            let l = (self.x[w.j as usize] - self.x[w.i as usize]).hypot(self.y[w.j as usize] - self.y[w.i as usize]);
            if l == 0.0 {
                return Err(CoreError::Topology(format!("wall {k} has zero length")));
            }
            if l < min_len {
                return Err(CoreError::Topology(format!(
                    "wall {k} is {:.3} of the spacing long, below the 0.25 limit",
                    l / self.spacing_m
                )));
            }
        }
        for c in 0..self.cells() {
            // A foam's cells may have a slightly reflex corner where a short wall was merged into
            // one junction; what must not happen there is a wall crossing another of its cell.
            let shape_ok = match self.kind {
                LatticeKind::Voronoi | LatticeKind::File => is_simple_loop(self.cell(c), &self.x, &self.y),
                _ => is_simple_convexish(self.cell(c), &self.x, &self.y),
            };
            if self.cell_area(c) <= 0.0 || !shape_ok {
                return Err(CoreError::Topology(format!("cell {c} is inverted")));
            }
        }
        Ok(())
    }
}

/// Shoelace area of a polygon given by node indices.
pub fn polygon_area(nodes: &[u32], x: &[f64], y: &[f64]) -> f64 {
    let n = nodes.len();
    let mut a = 0.0;
    for k in 0..n {
        let p = nodes[k] as usize;
        let q = nodes[(k + 1) % n] as usize;
        a += x[p] * y[q] - x[q] * y[p];
    }
    0.5 * a
}

/// The loop does not cross itself (`geo`'s polygon validation).
fn is_simple_loop(nodes: &[u32], x: &[f64], y: &[f64]) -> bool {
    use geo::Validation;
    let ring: Vec<(f64, f64)> = nodes.iter().map(|&p| (x[p as usize], y[p as usize])).collect();
    geo::Polygon::new(geo::LineString::from(ring), vec![]).is_valid()
}

/// Every corner of the loop turns the same way (counter-clockwise): no inverted corner.
/// Perturbed cells of the levels in use stay convex; a reflex corner means a wall has crossed
/// over its neighbour, which changes the topology.
fn is_simple_convexish(nodes: &[u32], x: &[f64], y: &[f64]) -> bool {
    let n = nodes.len();
    (0..n).all(|k| {
        let a = nodes[k] as usize;
        let b = nodes[(k + 1) % n] as usize;
        let c = nodes[(k + 2) % n] as usize;
        let cross = (x[b] - x[a]) * (y[c] - y[b]) - (y[b] - y[a]) * (x[c] - x[b]);
        cross > 0.0
    })
}

/// How particle masses are lumped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MassRule {
    /// Continuum grids: ¼ of each adjacent cell's area × ρ·B (exact specimen mass).
    /// Honeycombs: half of each wall's mass to each end.
    Cell,
    /// Paper eq. (6) as printed: m_i = ½ Σ ρ·A·l over the bonds of i.
    Paper,
}

/// Which element joins two nodes: the paper's beam or the exact frame member.
///
/// Both are written in the same strains (paper eq. (1): stretch ε, shear ζ of the chord against
/// the mean rotation, curvature κ), which are exactly invariant under rigid motion. A wall of
/// the paper's beam has a constant curvature and takes its bending energy at the midpoint, so a
/// wall in double curvature (the S-shaped wall of a honeycomb) has no bending compliance at
/// all. The frame member is the two-node Timoshenko element, exact for a wall loaded at its
/// ends: its symmetric end rotation (relative to the chord) sees the series of the wall's shear
/// and its antisymmetric bending, 12EI/((1 + Φ)L) with Φ = 12EI/(κGAL²), which in the paper's
/// strains is the shear stiffness GA replaced by κGA·Φ/(1 + Φ); the uniform bending EI/L and
/// the axial EA/L are the paper's own. With κ = 1 it is the paper's wall of n beams as n → ∞.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Element {
    /// Paper eq. (1): one beam, shear stiffness GA, bending at the midpoint.
    #[default]
    Paper,
    /// The exact two-node Timoshenko frame member (one per wall).
    Frame,
}

impl Element {
    /// Lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Element::Paper => "paper",
            Element::Frame => "frame",
        }
    }
}

/// Shear correction factor κ of the frame element unless the file says: 1, the paper's
/// element's own shear stiffness GA (so that the frame wall is the limit of n paper beams).
pub const FRAME_SHEAR_FACTOR: f64 = 1.0;

/// The element of a lattice with its shear factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ElementSpec {
    /// The element.
    pub element: Element,
    /// Shear correction factor κ ∈ (0, 1] (the frame element's; the paper's uses GA).
    pub kappa: f64,
}

impl Default for ElementSpec {
    fn default() -> Self {
        ElementSpec { element: Element::Paper, kappa: FRAME_SHEAR_FACTOR }
    }
}

impl ElementSpec {
    /// The shear stiffness over the axial one, GA/EA, that a bond of length `l_m` and width
    /// `h_m` carries in the paper's strains: G/E for the paper's beam; for the frame member
    /// 1/(1/(κG) + L²/(E h²)) / E (the series of shear and antisymmetric bending, per area).
    pub fn shear_over_axial(&self, e_pa: f64, g_pa: f64, l_m: f64, h_m: f64) -> f64 {
        match self.element {
            Element::Paper => g_pa / e_pa,
            Element::Frame => {
                // 12EI/L² per area A = h·B is E·h²/L².
                let bending = e_pa * h_m * h_m / (l_m * l_m);
                1.0 / (e_pa / (self.kappa * g_pa) + e_pa / bending)
            }
        }
    }
}

/// Rotational inertia factor: J_i = α·m_i.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Alpha {
    /// A fixed α in m² (the paper: 1e-3).
    Fixed(f64),
    /// l0²/6 for continuum grids, L²/12 for walls.
    Physical,
}

/// A lattice of particles joined by beams, ready for the solver.
#[derive(Clone, Debug)]
pub struct Lattice {
    /// Grid family.
    pub kind: LatticeKind,
    /// Particle reference x, m.
    pub x: Vec<f64>,
    /// Particle reference y, m.
    pub y: Vec<f64>,
    /// Bond first particle.
    pub bi: Vec<u32>,
    /// Bond second particle.
    pub bj: Vec<u32>,
    /// Bond in-plane width h, m.
    pub bh: Vec<f64>,
    /// Per particle: on the bottom edge.
    pub bottom_edge: Vec<bool>,
    /// Per particle: on the top edge.
    pub top_edge: Vec<bool>,
    /// Particle mass, kg.
    pub mass_kg: Vec<f64>,
    /// Rotational inertia factor actually used, m² per particle (J = α·m).
    pub alpha_m2: Vec<f64>,
    /// Geometry summary copied from the grid.
    pub spacing_m: f64,
    /// y of the crack line, m.
    pub crack_y_m: f64,
    /// Modelled height 2h, m.
    pub height_m: f64,
    /// Modelled width, m.
    pub width_m: f64,
    /// x of the initial crack tip, m.
    pub tip0_x_m: f64,
    /// Pre-crack length a0, m.
    pub a0_m: f64,
    /// Width of the crack-tip band (half), m.
    pub row_pitch_m: f64,
    /// Per bond: the grid cells it borders (a wall's segments all border the wall's cells).
    pub bond_cells: Vec<[u32; 2]>,
    /// Cells of the grid.
    pub cells: usize,
    /// Cells bordered by the walls the pre-crack (or notch) cut: where the crack starts.
    pub precrack_cells: Vec<u32>,
    /// Reference midpoints (x, y) of the cut walls, m.
    pub precrack_midpoints: Vec<(f64, f64)>,
    /// The element every bond is, with its shear factor.
    pub element: ElementSpec,
}

impl Lattice {
    /// Build particles and bonds from a grid: cut walls are left out, every wall is split into
    /// `segments` equal beams, masses follow `mass_rule`; the paper's element.
    pub fn from_grid(grid: &Grid, segments: u32, thickness_m: f64, rho_kg_m3: f64, mass_rule: MassRule, alpha: Alpha) -> Result<Lattice, CoreError> {
        Lattice::from_grid_with(grid, segments, thickness_m, rho_kg_m3, mass_rule, alpha, ElementSpec::default())
    }

    /// [`Lattice::from_grid`] with the element named. Frame walls are one element each, their
    /// mass lumped half to each end on every kind (a grid of frame walls is a cellular solid,
    /// not a continuum), and `Alpha::Physical` gives each node the rotary inertia of its half
    /// walls about it, Σ (m_w/2)·(L_w² + t_w²)/12, wall by wall (so it keeps its meaning on an
    /// irregular lattice; the paper's element keeps one α from the nominal spacing).
    pub fn from_grid_with(grid: &Grid, segments: u32, thickness_m: f64, rho_kg_m3: f64, mass_rule: MassRule, alpha: Alpha, element: ElementSpec) -> Result<Lattice, CoreError> {
        if element.element == Element::Frame && segments != 1 {
            return Err(CoreError::bad("lattice.wall_segments", format!("{segments}: a frame wall is one element (element = \"frame\" is exact for a wall loaded at its ends); give wall_segments = 1 or leave it out")));
        }
        if !(element.kappa > 0.0 && element.kappa <= 1.0) {
            return Err(CoreError::bad("lattice.kappa", format!("{}: the shear factor must lie in (0, 1]", element.kappa)));
        }
        if segments == 0 {
            return Err(CoreError::Invalid("wall_segments must be at least 1".into()));
        }
        if grid.kind == LatticeKind::Square && segments != 1 && element.element == Element::Paper {
            return Err(CoreError::Invalid("wall_segments applies to honeycombs only".into()));
        }
        let mut x = grid.x.clone();
        let mut y = grid.y.clone();
        let mut cb = grid.bottom_edge.clone();
        let mut ct = grid.top_edge.clone();
        let (mut bi, mut bj, mut bh) = (Vec::new(), Vec::new(), Vec::new());
        let wall_cells = grid.wall_cells();
        let mut bond_cells = Vec::new();
        let mut precrack_cells = Vec::new();
        let mut precrack_midpoints = Vec::new();
        // Every segment with its width, cut ones included: they still carry material.
        let mut all_segments: Vec<(u32, u32, f64)> = Vec::with_capacity(grid.walls.len() * segments as usize);
        for (wk, w) in grid.walls.iter().enumerate() {
            if w.cut {
                precrack_cells.extend(wall_cells[wk].iter().copied().filter(|&c| c != crate::cluster::NO_CELL));
            }
            let (xi, yi, xj, yj) = (grid.x[w.i as usize], grid.y[w.i as usize], grid.x[w.j as usize], grid.y[w.j as usize]);
            let mut prev = w.i;
            for s in 0..segments {
                let next = if s + 1 == segments {
                    w.j
                } else {
                    let t = (s + 1) as f64 / segments as f64;
                    x.push(xi + t * (xj - xi));
                    y.push(yi + t * (yj - yi));
                    cb.push(false);
                    ct.push(false);
                    (x.len() - 1) as u32
                };
                all_segments.push((prev, next, w.width_m));
                // A cut wall loses its middle segment, so the crack separates it once.
                if !(w.cut && s == segments / 2) {
                    bi.push(prev);
                    bj.push(next);
                    bh.push(w.width_m);
                    bond_cells.push(wall_cells[wk]);
                } else {
                    precrack_midpoints.push((0.5 * (x[prev as usize] + x[next as usize]), 0.5 * (y[prev as usize] + y[next as usize])));
                }
                prev = next;
            }
        }
        let n = x.len();
        let mut mass = vec![0.0; n];
        let frame = element.element == Element::Frame;
        match (grid.kind, mass_rule) {
            (LatticeKind::Triangular, MassRule::Cell) if !frame => {
                // A third of each triangle's area to each corner (the specimen's mass exactly).
                for c in 0..grid.cells() {
                    let third = grid.cell_area(c) * thickness_m * rho_kg_m3 / 3.0;
                    for &p in grid.cell(c) {
                        mass[p as usize] += third;
                    }
                }
            }
            (LatticeKind::Square, MassRule::Cell) if !frame => {
                for c in 0..grid.cells() {
                    let quarter = 0.25 * grid.cell_area(c) * thickness_m * rho_kg_m3;
                    for &p in grid.cell(c) {
                        mass[p as usize] += quarter;
                    }
                }
            }
            // Eq. (6), and every frame wall: half of each beam's mass to each end.
            _ => lump_walls(&all_segments, &x, &y, thickness_m, rho_kg_m3, &mut mass),
        }
        if let Some(p) = mass.iter().position(|&m| !(m > 0.0)) {
            return Err(CoreError::Topology(format!("particle {p} has no mass (it is not connected)")));
        }
        let alpha_m2 = match alpha {
            Alpha::Fixed(a) => vec![a; n],
            Alpha::Physical if frame => walls_rotary_inertia(&all_segments, &x, &y, thickness_m, rho_kg_m3).iter().zip(&mass).map(|(j, m)| j / m).collect(),
            Alpha::Physical => {
                let seg = grid.spacing_m / segments as f64;
                let a = match grid.kind {
                    LatticeKind::Square | LatticeKind::Triangular => seg * seg / 6.0,
                    LatticeKind::Honeycomb | LatticeKind::Voronoi | LatticeKind::File => seg * seg / 12.0,
                };
                vec![a; n]
            }
        };
        // A Voronoi foam's rows are its honeycomb's of the same cell density.
        let row_pitch_m = match grid.kind {
            LatticeKind::Square => grid.spacing_m,
            LatticeKind::Triangular => triangular::ROW_PITCH_OVER_L0 * grid.spacing_m,
            LatticeKind::Honeycomb | LatticeKind::Voronoi => 1.5 * grid.spacing_m,
            LatticeKind::File => network::BAND_SPACINGS * grid.spacing_m,
        };
        Ok(Lattice {
            kind: grid.kind,
            x,
            y,
            bi,
            bj,
            bh,
            bottom_edge: cb,
            top_edge: ct,
            mass_kg: mass,
            alpha_m2,
            spacing_m: grid.spacing_m,
            crack_y_m: grid.crack_y_m,
            height_m: grid.height_m,
            width_m: grid.width_m,
            tip0_x_m: grid.tip0_x_m,
            a0_m: grid.a0_m,
            row_pitch_m,
            bond_cells,
            cells: grid.cells(),
            precrack_cells,
            precrack_midpoints,
            element,
        })
    }

    /// Number of particles.
    pub fn particles(&self) -> usize {
        self.x.len()
    }

    /// Number of bonds.
    pub fn bonds(&self) -> usize {
        self.bi.len()
    }

    /// Reference midpoint (x, y) of bond `b`, m.
    pub fn bond_midpoint(&self, b: usize) -> (f64, f64) {
        let (i, j) = (self.bi[b] as usize, self.bj[b] as usize);
        (0.5 * (self.x[i] + self.x[j]), 0.5 * (self.y[i] + self.y[j]))
    }

    /// Total mass, kg.
    pub fn total_mass_kg(&self) -> f64 {
        self.mass_kg.iter().sum()
    }
}

/// Half of each wall's mass to each of its ends (paper eq. (6)); cut walls too: they still
/// carry their material, so the specimen's mass does not change with the crack.
fn lump_walls(walls: &[(u32, u32, f64)], x: &[f64], y: &[f64], thickness_m: f64, rho_kg_m3: f64, mass: &mut [f64]) {
    for &(p, q, h) in walls {
        let l = (x[q as usize] - x[p as usize]).hypot(y[q as usize] - y[p as usize]);
        let half = 0.5 * rho_kg_m3 * h * thickness_m * l;
        mass[p as usize] += half;
        mass[q as usize] += half;
    }
}

/// Per node, the in-plane rotary inertia of its half walls about it: a half wall of mass m/2,
/// length L/2 and width t about its end has (m/2)·((L/2)²/3 + t²/12) = (m/2)·(L² + t²)/12.
fn walls_rotary_inertia(walls: &[(u32, u32, f64)], x: &[f64], y: &[f64], thickness_m: f64, rho_kg_m3: f64) -> Vec<f64> {
    let mut j = vec![0.0; x.len()];
    for &(p, q, h) in walls {
        let l = (x[q as usize] - x[p as usize]).hypot(y[q as usize] - y[p as usize]);
        let half = 0.5 * rho_kg_m3 * h * thickness_m * l;
        let jh = half * (l * l + h * h) / 12.0;
        j[p as usize] += jh;
        j[q as usize] += jh;
    }
    j
}

/// The coordinate `axis` (1: y, for a horizontal cut; 0: x, for a vertical one) of the
/// midpoints of the walls perpendicular to such a cut, nearest `target`: the line that cut
/// crosses those walls on, and nothing else.
pub fn nearest_wall_line_on(g: &Grid, axis: usize, target: f64) -> f64 {
    let (along, across) = if axis == 1 { (&g.x, &g.y) } else { (&g.y, &g.x) };
    g.walls
        .iter()
        .filter(|w| (along[w.j as usize] - along[w.i as usize]).abs() < 1e-9 * g.spacing_m)
        .map(|w| 0.5 * (across[w.i as usize] + across[w.j as usize]))
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// The length of a straight pre-crack that cuts `walls` walls in a row, counted as the strip
/// counts it: a cell pitch per wall (l0 on the square grid, √3·L on the honeycomb), m.
pub fn pre_crack_length_m(kind: LatticeKind, walls: usize, spacing_m: f64) -> f64 {
    match kind {
        LatticeKind::Square => walls as f64 * spacing_m,
        // Two diagonals cross a line between two rows in every spacing.
        LatticeKind::Triangular => 0.5 * walls as f64 * spacing_m,
        LatticeKind::Honeycomb | LatticeKind::Voronoi => walls as f64 * 3f64.sqrt() * spacing_m,
        // A network has no cell pitch: a spacing per wall (a specimen measures a file
        // network's pre-crack by its segment instead).
        LatticeKind::File => walls as f64 * spacing_m,
    }
}

/// Mark the first `n` walls that cross the crack line (ordered by the x of their midpoint) as
/// cut, and record the pre-crack geometry. Shared by both lattice builders.
pub(crate) fn cut_pre_crack(grid: &mut Grid, n: usize, a0_m: f64) -> Result<(), CoreError> {
    let mut crossing: Vec<usize> = (0..grid.walls.len()).filter(|&k| grid.walls[k].crosses_crack_line).collect();
    let mid_x = |g: &Grid, k: usize| 0.5 * (g.x[g.walls[k].i as usize] + g.x[g.walls[k].j as usize]);
    crossing.sort_by(|&p, &q| mid_x(grid, p).total_cmp(&mid_x(grid, q)));
    if n + 1 > crossing.len() {
        return Err(CoreError::Invalid(format!(
            "a pre-crack of {n} walls leaves no ligament: only {} walls cross the crack line",
            crossing.len()
        )));
    }
    for &k in &crossing[..n] {
        grid.walls[k].cut = true;
    }
    grid.tip0_x_m = mid_x(grid, crossing[n]);
    grid.a0_m = a0_m;
    grid.cut_walls = n;
    Ok(())
}

/// Pieces the pre-crack cuts off a foam with at most this many nodes are its debris: an open
/// cell's wall at the strip's side (one free end), or two such walls meeting at a junction.
pub const FOAM_DEBRIS_MAX_NODES: usize = 8;

/// The pieces a grid's uncut walls join its nodes into (a cut wall joins nothing): which piece
/// each node is in, each piece's size, and the largest (the lowest-rooted of equals).
pub struct Pieces {
    piece: Vec<usize>,
    size: Vec<usize>,
    largest: usize,
}

impl Pieces {
    /// The pieces of `grid`'s uncut walls.
    pub fn of_uncut_walls(grid: &Grid) -> Pieces {
        let mut sets = petgraph::unionfind::UnionFind::<usize>::new(grid.len());
        for w in grid.walls.iter().filter(|w| !w.cut) {
            sets.union(w.i as usize, w.j as usize);
        }
        let piece: Vec<usize> = (0..grid.len()).map(|p| sets.find_mut(p)).collect();
        let mut size = vec![0usize; grid.len()];
        for &r in &piece {
            size[r] += 1;
        }
        let largest = (0..grid.len()).max_by_key(|&r| (size[r], std::cmp::Reverse(r))).unwrap_or(0);
        Pieces { piece, size, largest }
    }

    /// Nodes in node `p`'s piece.
    pub fn size_of(&self, p: usize) -> usize {
        self.size[self.piece[p]]
    }

    /// Whether node `p` is in the largest piece.
    pub fn in_largest(&self, p: usize) -> bool {
        self.piece[p] == self.largest
    }
}

/// The strip's pre-crack through a foam: the first `n` walls across the crack line cut (as
/// [`cut_pre_crack`]), then the pieces the cut leaves joined to nothing — the walls of the open
/// cells at the strip's side that cross the line, of at most [`FOAM_DEBRIS_MAX_NODES`] nodes —
/// removed with their walls and cells, as a saw cut leaves no loose fragment. A larger piece
/// cut off is refused.
pub fn cut_foam_pre_crack(grid: &mut Grid, n: usize) -> Result<(), CoreError> {
    let a0 = pre_crack_length_m(grid.kind, n, grid.spacing_m);
    cut_pre_crack(grid, n, a0)?;
    let pieces = Pieces::of_uncut_walls(grid);
    let keep: Vec<bool> = (0..grid.len()).map(|p| pieces.in_largest(p)).collect();
    if keep.iter().all(|&k| k) {
        return Ok(());
    }
    if let Some(p) = (0..grid.len()).find(|&p| !keep[p] && pieces.size_of(p) > FOAM_DEBRIS_MAX_NODES) {
        return Err(CoreError::Topology(format!("the pre-crack cuts a piece of {} nodes off the foam (node {p}): more than its debris", pieces.size_of(p))));
    }
    let (tip, a0, kind) = (grid.tip0_x_m, grid.a0_m, grid.kind);
    let (mut carved, _) = crate::specimen::geometry::carve(grid, &keep);
    carved.cut_walls = carved.walls.iter().filter(|w| w.cut).count();
    (carved.tip0_x_m, carved.a0_m, carved.kind) = (tip, a0, kind);
    *grid = carved;
    Ok(())
}
