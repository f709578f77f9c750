//! What a specimen file says, as types: the lattice, the domain with its holes and notches,
//! the pre-cracks, the named regions, what holds and loads them, the strikers, how bonds break,
//! what is measured and when the run stops. Every table refuses unknown keys, so a typo is an
//! error naming the key; every value is checked by [`super::build`] before anything runs.

use crate::lattice::{LatticeKind, MassRule};
use crate::system::BreakRule;
use serde::{Deserialize, Serialize};

/// A point, m.
pub type Point = [f64; 2];

/// The whole specimen.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpecimenDef {
    /// Always "specimen" (tells the file from the other scene kinds).
    pub scene: String,
    /// A name for pictures and tables.
    #[serde(default)]
    pub name: String,
    /// The grid.
    pub lattice: LatticeDef,
    /// The bulk material the beams stand for.
    #[serde(default)]
    pub material: MaterialDef,
    /// The specimen's outline, holes and notches (a file network without one is its nodes'
    /// bounding box).
    #[serde(default)]
    pub domain: DomainDef,
    /// Segments across which every beam is cut at t = 0.
    #[serde(default)]
    pub precracks: Vec<PreCrackDef>,
    /// Named node sets.
    #[serde(default)]
    pub regions: Vec<RegionDef>,
    /// Degrees of freedom held at zero displacement.
    #[serde(default)]
    pub supports: Vec<SupportDef>,
    /// Degrees of freedom moved by a prescribed displacement u(t).
    #[serde(default)]
    pub loads: Vec<LoadDef>,
    /// Initial velocities of regions.
    #[serde(default)]
    pub initial_velocity: Vec<InitialVelocityDef>,
    /// Rigid strikers on contact regions.
    #[serde(default)]
    pub strikers: Vec<StrikerDef>,
    /// How bonds break.
    #[serde(default)]
    pub fracture: FractureDef,
    /// Regions whose beams are of another material.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub materials: Vec<MaterialRegionDef>,
    /// What the run reports, each under its name.
    #[serde(default)]
    pub measurements: Vec<MeasurementDef>,
    /// When the run stops.
    pub stop: StopDef,
    /// Time step, damping, inertia, masses, the static pre-load.
    #[serde(default)]
    pub numerics: NumericsDef,
    /// `[disorder]`: scatter drawn on the lattice after its topology (wall thickness, missing
    /// walls, strength), each from its own stream of the table's seed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disorder: Option<DisorderDef>,
}

/// `[disorder]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisorderDef {
    /// The streams' seed (each kind of scatter draws from its own jump of it).
    pub seed: u64,
    /// Every wall's width × a log-normal factor of mean 1 and this coefficient of variation
    /// (the beams' area, second moment, mass and breaking energy follow the width).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness_cv: Option<f64>,
    /// This fraction of the walls removed at random, never one of a random spanning tree of the
    /// network (so the specimen stays one piece: at most the walls beyond a tree can go).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub missing_walls: Option<f64>,
    /// Each beam's Ψ0 × a Weibull factor of this modulus m and mean 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weibull_modulus: Option<f64>,
    /// With `weibull_modulus`: the factor's scale × (l/l̄)^(−1/m), l̄ the mean beam length (the
    /// weakest-link size effect: a longer beam is weaker).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weibull_length_scaling: Option<bool>,    /// `[disorder.field]`: a spatially correlated Gaussian field mapped onto the walls'
    /// thickness or the beams' strength.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub field: Option<FieldDef>,
}

/// `[disorder.field]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldDef {
    /// ℓ of the Gaussian covariance exp(−r²/(2ℓ²)), m: more than a spacing, less than the
    /// specimen.
    pub correlation_length_m: f64,
    /// The coefficient of variation of the log-normal factor exp(σg − σ²/2) it gives.
    pub cv: f64,
    /// `"thickness"` (each wall's width × the factor at its midpoint) or `"strength"` (each
    /// beam's Ψ0 × the factor at its midpoint).
    pub onto: FieldTarget,
}

/// What a correlated field scales.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldTarget {
    /// The walls' width.
    Thickness,
    /// The beams' Ψ0.
    Strength,
}

