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

use crate::cluster::{CrackCluster, CrackFrame, Join};
use crate::dynamics::{Control, StepInfo};
use crate::effects::Effect;
use crate::error::CoreError;
use crate::hammer::{Axis, Hammer};
use crate::lattice::{honeycomb::honeycomb_grid, square::square_grid, Alpha, Grid, Lattice, LatticeKind, MassRule};
use crate::ledger::Ledger;
use crate::material::Material;
use crate::pipeline::{self, Experiment, Run, Setup};
use crate::pool::{Pool, Serial};
use crate::result::{FinalState, Status};
use crate::scene::{check_step_and_alpha, Scene, StopRules, TimeStep};
use crate::system::{BreakRule, System};

/// Particles across the calibration strip's width (square grid): the paper's 200.
pub const CALIBRATION_NX_SQUARE: usize = 200;
/// Cells across the calibration strip's width (honeycomb): the shipped honeycomb strip's 46.
pub const CALIBRATION_NX_HONEYCOMB: usize = 46;
/// The calibration strip's height over its width: the paper's 0.23 m / 0.305 m.
pub const CALIBRATION_ASPECT: f64 = 0.23 / 0.305;
/// The calibration strip's pre-crack: 2 spacings (square), 5 cells (honeycomb), the scene-file defaults.
pub const CALIBRATION_CRACK_SQUARE: usize = 2;
/// See [`CALIBRATION_CRACK_SQUARE`].
pub const CALIBRATION_CRACK_HONEYCOMB: usize = 5;
/// Crack bonds behind the notch tip by more than this many spacings are left out of the angle
/// fit (damage along the notch flanks is not the crack's path).
pub const FIT_BEHIND_TIP_SPACINGS: f64 = 1.0;
/// Fewest crack bonds for an angle.
pub const MIN_FIT_BONDS: usize = 5;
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
    nearest_wall_line_on(g, 1, target)
}

/// The coordinate `axis` (1: y, for a horizontal cut; 0: x, for a vertical one) of the
/// midpoints of the walls perpendicular to such a cut, nearest `target`: the line that cut
/// crosses those walls on, and nothing else.
pub(crate) fn nearest_wall_line_on(g: &Grid, axis: usize, target: f64) -> f64 {
    let (along, across) = if axis == 1 { (&g.x, &g.y) } else { (&g.y, &g.x) };
    g.walls
        .iter()
        .filter(|w| (along[w.j as usize] - along[w.i as usize]).abs() < 1e-9 * g.spacing_m)
        .map(|w| 0.5 * (across[w.i as usize] + across[w.j as usize]))
        .min_by(|a, b| (a - target).abs().total_cmp(&(b - target).abs()))
        .unwrap_or(target)
}

/// Everything one Kalthoff–Winkler run needs.
#[derive(Clone, Debug)]
pub struct KalthoffScene {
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
        let (grid, notches) = kalthoff_grid(kind, nx, PLATE_WIDTH_M, PLATE_HEIGHT_M, NOTCH_LENGTH_M, NOTCH_OFFSET_M, 0.1)?;
        Ok(KalthoffScene {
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
        calibration_strip_of(self.grid.kind, d, width_over_l, segments, self.material, self.thickness_m, mass_rule, alpha, self.time_step, self.damping_rate_per_s, self.ledger_bound)
    }
}

/// The Nilsson strip of a lattice kind, spacing `d` (l0 or L) and wall width whose critical
/// state sets Ψ0 for a plate or specimen of that lattice: regular, [`CALIBRATION_NX_SQUARE`] or
/// [`CALIBRATION_NX_HONEYCOMB`] across, [`CALIBRATION_ASPECT`] high.
#[allow(clippy::too_many_arguments)]
pub fn calibration_strip_of(kind: LatticeKind, d: f64, width_over_l: f64, wall_segments: u32, material: Material, thickness_m: f64, mass_rule: MassRule, alpha: Alpha, time_step: TimeStep, damping_rate_per_s: f64, ledger_bound: f64) -> Result<Scene, CoreError> {
    let grid = match kind {
        LatticeKind::Square => {
            let w = (CALIBRATION_NX_SQUARE - 1) as f64 * d;
            square_grid(CALIBRATION_NX_SQUARE, w, CALIBRATION_ASPECT * w, CALIBRATION_CRACK_SQUARE, true)?
        }
        LatticeKind::Honeycomb => {
            let w = CALIBRATION_NX_HONEYCOMB as f64 * 3f64.sqrt() * d;
            honeycomb_grid(CALIBRATION_NX_HONEYCOMB, w, CALIBRATION_ASPECT * w, CALIBRATION_CRACK_HONEYCOMB, width_over_l)?
        }
    };
    Ok(Scene {
        grid,
        wall_segments,
        material,
        thickness_m,
        mass_rule,
        alpha,
        time_step,
        damping_rate_per_s,
        stop: StopRules::default(),
        ledger_bound,
        energy_from: crate::scene::EnergyFrom::Bulk,
        normalise_by: crate::scene::SpeedScale::Bulk,
        keep_final_state: false,
        keep_history: false,
    })
}

/// One crack's path from its notch tip.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackPath {
    /// First break joined to this crack, s.
    pub initiation_s: Option<f64>,
    /// Bonds in the crack cluster.
    pub bonds: u32,
    /// Farthest crack bond from the notch tip, m.
    pub length_m: f64,
    /// Angle of the least-squares line through the tip and the crack bonds, from the notch
    /// direction, degrees, positive away from the centre line (the experiment: about +70).
    pub angle_deg: Option<f64>,
    /// Root-mean-square distance of the fitted bonds from that line, m.
    pub fit_rms_m: Option<f64>,
    /// Bonds in the fit.
    pub fit_bonds: u32,
    /// The same fit over the crack bonds on the outer side only (across > half a spacing,
    /// away from the struck part), degrees: the kinked branch alone where the struck part
    /// also shears out along the notch line and joins the cluster (the honeycomb).
    pub outer_angle_deg: Option<f64>,
    /// Bonds in the outer fit.
    pub outer_fit_bonds: u32,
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

/// [`run_kalthoff`] with the step's tasks on `pool`: the same bits for any pool.
pub fn run_kalthoff_in(sc: &KalthoffScene, pool: &dyn Pool) -> Result<KalthoffResult, CoreError> {
    pipeline::run(Kalthoff::new(sc)?, None, pool)
}

/// The Kalthoff–Winkler impact as an [`Experiment`].
pub struct Kalthoff<'s> {
    sc: &'s KalthoffScene,
    lat: Lattice,
    struck: Vec<usize>,
    frames: [CrackFrame; 2],
    clusters: Vec<CrackCluster>,
}

