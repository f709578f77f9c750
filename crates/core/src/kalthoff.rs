//! The Kalthoff–Winkler impact (Kalthoff & Winkler 1988; the dynamic-fracture benchmark the
//! peridynamics and phase-field codes ship): a plate with two parallel edge notches, the edge
//! between them struck by a projectile. Loaded in shear (mode II), the notch tips do not crack
//! straight ahead: in maraging steel at this speed the cracks leave them at about 70° to the
//! notch, turning away from the struck part.
//!
//! The plate spans x ∈ [0, width] in the impact direction and y ∈ [0, height]; the notches run
//! in +x from x = 0 along two lines `notch_offset_m` either side of the centre line, each the
//! row of walls crossing its line cut up to `notch_length_m`. The struck edge — the nodes of
//! x = 0 between the notches — moves at the impact speed in +x (the usual equal-impedance
//! idealisation drives it at half the projectile's 33 m/s), held across (a no-slip face), its
//! mass the projectile's. Ψ0 is the lattice's own: that of a Nilsson strip of the same lattice,
//! spacing and material at its critical load ([`crate::strip::calibrate_psi0`]), so the plate
//! breaks at the K_Ic the strip studies use.

//!
//! The run is the specimen of [`specimen_of`] on the shared specimen pipeline: this module
//! keeps the plate's parameters, its grid with the notches found (which a study perturbs), and
//! its result's shape.

pub use crate::crack::{crack_path, line_through_origin, CrackPath};
use crate::error::CoreError;
use crate::lattice::{honeycomb::honeycomb_grid, square::square_grid, Alpha, Grid, LatticeKind, MassRule};
use crate::ledger::Ledger;
use crate::material::Material;
use crate::pool::{Pool, Serial};
use crate::result::{FinalState, Status};
use crate::scene::{check_step_and_alpha, Scene, TimeStep};
use crate::specimen::SpecimenDef;
use crate::system::BreakRule;

/// The experiment's angle between the cracks and the notches, degrees (Kalthoff 2000).
pub const EXPERIMENT_ANGLE_DEG: f64 = 70.0;

/// Maraging steel 18Ni(300), the experiment's: K_Ic ≈ 90 MPa·√m (G_c ≈ 42 kJ/m²).
pub const MARAGING_STEEL: Material = Material { e_pa: 190e9, nu: 0.25, rho_kg_m3: 8000.0, kc_pa_sqrt_m: 90e6 };
/// Speed of the struck edge: half the projectile's 33 m/s (equal impedances), m/s.
pub const IMPACT_VELOCITY_M_S: f64 = 16.5;
/// Simulated time, s.
pub const DURATION_S: f64 = 90e-6;
/// Plate extent in the impact direction, m.
pub const PLATE_WIDTH_M: f64 = 0.1;
/// Plate extent across it, m.
pub const PLATE_HEIGHT_M: f64 = 0.2;
/// Notch length, m.
pub const NOTCH_LENGTH_M: f64 = 0.05;
/// Distance of each notch from the centre line, m.
pub const NOTCH_OFFSET_M: f64 = 0.025;
/// Plate thickness, m (a plane model: it scales masses and stiffnesses alike).
pub const PLATE_THICKNESS_M: f64 = 0.019;

/// The two notches and the struck edge of a plate, found on its regular grid (indices stay
/// valid when the grid is perturbed: the topology is kept).
#[derive(Clone, Debug, PartialEq)]
pub struct Notches {
    /// y of each notch line (upper, lower), m.
    pub line_y_m: [f64; 2],
    /// x of each notch tip: the midpoint of the first intact wall crossing the line, m.
    pub tip_x_m: [f64; 2],
    /// The cut walls of each notch (grid wall indices).
    pub walls: [Vec<u32>; 2],
    /// Nodes of the struck edge.
    pub struck: Vec<u32>,
}