/// `[lattice]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeDef {
    /// "square", "honeycomb" or "voronoi".
    pub kind: LatticeKind,
    /// Particles (square) or cells (honeycomb; a Voronoi foam's honeycomb of the same cell
    /// density) across the domain's bounding box: the built-in generators' `nx`. Give this or
    /// `spacing_m`.
    pub nx: Option<usize>,
    /// Grid spacing l0 (square) or wall length L (honeycomb; a Voronoi foam's cells have the
    /// mean area (3√3/2)·L² of that honeycomb's), m; `nx` is the nearest whole number that
    /// fits the bounding box's width.
    pub spacing_m: Option<f64>,
    /// `[lattice.voronoi]`: a Voronoi foam's seeds, regularity, jitter, stream, relaxation,
    /// stretch, merge rule and density (required with `kind = "voronoi"`, refused otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub voronoi: Option<VoronoiDef>,
    /// `[lattice.file]`: the network's files (required with `kind = "file"`, refused
    /// otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<NetworkFileDef>,
    /// Wall width over the spacing (L or l0): the honeycomb's and a foam's walls (default
    /// 0.1), and on the square and triangular grids the beams' width over l0 (default: l0 and
    /// (√3/2)·l0, the continuum's beams), so every topology can be built at any density.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_width_over_l: Option<f64>,
    /// `"paper"` (default: the paper's beam) or `"frame"` (the exact Timoshenko frame member, one
    /// per wall; [`crate::lattice::Element`]).
    #[serde(default, skip_serializing_if = "is_paper")]
    pub element: crate::lattice::Element,
    /// The frame element's shear correction factor κ ∈ (0, 1] (default 1; 5/6 is the usual
    /// rectangle's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// Beams per wall (1 on square grids): default [`LatticeDef::segments`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_segments: Option<u32>,
    /// The lattice's orientation: its rows turned counterclockwise by this angle about the
    /// domain's bounding-box centre, degrees (a wood's grain angle; 0 puts the rows along x).
    /// The spacing stays what `nx` or `spacing_m` gives the unturned lattice.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub angle_deg: f64,
}

/// `[lattice.file]`: a network's nodes and beams, as two CSV files or one JSON file (paths
/// relative to the specimen file).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkFileDef {
    /// CSV of the nodes, with a header: `id,x_m,y_m` (ids any distinct whole numbers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nodes: Option<String>,
    /// CSV of the beams, with a header: `i,j,thickness_m` and optionally `E_pa` (node ids; an
    /// empty `E_pa` is the bulk's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beams: Option<String>,
    /// JSON of both: `{"nodes": [{"id", "x_m", "y_m"}, …], "beams": [{"i", "j",
    /// "thickness_m", "E_pa"?}, …]}`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<String>,
    /// The network as read and checked, filled by the reader (a file that writes it is
    /// refused): what the run builds on and what the settings' fingerprint covers.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loaded: Option<crate::lattice::network::Network>,
}

/// `[lattice.voronoi]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoronoiDef {
    /// "hard-core" (default: regularity δ), "poisson", "jittered" (the hexagonal seed lattice
    /// moved by `jitter`) or "file" (the user's own seeds, from `seeds_file`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds: Option<String>,
    /// With `seeds = "file"`: a CSV file of the seeds (columns `x_m`, `y_m`, in the specimen's
    /// coordinates), relative to the specimen file. The seeds set the cell size, so the lattice
    /// gives neither `nx` nor `spacing_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seeds_file: Option<String>,
    /// The seeds read from `seeds_file` (filled when the file is read, not written in a
    /// specimen file), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sites_m: Option<Vec<[f64; 2]>>,
    /// δ ∈ [0, 1]: the closest two seeds at least δ times the hexagonal packing's distance
    /// (0 Poisson, 1 the regular honeycomb).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regularity: Option<f64>,
    /// α ∈ [0, 1]: each seed of the hexagonal seed lattice moved uniformly within α times the
    /// seed distance.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub jitter: Option<f64>,
    /// The seeds' stream (a study sweeps `lattice.voronoi.seed` for realisations).
    pub seed: u64,
    /// Lloyd relaxation steps (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lloyd_steps: Option<usize>,
    /// Cells elongated along y by this factor (default 1).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stretch_y: Option<f64>,
    /// Walls shorter than this fraction of L merged into one junction (default 0.25).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub merge_below: Option<f64>,
    /// The cells' edges on the bounding box are walls too (default false: open cells at the
    /// sides, a block cut from a larger foam).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin: Option<bool>,
    /// The foam's relative density (wall area over the bounding box's area): sets the wall
    /// width in place of `wall_width_over_l`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relative_density: Option<f64>,
}