impl<'s> Kalthoff<'s> {
    /// The plate of `sc`, checked, its lattice built.
    pub fn new(sc: &'s KalthoffScene) -> Result<Self, CoreError> {
        sc.validate()?;
        let lat = Lattice::from_grid(&sc.grid, sc.wall_segments, sc.thickness_m, sc.material.rho_kg_m3, sc.mass_rule, sc.alpha)?;
        let n = &sc.notches;
        // Each crack's own frame: along the notch (+x), positive across away from the centre line.
        let frame = |k: usize, side: f64| CrackFrame { origin_m: (0.0, n.line_y_m[k]), along: (1.0, 0.0), across: (0.0, side) };
        Ok(Kalthoff { sc, lat, struck: n.struck.iter().map(|&p| p as usize).collect(), frames: [frame(0, 1.0), frame(1, -1.0)], clusters: Vec::new() })
    }

    /// The struck edge moves with the projectile: prescribed, its mass the projectile's.
    fn hold_struck(&self, s: &mut System) {
        crate::striker::hold_contact(s, &self.struck);
    }

    /// The path of crack `k` from its tip.
    fn path(&self, k: usize) -> CrackPath {
        crack_path(&self.clusters[k], self.sc.notches.tip_x_m[k], self.lat.spacing_m)
    }
}

/// The path of the crack `c` whose front started at `tip` (along its frame), on a lattice of
/// spacing `spacing_m`: its length, initiation and the angle fits through the tip.
pub fn crack_path(c: &CrackCluster, tip: f64, spacing_m: f64) -> CrackPath {
    let behind = FIT_BEHIND_TIP_SPACINGS * spacing_m;
    let pts: Vec<(f64, f64)> = c.crack_breaks().map(|b| (b.along_m - tip, b.across_m)).filter(|&(a, _)| a >= -behind).collect();
    let fit = (pts.len() >= MIN_FIT_BONDS).then(|| line_through_origin(&pts));
    let outer: Vec<(f64, f64)> = pts.iter().copied().filter(|&(_, c)| c > 0.5 * spacing_m).collect();
    let outer_fit = (outer.len() >= MIN_FIT_BONDS).then(|| line_through_origin(&outer));
    CrackPath {
        initiation_s: c.crack_breaks().map(|b| b.t_s).next(),
        bonds: c.members,
        length_m: c.crack_breaks().map(|b| (b.along_m - tip).hypot(b.across_m)).fold(0.0, f64::max),
        angle_deg: fit.map(|f| f.0),
        fit_rms_m: fit.map(|f| f.1),
        fit_bonds: if fit.is_some() { pts.len() as u32 } else { 0 },
        outer_angle_deg: outer_fit.map(|f| f.0),
        outer_fit_bonds: if outer_fit.is_some() { outer.len() as u32 } else { 0 },
    }
}