/// The plate's regular grid with both notches cut. `nx`: particles (square) or cells
/// (honeycomb) across the width.
pub fn kalthoff_grid(kind: LatticeKind, nx: usize, width_m: f64, height_m: f64, notch_length_m: f64, notch_offset_m: f64, wall_width_over_l: f64) -> Result<(Grid, Notches), CoreError> {
    let mut grid = match kind {
        LatticeKind::Square => square_grid(nx, width_m, height_m, 0, true)?,
        LatticeKind::Honeycomb => honeycomb_grid(nx, width_m, height_m, 0, wall_width_over_l)?,
        LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => return Err(CoreError::bad("lattice", "the built-in Kalthoff–Winkler plate is square or honeycomb; a Voronoi, triangular or file plate is a specimen file")),
    };
    let d = grid.spacing_m;
    if !(notch_length_m > d && notch_length_m < grid.width_m - 2.0 * d) {
        return Err(CoreError::bad("notch_length_m", format!("{notch_length_m} must leave at least two spacings of ligament and cut at least one wall")));
    }
    let centre = 0.5 * grid.height_m;
    if !(notch_offset_m > d && notch_offset_m < centre - 2.0 * d) {
        return Err(CoreError::bad("notch_offset_m", format!("{notch_offset_m} must lie between one spacing and the plate's half height less two spacings")));
    }
    let mut line_y_m = [0.0; 2];
    let mut tip_x_m = [0.0; 2];
    let mut walls: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
    for (n, target) in [centre + notch_offset_m, centre - notch_offset_m].into_iter().enumerate() {
        let line = nearest_wall_line(&grid, target);
        let mid_x = |w: &crate::lattice::Wall| 0.5 * (grid.x[w.i as usize] + grid.x[w.j as usize]);
        let crossing: Vec<usize> = (0..grid.walls.len()).filter(|&k| crosses(&grid, k, line)).collect();
        walls[n] = crossing.iter().filter(|&&k| mid_x(&grid.walls[k]) <= notch_length_m).map(|&k| k as u32).collect();
        tip_x_m[n] = crossing.iter().map(|&k| mid_x(&grid.walls[k])).filter(|&x| x > notch_length_m).fold(f64::INFINITY, f64::min);
        line_y_m[n] = line;
    }
    for &k in walls.iter().flatten() {
        grid.walls[k as usize].cut = true;
    }
    let (lo, hi) = (line_y_m[1], line_y_m[0]);
    let struck = (0..grid.len()).filter(|&p| grid.x[p] < 0.25 * d && grid.y[p] > lo && grid.y[p] < hi).map(|p| p as u32).collect();
    Ok((grid, Notches { line_y_m, tip_x_m, walls, struck }))
}

/// The wall k crosses the horizontal line y = `line`.
fn crosses(g: &Grid, k: usize, line: f64) -> bool {
    let w = g.walls[k];
    (g.y[w.i as usize] - line) * (g.y[w.j as usize] - line) < 0.0
}

/// The y of the steep walls' midpoints (a row of walls a horizontal cut crosses, and nothing
/// else) nearest `target`.
fn nearest_wall_line(g: &Grid, target: f64) -> f64 {
    crate::lattice::nearest_wall_line_on(g, 1, target)
}

/// The plate's dimensions and its regular grid, as [`kalthoff_grid`] takes them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plate {
    /// Grid family.
    pub kind: LatticeKind,
    /// Particles (square) or cells (honeycomb) across the width.
    pub nx: usize,
    /// Extent in the impact direction, m.
    pub width_m: f64,
    /// Extent across it, m.
    pub height_m: f64,
    /// Notch length, m.
    pub notch_length_m: f64,
    /// Distance of each notch from the centre line, m.
    pub notch_offset_m: f64,
    /// Honeycomb wall width over L.
    pub wall_width_over_l: f64,
}

impl Plate {
    /// The benchmark's plate.
    pub fn benchmark(kind: LatticeKind, nx: usize) -> Self {
        Plate { kind, nx, width_m: PLATE_WIDTH_M, height_m: PLATE_HEIGHT_M, notch_length_m: NOTCH_LENGTH_M, notch_offset_m: NOTCH_OFFSET_M, wall_width_over_l: 0.1 }
    }