/// Beams per wall of a Voronoi foam unless the file says: its walls bend, and a wall of n beams
/// is (1 − 1/n²) as compliant in bending as a continuous one, so the foam's moduli are within
/// 3 % of the continuous walls' at six (2.8 %; the honeycomb's measured 4: 6.4 %, 8: 1.6 %).
pub const VORONOI_WALL_SEGMENTS: u32 = 6;

impl LatticeDef {
    /// The walls' width over the spacing: the file's, or [`DEFAULT_WALL_WIDTH_OVER_L`].
    pub fn width_over_l(&self) -> f64 {
        self.wall_width_over_l.unwrap_or(DEFAULT_WALL_WIDTH_OVER_L)
    }

    /// The element with its shear factor.
    pub fn element_spec(&self) -> crate::lattice::ElementSpec {
        crate::lattice::ElementSpec { element: self.element, kappa: self.kappa.unwrap_or(crate::lattice::FRAME_SHEAR_FACTOR) }
    }

    /// Beams per wall: the file's, or 1 on the square grid and the honeycomb (the paper's one
    /// beam per wall) and [`VORONOI_WALL_SEGMENTS`] on a foam.
    pub fn segments(&self) -> u32 {
        if self.element == crate::lattice::Element::Frame {
            // A frame wall is one element on every kind.
            return self.wall_segments.unwrap_or(1);
        }
        self.wall_segments.unwrap_or(match self.kind {
            // A file's beams are the beams it lists: a wall that bends needs its inner nodes
            // in the file, or `wall_segments`.
            LatticeKind::Square | LatticeKind::Honeycomb | LatticeKind::Triangular | LatticeKind::File => 1,
            LatticeKind::Voronoi => VORONOI_WALL_SEGMENTS,
        })
    }
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// A honeycomb's or foam's wall width over L unless the file says.
pub const DEFAULT_WALL_WIDTH_OVER_L: f64 = 0.1;

fn is_paper(e: &crate::lattice::Element) -> bool {
    *e == crate::lattice::Element::Paper
}

/// `[[materials]]`: the beams of a region made of another material (a stiff loading pad). A
/// beam is the region's when both its ends are (a honeycomb wall's inner particles are when
/// both the wall's ends are); a later entry wins over an earlier one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialRegionDef {
    /// The region.
    pub region: String,
    /// Young's modulus of its beams, Pa; Poisson's ratio, density and toughness stay the
    /// bulk's (`fracture.unbreakable` makes a region's beams never break).
    #[serde(rename = "E_pa")]
    pub e_pa: f64,
}

/// `[material]`: the bulk constants and the thickness.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MaterialDef {
    /// Young's modulus, Pa.
    #[serde(rename = "E_pa")]
    pub e_pa: f64,
    /// Poisson's ratio of the bulk.
    pub nu: f64,
    /// Density, kg/m³.
    pub rho_kg_m3: f64,
    /// Fracture toughness, Pa·√m.
    pub kc_pa_sqrt_m: f64,
    /// Out-of-plane thickness B, m.
    pub thickness_m: f64,
}

impl Default for MaterialDef {
    fn default() -> Self {
        let m = crate::Material::NILSSON_STEEL;
        MaterialDef { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m, thickness_m: 0.01 }
    }
}

/// `[domain]`: a rectangle or a polygon, with holes and notches.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainDef {
    /// Lower-left and upper-right corners, m.
    pub rectangle_m: Option<[Point; 2]>,
    /// A simple polygon's corners, m (the grid fills its bounding box and is cut to it).
    pub polygon_m: Option<Vec<Point>>,
    /// Holes: particles inside are removed with their beams.
    #[serde(default)]
    pub holes: Vec<ShapeDef>,
    /// Notches: slots with a width (a round tip of half the width) or polygons.
    #[serde(default)]
    pub notches: Vec<NotchDef>,
    /// Pieces of at most this many nodes that the pre-cracks leave joined to nothing are taken
    /// away with their walls, as a saw cut leaves no loose fragment (a foam's open side cells);
    /// without it such a piece is refused, naming it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub debris_max_nodes: Option<usize>,
}