/// The total-least-squares line through the origin of `pts`: its angle from +x in degrees,
/// pointing where the points lie on average, and the rms perpendicular distance, m.
pub fn line_through_origin(pts: &[(f64, f64)]) -> (f64, f64) {
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for &(x, y) in pts {
        sxx += x * x;
        sxy += x * y;
        syy += y * y;
    }
    // The principal axis of the second moments about the origin.
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (c, s) = (theta.cos(), theta.sin());
    let mean_proj: f64 = pts.iter().map(|&(x, y)| x * c + y * s).sum();
    let theta = if mean_proj < 0.0 { theta + std::f64::consts::PI } else { theta };
    let theta = (theta + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
    let rms = (pts.iter().map(|&(x, y)| (y * c - x * s).powi(2)).sum::<f64>() / pts.len() as f64).sqrt();
    (theta.to_degrees(), rms)
}

impl Experiment for Kalthoff<'_> {
    type Output = KalthoffResult;

    fn lattice(&self) -> &Lattice {
        &self.lat
    }

    fn setup(&self) -> Setup {
        let sc = self.sc;
        Setup {
            material: sc.material,
            thickness_m: sc.thickness_m,
            time_step: sc.time_step,
            damping_rate_per_s: sc.damping_rate_per_s,
            ledger_bound: sc.ledger_bound,
            keep_final_state: sc.keep_final_state,
            keep_history: false,
        }
    }

    fn hold_for_stability(&self, s: &mut System) {
        self.hold_struck(s);
    }

    fn prepare(&mut self, s: &mut System, _dt_s: f64) -> Result<f64, CoreError> {
        let psi0 = crate::strip::calibrate_psi0(&self.sc.calibration_strip()?)?;
        self.hold_struck(s);
        s.break_rule = self.sc.break_rule;
        for k in 0..s.slots() {
            s.bphi_crit[k] = psi0 * s.barea[k] * s.bl[k];
        }
        let g = &self.sc.grid;
        let wall_cells = g.wall_cells();
        let n = &self.sc.notches;
        self.clusters = (0..2)
            .map(|k| {
                let cells: Vec<u32> = n.walls[k].iter().flat_map(|&w| wall_cells[w as usize]).collect();
                let mids: Vec<(f64, f64)> = n.walls[k].iter().map(|&w| {
                    let w = g.walls[w as usize];
                    (0.5 * (g.x[w.i as usize] + g.x[w.j as usize]), 0.5 * (g.y[w.i as usize] + g.y[w.j as usize]))
                }).collect();
                self.frames[k].cluster(Join::Cells, self.lat.cells, &cells, &mids, n.tip_x_m[k])
            })
            .collect();
        Ok(psi0)
    }

    fn max_time_s(&self) -> f64 {
        self.sc.max_time_s
    }

    fn effects(&mut self) -> Vec<Box<dyn Effect>> {
        vec![Box::new(Hammer::driven(self.struck.clone(), Axis::X, self.sc.impact_velocity_m_s))]
    }

    fn record_break(&mut self, t_s: f64, b: usize) {
        // Each crack takes what touches it; damage in neither is off-crack.
        for (c, f) in self.clusters.iter_mut().zip(&self.frames) {
            c.record(f.break_of(&self.lat, t_s, b));
        }
    }

    fn control(&mut self, _info: &StepInfo) -> Control {
        Control::Continue
    }

    fn finish(self, run: Run<'_>) -> KalthoffResult {
        let (upper, lower) = (self.path(0), self.path(1));
        let outcome = &run.outcome;
        let status = if outcome.unstable.is_some() {
            Status::Unstable
        } else if upper.bonds + lower.bonds == 0 {
            Status::NoInitiation
        } else {
            Status::Propagated
        };
        let in_crack = (0..run.broken_pairs.len()).filter(|&i| self.clusters.iter().any(|c| c.in_crack[i])).count() as u32;
        let n = &self.sc.notches;
        KalthoffResult {
            status,
            diagnostic: outcome.unstable.clone(),
            lattice: self.lat.kind,
            particles: self.lat.particles(),
            bonds: self.lat.bonds(),
            spacing_m: self.lat.spacing_m,
            psi0: run.psi0,
            dt_s: run.dt_s,
            dt_crit_s: run.dt_crit_s,
            steps: outcome.steps,
            crack_angle_deg: [upper.angle_deg, lower.angle_deg],
            upper,
            lower,
            break_rule: self.sc.break_rule,
            broken_bonds: run.broken_pairs.len() as u32,
            off_crack_broken: run.broken_pairs.len() as u32 - in_crack,
            ledger: outcome.ledger,
            max_ledger_closure: outcome.max_closure,
            wall_s: run.wall_s,
            struck_particles: n.struck.clone(),
            notch_m: [(n.line_y_m[0], n.tip_x_m[0]), (n.line_y_m[1], n.tip_x_m[1])],
            final_state: run.final_state,
        }
    }
}