    /// Its regular grid with both notches cut.
    pub fn grid(&self) -> Result<(Grid, Notches), CoreError> {
        kalthoff_grid(self.kind, self.nx, self.width_m, self.height_m, self.notch_length_m, self.notch_offset_m, self.wall_width_over_l)
    }
}

/// Everything one Kalthoff–Winkler run needs.
#[derive(Clone, Debug)]
pub struct KalthoffScene {
    /// The plate.
    pub plate: Plate,
    /// The plate's grid (possibly perturbed), notches cut.
    pub grid: Grid,
    /// Its notches and struck edge, from the regular grid.
    pub notches: Notches,
    /// Beams per honeycomb wall.
    pub wall_segments: u32,
    /// Bulk material (maraging steel 18Ni(300)).
    pub material: Material,
    /// Thickness B, m.
    pub thickness_m: f64,
    /// Mass lumping rule.
    pub mass_rule: MassRule,
    /// Rotational inertia.
    pub alpha: Alpha,
    /// Time step policy.
    pub time_step: TimeStep,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Speed of the struck edge, m/s (+x).
    pub impact_velocity_m_s: f64,
    /// Simulated time, s.
    pub max_time_s: f64,
    /// Unstable above this ledger closure.
    pub ledger_bound: f64,
    /// Which bonds at Ψ0 break.
    pub break_rule: BreakRule,
    /// Keep the final state (the crack picture).
    pub keep_final_state: bool,
}

impl KalthoffScene {
    /// The benchmark on a regular grid of `nx` particles (square) or cells (honeycomb) across
    /// the impact direction, honeycomb walls 0.1·L wide, physical rotational inertia, no
    /// damping, Δt = 0.1·Δt_crit, bonds breaking in tension.
    pub fn benchmark(kind: LatticeKind, nx: usize) -> Result<Self, CoreError> {
        let plate = Plate::benchmark(kind, nx);
        let (grid, notches) = plate.grid()?;
        Ok(KalthoffScene {
            plate,
            grid,
            notches,
            wall_segments: 1,
            material: MARAGING_STEEL,
            thickness_m: PLATE_THICKNESS_M,
            mass_rule: MassRule::Cell,
            alpha: Alpha::Physical,
            time_step: TimeStep::FractionOfCritical(0.1),
            damping_rate_per_s: 0.0,
            impact_velocity_m_s: IMPACT_VELOCITY_M_S,
            max_time_s: DURATION_S,
            ledger_bound: 1e-3,
            break_rule: BreakRule::EnergyInTension,
            keep_final_state: false,
        })
    }

    /// Check every number, so no value can make the run panic.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.material.validate()?;
        let bad = |k: &str, why: String| Err(CoreError::bad(k, why));
        for (k, v) in [("thickness_m", self.thickness_m), ("max_time_s", self.max_time_s), ("ledger_bound", self.ledger_bound)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, format!("{v} must be a positive finite number"));
            }
        }
        if !(self.impact_velocity_m_s.is_finite() && self.impact_velocity_m_s != 0.0) {
            return bad("impact_velocity_m_s", format!("{} must be finite and not zero", self.impact_velocity_m_s));
        }
        if !(self.damping_rate_per_s.is_finite() && self.damping_rate_per_s >= 0.0) {
            return bad("damping_rate_per_s", format!("{} must be finite and not negative", self.damping_rate_per_s));
        }
        if self.notches.struck.is_empty() || self.notches.walls.iter().any(|w| w.is_empty()) {
            return bad("notch_offset_m", "the notches cut no wall or leave no struck edge between them".into());
        }
        if self.notches.walls.iter().flatten().any(|&k| k as usize >= self.grid.walls.len()) || self.notches.struck.iter().any(|&p| p as usize >= self.grid.len()) {
            return bad("grid", "the notches do not belong to this grid".into());
        }
        check_step_and_alpha(self.time_step, self.alpha)
    }

    /// The strip whose critical state sets Ψ0: the same lattice, spacing, walls and material,
    /// regular, [`CALIBRATION_NX_SQUARE`] or [`CALIBRATION_NX_HONEYCOMB`] across.
    pub fn calibration_strip(&self) -> Result<Scene, CoreError> {
        let d = self.grid.spacing_m;
        let width_over_l = self.grid.walls.first().map(|w| w.width_m / d).unwrap_or(0.1);
        let (segments, mass_rule, alpha) = (self.wall_segments, self.mass_rule, self.alpha);
        crate::strip::calibration_strip_of(self.grid.kind, d, width_over_l, segments, self.material, self.thickness_m, mass_rule, alpha, self.time_step, self.damping_rate_per_s, self.ledger_bound)
    }
}