/// A circle or a polygon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShapeDef {
    /// Circle centre, m.
    pub centre_m: Option<Point>,
    /// Circle radius, m.
    pub radius_m: Option<f64>,
    /// Polygon corners, m.
    pub polygon_m: Option<Vec<Point>>,
}

/// A notch: a slot from `from_m` to `to_m`, `width_m` wide with a semicircular tip at `to_m`,
/// or a polygon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NotchDef {
    /// Slot mouth, m.
    pub from_m: Option<Point>,
    /// Slot tip (centre of its round end), m.
    pub to_m: Option<Point>,
    /// Slot width, m (the tip radius is half of it).
    pub width_m: Option<f64>,
    /// A polygon instead of a slot, m.
    pub polygon_m: Option<Vec<Point>>,
}

/// A pre-crack: every beam crossing the segment is cut at t = 0. Its tip is `to_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreCrackDef {
    /// Name, for crack measurements.
    pub name: String,
    /// Start (the mouth), m.
    pub from_m: Point,
    /// End (the tip), m.
    pub to_m: Point,
    /// Move a horizontal (vertical) pre-crack onto the nearest line through the midpoints of
    /// the vertical (horizontal) walls, so it crosses only those walls and never runs along a
    /// row of nodes (the Kalthoff–Winkler notch's rule).
    #[serde(default)]
    pub snap_to_walls: bool,
}

/// Edges of the domain's bounding box.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Edge {
    /// x = min.
    Left,
    /// x = max.
    Right,
    /// y = max.
    Top,
    /// y = min.
    Bottom,
}

/// A band of half-width `half_width_m` around the segment `from_m`–`to_m`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandDef {
    /// Start, m.
    pub from_m: Point,
    /// End, m.
    pub to_m: Point,
    /// Half-width, m.
    pub half_width_m: f64,
}

/// Particles within `within_m` of hole `hole` (0-based, in file order).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearHoleDef {
    /// Hole index.
    pub hole: usize,
    /// Distance from the hole's edge, m.
    pub within_m: f64,
}

/// A named node set: exactly one selector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionDef {
    /// Name.
    pub name: String,
    /// The nodes on an edge of the bounding box (within a quarter spacing).
    pub edge: Option<Edge>,
    /// The nodes in a box (corners inclusive), m.
    pub box_m: Option<[Point; 2]>,
    /// The nodes in a circle.
    pub circle: Option<ShapeDef>,
    /// The nodes in a polygon (its boundary included), m.
    pub polygon_m: Option<Vec<Point>>,
    /// The nodes near a segment.
    pub band: Option<BandDef>,
    /// The nodes near a hole.
    pub near_hole: Option<NearHoleDef>,
    /// The union of other regions (named before this one).
    pub union: Option<Vec<String>>,
    /// Only the nodes of this region that are also in the named one.
    pub within: Option<String>,
}

/// A degree of freedom of a particle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Displacement along x.
    Ux,
    /// Displacement along y.
    Uy,
    /// Rotation.
    Phi,
}

impl Dof {
    /// Its slot among a particle's three (ux, uy, φ).
    pub fn index(self) -> usize {
        match self {
            Dof::Ux => 0,
            Dof::Uy => 1,
            Dof::Phi => 2,
        }
    }
    /// The name files use.
    pub fn name(self) -> &'static str {
        ["ux", "uy", "phi"][self.index()]
    }
}

/// A region's degrees of freedom held at zero.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SupportDef {
    /// Region.
    pub region: String,
    /// Held degrees of freedom.
    pub dofs: Vec<Dof>,
}

/// A prescribed displacement u(t) of a region's degree of freedom: `value_m` (constant),
/// `rate_m_per_s` (a ramp, a prescribed velocity; held from `hold_after_s` on, if given), or a
/// piecewise-linear table `t_s`, `u_m` (held at its last value after it ends), or a constant
/// `critical_opening` (the Nilsson strip's) or `delta_opening` (a stored energy G = Δ²·Γ).
/// m, or rad for φ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadDef {
    /// Region.
    pub region: String,
    /// Degree of freedom.
    pub dof: Dof,
    /// Constant displacement.
    pub value_m: Option<f64>,
    /// Ramp rate, m/s.
    pub rate_m_per_s: Option<f64>,
    /// End of the ramp, s.
    pub hold_after_s: Option<f64>,
    /// Table times, s (strictly increasing, starting at 0).
    pub t_s: Option<Vec<f64>>,
    /// Table displacements.
    pub u_m: Option<Vec<f64>>,
    /// A constant displacement: `factor` times the opening at which a pre-crack is critical in
    /// a Nilsson strip of this specimen's height (the strip experiment's load).
    pub critical_opening: Option<CriticalOpeningDef>,
    /// A constant displacement: `factor` times the opening at which the uncut specimen stores
    /// G = Δ²·Γ per unit crack advance in the far field of a pre-crack's crack measurement
    /// (the lattice-dynamics load of a crack-speed curve).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_opening: Option<DeltaOpeningDef>,
}

/// `factor` × the opening v at which the uncut specimen, statically pre-loaded, stores
/// G = Δ²·Γ per unit crack advance: twice the lattice's own γf over the `far_field` band of
/// the crack measurement of `precrack` (the energy per unit length of the crack's line across
/// the whole specimen, per unit thickness). With grips held at a fixed opening, the energy a
/// long steady crack releases per unit advance is exactly this stored energy, whatever its
/// speed. Γ is `gamma_j_m2` when given, otherwise the Griffith energy Γ_G of the pre-crack's
/// line: the energy per unit crack area the walls crossing the line beyond the pre-crack hold
/// at their threshold in pure tension ([`crate::specimen::griffith`]), the lower bound of the
/// lattice's fracture energy, as Marder & Gross define Δ. The threshold must be a material
/// constant (`psi0_from = "value"` or `"strip"`, or the stress rule's `strength_pa`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeltaOpeningDef {
    /// The pre-crack.
    pub precrack: String,
    /// Multiple of v (signed: −1 for the lower edge).
    pub factor: f64,
    /// Δ = √(G/Γ), > 0.
    pub delta: f64,
    /// Γ, J/m² (default: the line's Griffith energy Γ_G).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma_j_m2: Option<f64>,
}

/// `factor` × v_c, v_c = h·K_c(1 − ν²)/(E·√(π·a)): h half the lattice's height, a the named
/// pre-crack's length counted as the strip counts it, its cut walls × the cell pitch along the
/// line (l0 on the square grid, √3·L on the honeycomb).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CriticalOpeningDef {
    /// The pre-crack.
    pub precrack: String,
    /// Multiple of v_c (signed: −1 for the lower edge).
    pub factor: f64,
    /// `"bulk"`: v_c from the bulk (the paper's); `"lattice"`: v_c raised or lowered until
    /// the lattice itself holds the bulk formula's γf = v_c²E/(h(1 − ν²)) at the bulk v_c, in
    /// the far field of the crack measurement of this pre-crack (its `far_field` band), as
    /// the strip's `energy_from = "lattice"` does. Constant loads only.
    #[serde(default)]
    pub energy_from: crate::scene::EnergyFrom,
}

/// A region's initial velocity.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialVelocityDef {
    /// Region.
    pub region: String,
    /// (vx, vy), m/s.
    pub v_m_per_s: Point,
}

/// Axis a striker moves along.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AxisDef {
    /// x.
    X,
    /// y.
    Y,
}

/// A rigid striker: its contact region moves with it along `axis`; with a `mass_kg` it slows
/// by the lattice's reaction (the drop hammer), without one it is driven at constant speed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrikerDef {
    /// Contact region.
    pub region: String,
    /// Axis of motion.
    pub axis: AxisDef,
    /// Initial speed along the axis (signed), m/s.
    pub speed_m_per_s: f64,
    /// Mass, kg (none: driven).
    pub mass_kg: Option<f64>,
}

/// How Ψ0 is set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Psi0From {
    /// From a Nilsson strip of the same lattice, spacing, walls and material at its critical
    /// load: the specimen breaks at the K_c the strip studies use.
    #[default]
    Strip,
    /// The number `psi0_j_m3`.
    Value,
    /// (1 − [`crate::strip::PSI0_MARGIN`]) × the largest Ψ of the static pre-load's state: the
    /// most strained bond is critical at the pre-load (the strip's calibration; needs
    /// `numerics.preload`).
    Preload,
    /// The largest Ψ near a point of the static state under a dead load ([`StaticLoadDef`]):
    /// the load at which the fracture mechanics of the specimen puts K_I = K_c there (the
    /// drop hammer's calibration).
    StaticLoad,
}