/// What a Kalthoff–Winkler run measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KalthoffResult {
    /// Propagated (at least one crack left its notch), no initiation, or unstable.
    pub status: Status,
    /// Diagnostic of an unstable run.
    pub diagnostic: Option<String>,
    /// Grid family.
    pub lattice: LatticeKind,
    /// Particles.
    pub particles: usize,
    /// Bonds.
    pub bonds: usize,
    /// Grid spacing, m.
    pub spacing_m: f64,
    /// Ψ0 from the calibration strip, J/m³.
    pub psi0: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Stability limit, s.
    pub dt_crit_s: f64,
    /// Steps.
    pub steps: u64,
    /// The crack from the upper notch.
    pub upper: CrackPath,
    /// The crack from the lower notch.
    pub lower: CrackPath,
    /// Both angles (upper, lower), degrees.
    pub crack_angle_deg: [Option<f64>; 2],
    /// Which bonds at Ψ0 broke.
    pub break_rule: BreakRule,
    /// Bonds broken.
    pub broken_bonds: u32,
    /// Broken bonds in neither crack.
    pub off_crack_broken: u32,
    /// Energy ledger.
    pub ledger: Ledger,
    /// Largest ledger closure.
    pub max_ledger_closure: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// The struck edge's particles, for the picture.
    pub struck_particles: Vec<u32>,
    /// Notch lines and tips, for the picture: (line y, tip x) per notch, m.
    pub notch_m: [(f64, f64); 2],
    /// Final state, when kept.
    pub final_state: Option<FinalState>,
}

/// Run a Kalthoff–Winkler scene.
pub fn run_kalthoff(sc: &KalthoffScene) -> Result<KalthoffResult, CoreError> {
    run_kalthoff_in(sc, &Serial)
}

/// [`run_kalthoff`] with the step's tasks on `pool`: the same bits for any pool. The plate
/// runs as the specimen [`specimen_of`] describes, on the scene's own (possibly perturbed)
/// grid: one experiment implementation for every specimen.
pub fn run_kalthoff_in(sc: &KalthoffScene, pool: &dyn Pool) -> Result<KalthoffResult, CoreError> {
    sc.validate()?;
    let b = built(sc)?;
    let r = crate::specimen::run::run_specimen(&b, sc.keep_final_state, pool, &crate::stability::NoMemo)?;
    let path = |name: &str| r.crack(name).map(|c| c.path.clone()).unwrap_or_default();
    let (upper, lower) = (path("upper"), path("lower"));
    let n = &sc.notches;
    Ok(KalthoffResult {
        status: r.status,
        diagnostic: r.diagnostic,
        lattice: r.lattice,
        particles: r.particles,
        bonds: r.bonds,
        spacing_m: r.spacing_m,
        psi0: r.psi0,
        dt_s: r.dt_s,
        dt_crit_s: r.dt_crit_s,
        steps: r.steps,
        crack_angle_deg: [upper.angle_deg, lower.angle_deg],
        upper,
        lower,
        break_rule: r.break_rule,
        broken_bonds: r.broken_bonds,
        off_crack_broken: r.off_crack_broken,
        ledger: r.ledger,
        max_ledger_closure: r.max_ledger_closure,
        wall_s: r.wall_s,
        struck_particles: n.struck.clone(),
        notch_m: [(n.line_y_m[0], n.tip_x_m[0]), (n.line_y_m[1], n.tip_x_m[1])],
        final_state: r.final_state,
    })
}