/// `[fracture.static_load]`: a dead load `force_n` shared equally by `region`'s particles
/// along `dof`, the file's supports and `hold` held, solved statically; Ψ0 is then the largest
/// Ψ of the intact beams whose midpoint lies within `within_m` of `near_m`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StaticLoadDef {
    /// The loaded region.
    pub region: String,
    /// The load's direction.
    pub dof: Dof,
    /// The total force (signed), N (N·m on φ).
    pub force_n: f64,
    /// Where the critical beam is looked for, m.
    pub near_m: Point,
    /// How far from `near_m`, m.
    pub within_m: f64,
    /// More held dofs for this static solve only (to remove a rigid-body mode the dynamics
    /// does not have: the struck region is free here).
    #[serde(default)]
    pub hold: Vec<SupportDef>,
}

/// Beams whose midpoint lies closer than `radius_m` to a particle of `region` never break.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadZoneDef {
    /// The region (a punch's contact, a support).
    pub region: String,
    /// The zone's radius around each of its particles, m.
    pub radius_m: f64,
}

/// `[fracture]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FractureDef {
    /// Where Ψ0 comes from (default `"strip"`; [`FractureDef::psi0_from`]). Absent is told
    /// apart from given: the stress rule has no Ψ0 and refuses one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub psi0_from: Option<Psi0From>,
    /// Ψ0 when `psi0_from = "value"`, J/m³.
    pub psi0_j_m3: Option<f64>,
    /// Which bonds at Ψ0 break, or (`"stress"`) which reach the wall's strength.
    pub break_rule: BreakRule,
    /// The walls' tensile strength σ_f under `break_rule = "stress"`, Pa.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub strength_pa: Option<f64>,
    /// Regions whose beams (either end inside) never break: load-introduction zones.
    pub unbreakable: Vec<String>,
    /// Load-introduction zones by distance from a region's particles.
    pub load_zones: Vec<LoadZoneDef>,
    /// The dead load `psi0_from = "static-load"` calibrates under.
    pub static_load: Option<StaticLoadDef>,
}

impl Default for FractureDef {
    fn default() -> Self {
        FractureDef { psi0_from: None, psi0_j_m3: None, break_rule: BreakRule::EnergyInTension, strength_pa: None, unbreakable: Vec::new(), load_zones: Vec::new(), static_load: None }
    }
}

impl FractureDef {
    /// Where Ψ0 comes from: the file's, or the calibration strip.
    pub fn psi0_from(&self) -> Psi0From {
        self.psi0_from.unwrap_or(Psi0From::Strip)
    }
}

/// What a measurement records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MeasureKind {
    /// The crack cluster grown from a pre-crack: front, length, angle, initiation.
    Crack,
    /// The force the holds and loads of a region apply along a degree of freedom, and its
    /// displacement, over time.
    Reaction,
    /// The axial strain of a region's beams (either end in it) that run within 30° of
    /// `direction`, at the start of the dynamics (after the static pre-load): the largest, where,
    /// and the mean — a stress concentration is the ratio of two such measurements.
    #[serde(rename = "beam_strain")]
    BeamStrain,
    /// A striker's velocity and the lattice's force on it over time, the impulse it took and
    /// its momentum change.
    Striker,
}

/// Where a crack measurement's front starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FrontFrom {
    /// At the first intact wall crossing the pre-crack's line beyond its tip (its first break
    /// there is not an advance).
    #[default]
    Wall,
    /// At the pre-crack's tip itself (a notch whose tip lies between two rows: the crack
    /// length from the notch, as the drop hammer counts it).
    Tip,
}

/// A named measurement.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementDef {
    /// Name (the key of its result).
    pub name: String,
    /// Kind.
    pub kind: MeasureKind,
    /// Crack: the pre-crack it grows from.
    pub precrack: Option<String>,
    /// Crack: or the point it starts from (a hole's edge, say), running along `direction`;
    /// it collects the breaks connected to the lattice cells with a corner within
    /// `start_radius_m` of the point.
    pub from_m: Option<Point>,
    /// Crack: or the edge of this (circular) hole, 0-based, where `direction` leaves it.
    pub from_hole: Option<usize>,
    /// Crack from a point: the radius of its starting cells, m (default
    /// [`crate::specimen::run::START_CELLS_SPACINGS`] spacings, or from a hole
    /// [`crate::specimen::run::START_HOLE_RADII`] of its radius).
    pub start_radius_m: Option<f64>,
    /// Crack: which side of the pre-crack's line counts as positive across: +1 (left of its
    /// running direction, the default) or −1.
    pub across_sign: Option<f64>,
    /// Reaction: the region.
    pub region: Option<String>,
    /// Reaction: the degree of freedom.
    pub dof: Option<Dof>,
    /// Beam strain: the beams' direction (default [0, 1]); a crack from a point: the direction
    /// it is expected to run in.
    pub direction: Option<Point>,
    /// Crack from a pre-crack: where its front starts (default the first intact wall).
    pub front_from: Option<FrontFrom>,
    /// Crack: report the front's every advance (time, position along) with the result.
    #[serde(default)]
    pub front_history: bool,
    /// Striker: which of the file's strikers (0-based).
    pub striker: Option<usize>,
    /// Striker: sample every this many steps (default: at most 2000 samples).
    pub every_steps: Option<u64>,
    /// Crack: the velocity window as fractions of the ligament (from the front's start to the
    /// lattice's farthest particle along the crack): the front's speed is fitted inside it,
    /// and the run has propagated only if the front crossed its end (the strip's rule).
    pub window: Option<[f64; 2]>,
    /// Crack: the far field, measured on the uncut specimen at its static pre-load (so it needs
    /// `numerics.preload`): the largest Ψ anywhere (Ψ_far) and the energy stored per unit
    /// length of the crack's line across the specimen, per unit of new crack surface (two
    /// surfaces, as γf counts them: the lattice's own γf), from the bonds whose midpoint lies
    /// in this band, as fractions of the ligament like `window`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_field: Option<[f64; 2]>,
    /// Crack: the far field's band as `far_field` measures it, its edges given along the
    /// crack's line in metres from the pre-crack's start instead of as ligament fractions (the
    /// built-in strip's middle third of the width, as it rounds it). One of the two.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_field_m: Option<[f64; 2]>,
    /// Crack: also follow the straight-band tip, the farthest break within this many row
    /// pitches of the crack's line (the strip's comparison with the cluster's front; it jumps
    /// at most as far), and report its speed over the window.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_rows: Option<f64>,
    /// Crack: join a break to the crack when its midpoint lies within this distance of the
    /// pre-crack's cut walls or of a break already joined (the strip's `join_distance_m`),
    /// instead of by shared cells; m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub join_distance_m: Option<f64>,
    /// Crack: a crack that never grows from its pre-crack counts as arrested there once its
    /// arrest window passes (the strip's rule), instead of "no initiation" at the time limit.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub arrest_before_growth: bool,
}

impl MeasurementDef {
    /// Whether this crack measurement asks for its far field (`far_field` or `far_field_m`).
    pub fn has_far_field(&self) -> bool {
        self.far_field.is_some() || self.far_field_m.is_some()
    }

    /// The far field's band along the crack, m: `far_field_m` as given, or `far_field`'s
    /// ligament fractions of the ligament `lig_m` from the front's start `front0_m`.
    pub fn far_band_m(&self, front0_m: f64, lig_m: f64) -> Option<(f64, f64)> {
        match (self.far_field_m, self.far_field) {
            (Some([lo, hi]), _) => Some((lo, hi)),
            (None, Some([lo, hi])) => Some((front0_m + lo * lig_m, front0_m + hi * lig_m)),
            (None, None) => None,
        }
    }

    /// A measurement named `name` of `kind` with every other key at its default (what code
    /// that writes a specimen, as the built-in scenes do, fills in from).
    pub fn named(name: &str, kind: MeasureKind) -> Self {
        MeasurementDef {
            name: name.into(),
            kind,
            precrack: None,
            from_m: None,
            from_hole: None,
            start_radius_m: None,
            across_sign: None,
            region: None,
            dof: None,
            direction: None,
            front_from: None,
            far_field: None,
            far_field_m: None,
            band_rows: None,
            join_distance_m: None,
            arrest_before_growth: false,
            front_history: false,
            striker: None,
            every_steps: None,
            window: None,
        }
    }
}