/// The scene's plate as a specimen: its rectangle, the two notches as pre-cracks on the lines
/// [`kalthoff_grid`] found, the struck edge between them driven along +x and held across, Ψ0
/// from the calibration strip, each crack measured in its notch's frame (positive across away
/// from the centre line) — what `studies/scenes/kalthoff-winkler-specimen.toml` writes out.
pub fn specimen_of(sc: &KalthoffScene) -> Result<SpecimenDef, CoreError> {
    use crate::specimen::model::*;
    let (p, n, d) = (&sc.plate, &sc.notches, sc.grid.spacing_m);
    let TimeStep::FractionOfCritical(dt_fraction) = sc.time_step else {
        return Err(CoreError::bad("dt_s", "the plate runs at a fraction of dt_crit"));
    };
    let notch = |name: &str, y: f64| PreCrackDef { name: name.into(), from_m: [0.0, y], to_m: [p.notch_length_m, y], snap_to_walls: false };
    let crack = |name: &str, sign: f64| MeasurementDef { precrack: Some(name.into()), across_sign: Some(sign), ..MeasurementDef::named(name, MeasureKind::Crack) };
    let (lo, hi) = (n.line_y_m[1], n.line_y_m[0]);
    let struck = RegionDef { name: "struck".into(), edge: None, box_m: Some([[-0.25 * d, lo + 0.25 * d], [0.25 * d, hi - 0.25 * d]]), circle: None, polygon_m: None, band: None, near_hole: None, union: None, within: None };
    let m = sc.material;
    Ok(SpecimenDef {
        scene: "specimen".into(),
        name: "kalthoff-winkler".into(),
        lattice: LatticeDef { kind: p.kind, nx: Some(p.nx), spacing_m: None, wall_width_over_l: (p.kind != LatticeKind::Square).then_some(p.wall_width_over_l), element: crate::lattice::Element::Paper, kappa: None, wall_segments: Some(sc.wall_segments), angle_deg: 0.0, voronoi: None, file: None },
        material: MaterialDef { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m, thickness_m: sc.thickness_m },
        domain: DomainDef { rectangle_m: Some([[0.0, 0.0], [p.width_m, p.height_m]]), polygon_m: None, holes: Vec::new(), notches: Vec::new(), debris_max_nodes: None },
        precracks: vec![notch("upper", hi), notch("lower", lo)],
        regions: vec![struck],
        supports: Vec::new(),
        loads: Vec::new(),
        initial_velocity: Vec::new(),
        strikers: vec![StrikerDef { region: "struck".into(), axis: AxisDef::X, speed_m_per_s: sc.impact_velocity_m_s, mass_kg: None }],
        materials: Vec::new(),
        fracture: FractureDef { psi0_from: Some(Psi0From::Strip), break_rule: sc.break_rule, ..FractureDef::default() },
        measurements: vec![crack("upper", 1.0), crack("lower", -1.0)],
        stop: StopDef { time_s: sc.max_time_s, crack_reaches: None, arrested_after_s: None, arrested_after: None },
        numerics: NumericsDef {
            dt_fraction,
            damping_rate_per_s: sc.damping_rate_per_s,
            ledger_bound: sc.ledger_bound,
            alpha: sc.alpha.into(),
            mass_rule: sc.mass_rule,
            preload: false,
            preload_start: crate::specimen::model::PreloadStart::Affine,
            stability_lattice: StabilityLattice::AsRun,
            log_breaks: false,
            break_instant: crate::system::BreakInstant::Step,
        },
        disorder: None,
    })
}

/// The specimen of `sc` built on its regular grid, checked to have the scene's notches and
/// struck edge, then moved onto the scene's own grid.
fn built(sc: &KalthoffScene) -> Result<crate::specimen::Built, CoreError> {
    let b = crate::specimen::build(&specimen_of(sc)?)?;
    let n = &sc.notches;
    let same = b.precracks.iter().zip(&n.walls).all(|(c, w)| &c.walls == w) && b.region("struck").is_some_and(|r| r.nodes == n.struck);
    if !same {
        return Err(CoreError::Topology("the plate's specimen does not cut the scene's notches or strike its edge".into()));
    }
    crate::specimen::with_grid(&b, sc.grid.clone())
}