/// `[stop]`: the run ends at the first rule met.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StopDef {
    /// Simulated time limit, s.
    pub time_s: f64,
    /// Stop once this crack measurement's front is `length_m` past its pre-crack tip.
    pub crack_reaches: Option<CrackReachesDef>,
    /// Stop once every crack measurement has started and none has advanced for this long, s.
    pub arrested_after_s: Option<f64>,
    /// Or for as long as the strip waits: the longer of [`crate::measure::ARREST_TRANSITS`]
    /// transits of the lattice's height at c2 and [`crate::measure::ARREST_RELAXATIONS`]
    /// relaxation times of its slowest mode between the top and bottom edges.
    pub arrested_after: Option<ArrestRule>,
}

/// A named arrest window.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ArrestRule {
    /// See [`StopDef::arrested_after`].
    Relaxation,
    /// Once every crack has been still for [`crate::specimen::run::certify_after_s`] (a
    /// transit of the height, and long enough for the damping to have stilled the ringing; and
    /// the pace window), a forecast of the lattice's relaxation ([`crate::certify`]) that no intact
    /// bond comes near its threshold again ends the run; tried again every such window while
    /// it fails, the relaxation window staying the last word. Needs the boundary held still
    /// and damping.
    Certified,
}

/// See [`StopDef::crack_reaches`]: give `length_m` or `ligament_fraction`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CrackReachesDef {
    /// Crack measurement.
    pub crack: String,
    /// Distance past the front's start, m.
    pub length_m: Option<f64>,
    /// Or this fraction of the crack's ligament (see [`MeasurementDef::window`]).
    pub ligament_fraction: Option<f64>,
}

/// `[numerics]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsDef {
    /// Δt as a fraction of Δt_crit.
    pub dt_fraction: f64,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Unstable above this ledger closure.
    pub ledger_bound: f64,
    /// Rotational inertia: a number of m² or "physical".
    pub alpha: AlphaDef,
    /// "cell" or "paper".
    pub mass_rule: MassRule,
    /// Solve the static equilibrium at the loads' t = 0 displacements before the dynamics.
    pub preload: bool,
    /// Where that solve starts.
    pub preload_start: PreloadStart,
    /// The lattice whose stability limit sets Δt.
    pub stability_lattice: StabilityLattice,
    /// Keep every break (time, beam, place, Ψ/Ψ0, energy) and the bursts they form.
    pub log_breaks: bool,
    /// When within its step a breaking bond lets go: "step" (at the step's force evaluation)
    /// or "resolved" (at the interpolated crossing, a second-order break time).
    pub break_instant: crate::system::BreakInstant,
}

/// Where the static pre-load's Newton iteration starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PreloadStart {
    /// Every free dof on the affine field that fits the prescribed values of its kind best.
    #[default]
    Affine,
    /// The built-in strip's start, for a strip pulled apart symmetrically: ux = φ = 0 and
    /// uy = u_top·(y − y_row)/h on every free particle, u_top the largest prescribed uy, y_row
    /// the generated grid's middle row (the row the built-in strip's pre-crack runs along) and
    /// h half the lattice's height. The same field as the affine fit, rounded as the built-in
    /// strip rounds it, so a strip specimen reproduces the built-in strip's pre-load, Ψ0 and
    /// ledger bit for bit.
    Stretch,
}

/// Which lattice Δt_crit is computed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StabilityLattice {
    /// The lattice as it runs, pre-cracks cut.
    #[default]
    AsRun,
    /// The same lattice with no pre-crack cut: a lower bound on Δt_crit for every pre-crack
    /// (cutting beams only lowers the largest eigenvalue), shared by every pre-crack length of
    /// a study (the strip's choice).
    Uncut,
}

/// Rotational inertia factor in a file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AlphaDef {
    /// α, m².
    Number(f64),
    /// "physical".
    Name(String),
}

impl From<crate::lattice::Alpha> for AlphaDef {
    /// What a file says for the rotational inertia a built-in scene holds.
    fn from(a: crate::lattice::Alpha) -> Self {
        match a {
            crate::lattice::Alpha::Fixed(a) => AlphaDef::Number(a),
            crate::lattice::Alpha::Physical => AlphaDef::Name("physical".into()),
        }
    }
}

impl Default for NumericsDef {
    fn default() -> Self {
        NumericsDef { dt_fraction: 0.1, damping_rate_per_s: 0.0, ledger_bound: 1e-3, alpha: AlphaDef::Name("physical".into()), mass_rule: MassRule::Cell, preload: false, preload_start: PreloadStart::Affine, stability_lattice: StabilityLattice::AsRun, log_breaks: false, break_instant: crate::system::BreakInstant::Step }
    }
}
