//! A built specimen as one [`Experiment`] on the shared pipeline: supports, strikers and
//! initial velocities set, the optional static pre-load, Ψ0 on every bond (unbreakable regions
//! excepted), one crack cluster per crack measurement, probes for the reactions, and the stop
//! rules. The operations and their order are the built-in experiments', so a file that
//! describes one of them gives its bits.

use super::boundary::{Holds, Motion, Motions, Probe, ReactionSeries, PROBE_SAMPLES};
use super::build::Built;
use super::checks::TimeFn;
use super::model::{ArrestRule, AxisDef, Dof, FrontFrom, MeasureKind, Psi0From, StabilityLattice};
use crate::cluster::{ArrestWatch, CrackCluster, CrackFrame, Join};
use crate::dynamics::{Control, StepInfo};
use crate::effects::Effect;
use crate::error::CoreError;
use crate::crack::{crack_path, CrackPath};
use crate::lattice::Lattice;
use crate::ledger::Ledger;
use crate::measure::{cell_pitch_m, relaxed_arrest_window_s, ARREST_PACE_FACTOR};
use crate::pipeline::{self, Experiment, Run, Setup};
use crate::pool::Pool;
use crate::result::{FinalState, Status};
use crate::stability::{lowest_ritz_omega_sq, relaxation_time_s, StabilityMemo};
use crate::striker::{Axis, Hammer};
use crate::system::{BreakRule, System};
use std::sync::{Arc, Mutex};

/// Why the time loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// `stop.time_s` reached.
    Time,
    /// `stop.crack_reaches` met.
    CrackReached,
    /// `stop.arrested_after_s` met.
    Arrested,
    /// A non-finite state or a broken ledger.
    Unstable,
}

/// A crack measurement's result.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackMeasure {
    /// Path, length and angle from the tip.
    #[serde(flatten)]
    pub path: CrackPath,
    /// The front's distance past the pre-crack tip, m.
    pub front_past_tip_m: f64,
    /// Front advances.
    pub advances: u32,
    /// Least-squares front speed over every advance, m/s.
    pub mean_velocity_m_s: Option<f64>,
    /// The velocity window's measurement, when the file asks for one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowMeasure>,
    /// The crack bonds' extent across the crack's line, m.
    #[serde(default)]
    pub across_extent_m: f64,
    /// Every front advance, when the file asks (`front_history = true`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub front: Option<FrontHistory>,
    /// G over the velocity window, J/m² ([`crate::release`]), with the break log and a window.
    /// The ledger is the whole specimen's: with several cracks running, one balance feeds all.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_window_j_m2: Option<f64>,
    /// The running G(v) along this front, with the break log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub g_running: Option<Vec<crate::release::ReleasePoint>>,
    /// The path's roughness from the front's start ([`crate::roughness`]), with the break log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness: Option<crate::roughness::Roughness>,
    /// The far field, when the file asks (`far_field`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub far_field: Option<FarField>,
    /// The specimen's first break seen from this crack's front start (none without a break).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_break: Option<FirstBreak>,
    /// Under a `delta_opening`: the static state's most loaded wall and the initiation Δ.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_tip: Option<StaticTip>,
}

/// A crack front's advances.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FrontHistory {
    /// When, s.
    pub t_s: Vec<f64>,
    /// The front's position along the crack from its frame's origin, m.
    pub along_m: Vec<f64>,
}

impl FrontHistory {
    /// The front at `t_s`: the last advance at or before it, or `start_m` before the first.
    pub fn at(&self, t_s: f64, start_m: f64) -> f64 {
        match self.t_s.partition_point(|&t| t <= t_s) {
            0 => start_m,
            k => self.along_m[k - 1],
        }
    }
}

/// What a striker measurement recorded.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StrikerSeries {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// The striker's velocity along its axis, m/s.
    pub velocity_m_s: Vec<f64>,
    /// The lattice's force on it along its axis, N.
    pub force_n: Vec<f64>,
    /// Σ force·Δt over every step, N·s.
    pub impulse_n_s: f64,
    /// Its velocity after the last step, m/s.
    pub final_velocity_m_s: f64,
    /// Mass × (final − initial velocity), N·s (none for a driven striker).
    pub momentum_change_n_s: Option<f64>,
}

/// What a crack measurement's velocity window saw (the strip's measurement).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowMeasure {
    /// Its start and end, along the crack from its frame's origin, m.
    pub from_m: f64,
    /// See `from_m`.
    pub to_m: f64,
    /// The front passed its end.
    pub crossed: bool,
    /// The front's least-squares speed inside it, when it crossed (three advances at least), m/s.
    pub velocity_m_s: Option<f64>,
    /// Paths crossing its end (0 when the front did not reach it).
    pub branches: u32,
    /// Most paths across any line the front passed.
    pub max_branches: u32,
    /// The straight-band tip's least-squares speed inside it, when it crossed it (`band_rows`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub band_velocity_m_s: Option<f64>,
}

/// A beam-strain measurement's result.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeamStrain {
    /// Beams measured.
    pub beams: u32,
    /// Largest axial strain.
    pub max: f64,
    /// Reference midpoint of the beam that has it, m.
    pub max_at_m: [f64; 2],
    /// Mean axial strain.
    pub mean: f64,
}

/// A crack measured from a point collects, unless its file says otherwise, the breaks
/// connected to the cells with a corner within this many spacings of it.
pub const START_CELLS_SPACINGS: f64 = 1.5;

/// Where a crack measurement not grown from a pre-crack starts: `from_m`, or the edge of
/// circular hole `from_hole` where `direction` leaves it (None when neither is usable).
pub fn crack_start(d: &super::model::SpecimenDef, m: &super::model::MeasurementDef) -> Option<[f64; 2]> {
    match (m.from_m, m.from_hole, m.direction) {
        (Some(f), None, _) => Some(f),
        (None, Some(h), Some(dir)) => {
            let hole = d.domain.holes.get(h)?;
            let (c, r) = (hole.centre_m?, hole.radius_m?);
            let n = dir[0].hypot(dir[1]);
            (n > 0.0).then(|| [c[0] + r * dir[0] / n, c[1] + r * dir[1] / n])
        }
        _ => None,
    }
}

/// A crack from a hole's edge collects, unless its file says otherwise, the breaks connected
/// to the cells within this fraction of the hole's radius of where it starts: the largest
/// strain of a staircase hole sits a few rows off its equator, farther on a larger hole.
pub const START_HOLE_RADII: f64 = 0.5;

/// How far from its start a crack measurement's starting cells reach, m.
pub fn start_reach(d: &super::model::SpecimenDef, m: &super::model::MeasurementDef, spacing_m: f64) -> f64 {
    let hole_radius = m.from_hole.and_then(|h| d.domain.holes.get(h)).and_then(|h| h.radius_m);
    m.start_radius_m.unwrap_or(match hole_radius {
        Some(r) => START_HOLE_RADII * r,
        None => START_CELLS_SPACINGS * spacing_m,
    })
}

/// Beams within this angle of a beam-strain measurement's direction are measured, degrees.
pub const BEAM_STRAIN_CONE_DEG: f64 = 30.0;

/// One named measurement's result.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum Measured {
    /// A crack.
    Crack {
        /// Its name.
        name: String,
        /// What it measured.
        #[serde(flatten)]
        crack: CrackMeasure,
    },
    /// Axial strain of a region's beams.
    #[serde(rename = "beam_strain")]
    BeamStrain {
        /// Its name.
        name: String,
        /// What it measured.
        #[serde(flatten)]
        strain: BeamStrain,
    },
    /// A reaction.
    Reaction {
        /// Its name.
        name: String,
        /// What it recorded.
        #[serde(flatten)]
        series: ReactionSeries,
    },
    /// A striker.
    Striker {
        /// Its name.
        name: String,
        /// What it recorded.
        #[serde(flatten)]
        series: StrikerSeries,
    },
}

impl Measured {
    /// Its name.
    pub fn name(&self) -> &str {
        match self {
            Measured::Crack { name, .. } | Measured::Reaction { name, .. } | Measured::BeamStrain { name, .. } | Measured::Striker { name, .. } => name,
        }
    }
}

/// What a specimen run reports.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SpecimenResult {
    /// The specimen's name.
    pub name: String,
    /// Propagated, arrested, no initiation or unstable.
    pub status: Status,
    /// Why the loop ended.
    pub stopped_by: StopReason,
    /// Diagnostic of an unstable run.
    pub diagnostic: Option<String>,
    /// Grid family.
    pub lattice: crate::lattice::LatticeKind,
    /// Particles.
    pub particles: usize,
    /// Bonds.
    pub bonds: usize,
    /// Grid nodes the domain, holes and notches removed.
    pub removed_nodes: usize,
    /// Grid spacing, m.
    pub spacing_m: f64,
    /// The bulk material's shear wave speed c2 = √(G/ρ), m/s.
    #[serde(default)]
    pub c2_m_s: f64,
    /// The critical opening the run set (`critical_opening.energy_from = "lattice"`), m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub critical_opening_m: Option<f64>,
    /// The ledger against time, when kept for the run's pictures.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub history: Option<crate::history::History>,
    /// The regular lattice's own long-wave shear speed along its rows, rotations free (a
    /// periodic cell of its kind, spacing, walls, beams per wall, material and mass rule; the
    /// strip's `c2_lattice_m_s`), m/s; NaN (null in JSON) on a foam.
    #[serde(default, deserialize_with = "crate::result::null_as_nan")]
    pub c2_lattice_m_s: f64,
    /// The regular lattice's own Rayleigh speed (isotropic lattices: the plane-stress Rayleigh
    /// equation at its cell's ν*, times c2), m/s; a foam of a given relative density: its
    /// regular honeycomb's; NaN (null) on the orthotropic square grid and other foams.
    #[serde(default = "crate::result::nan", deserialize_with = "crate::result::null_as_nan")]
    pub c_r_lattice_m_s: f64,
    /// Ψ0, J/m³.
    pub psi0: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Stability limit, s.
    pub dt_crit_s: f64,
    /// Steps.
    pub steps: u64,
    /// Which bonds at Ψ0 broke.
    pub break_rule: BreakRule,
    /// Bonds broken.
    pub broken_bonds: u32,
    /// Broken bonds in no crack measurement.
    pub off_crack_broken: u32,
    /// Energy ledger.
    pub ledger: Ledger,
    /// Largest ledger closure.
    pub max_ledger_closure: f64,
    /// The ledger's closure after the last step.
    #[serde(default)]
    pub ledger_closure: f64,
    /// The static pre-load's Newton iterations and final residual (relative to the largest
    /// bond force), with `numerics.preload`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub preload: Option<PreloadReport>,
    /// The slowest relaxation time of the damped lattice the arrest window was built on
    /// (`stop.arrested_after = "relaxation"`), s.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relaxation_time_s: Option<f64>,
    /// The lattice's momentum after the last step (strikers' contacts, whose mass is the
    /// strikers', left out), N·s (x, y).
    #[serde(default)]
    pub momentum_n_s: [f64; 2],
    /// The arrest window the crack measurements waited, s (none without an arrest rule).
    #[serde(default)]
    pub arrest_window_s: Option<f64>,
    /// Arrest certificates tried (`stop.arrested_after = "certified"`).
    #[serde(default)]
    pub arrest_certificates: u32,
    /// The certificate that ended the run, when one did.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<crate::certify::Certificate>,
    /// Wall seconds.
    pub wall_s: f64,
    /// Each measurement, in file order.
    pub measurements: Vec<Measured>,
    /// The frame sink's error, if it failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frames_error: Option<String>,
    /// Every break, when asked for (`numerics.log_breaks`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub breaks: Option<Vec<crate::breaks::BreakEvent>>,
    /// The breaks' bursts ([`crate::breaks::bursts`]), with the break log.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bursts: Option<Vec<crate::breaks::Burst>>,
    /// Final state, when kept.
    pub final_state: Option<FinalState>,
}

impl SpecimenResult {
    /// The crack measurement named `name`.
    pub fn crack(&self, name: &str) -> Option<&CrackMeasure> {
        self.measurements.iter().find_map(|m| match m {
            Measured::Crack { name: n, crack } if n == name => Some(crack),
            _ => None,
        })
    }
}

struct Crack {
    name: String,
    frame: CrackFrame,
    tip: f64,
    cluster: CrackCluster,
    watch: ArrestWatch,
    /// The velocity window, along, m.
    window: Option<(f64, f64)>,
    /// Stop once the front passes this along, m (`stop.crack_reaches.ligament_fraction`).
    stop_at_m: Option<f64>,
    /// Report every advance.
    history: bool,
    /// The ledger along this front, with the break log.
    release: Option<crate::release::ReleaseSampler>,
    /// The far field, when asked for.
    far_field: Option<FarField>,
    /// The straight-band tip, in the crack's frame, when asked for (`band_rows`).
    band: Option<crate::crack::TipTracker>,
    /// Arrested once its window passes even if it never grew (`arrest_before_growth`).
    arrest_before_growth: bool,
    /// The specimen's first break, in this crack's frame.
    first_break: Option<FirstBreak>,
    /// Under a `delta_opening`: the static state's most loaded wall.
    static_tip: Option<StaticTip>,
}

/// The specimen's first breaks (every break of the first step that breaks any), seen from a
/// crack's front start: whether the crack started at its tip, or the lattice broke first
/// somewhere else (a grip, a corner, the far field).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FirstBreak {
    /// When, s.
    pub t_s: f64,
    /// Breaks in that step.
    pub bonds: u32,
    /// The midpoint of the one farthest from the front's start, along the crack's line from
    /// it, m.
    pub along_m: f64,
    /// And across the line, m.
    pub across_m: f64,
    /// Every one within [`FIRST_BREAK_TIP_PITCHES`] cell pitches of the front's start.
    pub at_tip: bool,
}

/// A first break counts as at the tip within this many cell pitches of the front's start:
/// the tip's own cell and its neighbours (a released tip over its threshold breaks a few walls
/// in its first step), not the next cell but one.
pub const FIRST_BREAK_TIP_PITCHES: f64 = 2.5;

/// The cracked specimen's static state under a `delta_opening`: its most loaded breakable wall,
/// how near its threshold, and the Δ at which it reaches it (the linear lattice's initiation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StaticTip {
    /// The wall's load over its threshold, as an amplitude (σ/σ_f under the stress rule,
    /// √(Φ/Φ0) under an energy rule): linear in the opening.
    pub ratio: f64,
    /// Δ/ratio: the load at which the static crack starts.
    pub delta_initiation: f64,
    /// The wall's midpoint along the crack's line from the front's start, m.
    pub along_m: f64,
    /// And across, m.
    pub across_m: f64,
}

/// What the strip's record reads off its crack beyond a [`CrackMeasure`] (the built-in strip
/// scene's result keeps every field it always had): the front's fit over the window with its
/// r² and point count, the cluster's and the band tip's advances, the breaks off the crack's
/// line, and every break with whether it joined the crack.
#[derive(Clone, Debug, Default)]
pub(crate) struct StripExtras {
    pub fit: Option<crate::crack::VelocityFit>,
    pub tip_t_s: Vec<f64>,
    pub tip_x_m: Vec<f64>,
    pub band_t_s: Vec<f64>,
    pub band_x_m: Vec<f64>,
    pub branch_broken: u32,
    /// (t, along, across, joined the crack) of every break.
    pub breaks: Vec<(f64, f64, f64, bool)>,
    /// The arrest window at the end: its base, or three times the longest gap between the
    /// front's advances when that is longer, s.
    pub arrest_window_s: f64,
}

impl SpecimenRun<'_> {
    /// The strip's extras of the first crack measurement (`None` before `prepare` or without one).
    pub(crate) fn strip_extras(&self) -> Option<StripExtras> {
        let c = self.cracks.first()?;
        let cl = &c.cluster;
        let (lo, hi) = c.window.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        Some(StripExtras {
            fit: crate::crack::fit_velocity(&cl.t_s, &cl.front_series_m, lo, hi),
            tip_t_s: cl.t_s.clone(),
            tip_x_m: cl.front_series_m.clone(),
            band_t_s: c.band.as_ref().map(|b| b.t_s.clone()).unwrap_or_default(),
            band_x_m: c.band.as_ref().map(|b| b.x_m.clone()).unwrap_or_default(),
            branch_broken: cl.off_line(0.5 * self.b.lattice.row_pitch_m),
            breaks: cl.breaks.iter().zip(&cl.in_crack).map(|(b, &m)| (b.t_s, b.along_m, b.across_m, m)).collect(),
            arrest_window_s: c.watch.window_s(),
        })
    }
}

impl Crack {
    /// Whether the arrest rule may stop this crack: it grew, or it may arrest at its pre-crack.
    fn may_arrest(&self) -> bool {
        self.cluster.members > 0 || self.arrest_before_growth
    }
}

impl Crack {
    /// What this crack measured, on the run's lattice `lat` of `thickness_m`.
    fn measure(&self, lat: &Lattice, thickness_m: f64) -> CrackMeasure {
        let (c, pitch) = (self, cell_pitch_m(lat));
        let fit = crate::crack::fit_velocity(&c.cluster.t_s, &c.cluster.front_series_m, f64::NEG_INFINITY, f64::INFINITY);
        let window = c.window.map(|w| WindowMeasure {
            band_velocity_m_s: c.band.as_ref().filter(|b| b.tip_x_m >= w.1).and_then(|b| crate::crack::fit_velocity(&b.t_s, &b.x_m, w.0, w.1)).map(|f| f.v_m_s),
            ..window_measure(&c.cluster, c.tip, w, lat)
        });
        let front = c.history.then(|| FrontHistory { t_s: c.cluster.t_s.clone(), along_m: c.cluster.front_series_m.clone() });
        CrackMeasure {
            path: crack_path(&c.cluster, c.tip, lat.spacing_m),
            front_past_tip_m: c.cluster.front_m - c.tip,
            advances: c.cluster.t_s.len() as u32,
            mean_velocity_m_s: fit.map(|f| f.v_m_s),
            window,
            across_extent_m: c.cluster.across_extent_m(),
            front,
            g_window_j_m2: c.release.as_ref().and_then(|r| r.window_g_j_m2(thickness_m)),
            g_running: c.release.as_ref().map(|r| r.running(crate::release::RUNNING_WINDOW_CELLS * pitch, thickness_m)),
            roughness: c.release.is_some().then(|| crate::roughness::roughness(c.cluster.crack_breaks().map(|b| (b.along_m, b.across_m)), c.tip, c.cluster.front_m, pitch)),
            far_field: c.far_field,
            first_break: c.first_break,
            static_tip: c.static_tip,
        }
    }
}

/// How the static pre-load's Newton iteration ended.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PreloadReport {
    /// Newton iterations taken.
    pub iterations: u32,
    /// Final residual relative to the largest bond force.
    pub residual: f64,
}

/// A crack's far field ([`super::model::MeasurementDef::far_field`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FarField {
    /// The largest Ψ of the uncut specimen at its static pre-load, J/m³.
    pub psi_far_j_m3: f64,
    /// The energy it stores per unit length of the crack's line, per unit of new crack surface
    /// (two surfaces), in the band: the lattice's own γf, J/m².
    pub gamma_f_j_m2: f64,
    /// The band along the crack, m.
    pub band_m: [f64; 2],
    /// Under a `delta_opening` load: the Γ its Δ is counted against, J/m², and the line's
    /// Griffith energy Γ_G over the band ([`crate::specimen::griffith`]), J/m².
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub delta_gamma_j_m2: Option<f64>,
    /// See `delta_gamma_j_m2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub griffith_j_m2: Option<f64>,
}

impl FarField {
    /// The static energy release a long steady crack receives per unit advance under fixed
    /// grips, G = 2γf (the stored energy per unit length per unit thickness), J/m².
    pub fn g_static_j_m2(&self) -> f64 {
        2.0 * self.gamma_f_j_m2
    }

    /// Δ = √(G/Γ) as held, under a `delta_opening` load.
    pub fn delta(&self) -> Option<f64> {
        self.delta_gamma_j_m2.map(|g| (self.g_static_j_m2() / g).sqrt())
    }
}

/// The factor of a load whose constant opening the run sets itself from the lattice's static
/// state (`critical_opening.energy_from = "lattice"`, `delta_opening`), none for others.
fn self_set_factor(l: &super::model::LoadDef) -> Option<f64> {
    match (&l.delta_opening, &l.critical_opening) {
        (Some(c), _) => Some(c.factor),
        (None, Some(c)) if c.energy_from == crate::scene::EnergyFrom::Lattice => Some(c.factor),
        _ => None,
    }
}

/// A `delta_opening`'s first opening tried, as a fraction of half the specimen's height.
pub const DELTA_FIRST_STRAIN: f64 = 1e-4;

/// The far field of the uncut state `s` (of `lat`) over the band `(lo, hi)` along `frame`.
fn far_field_of(s: &System, lat: &Lattice, frame: &CrackFrame, (lo, hi): (f64, f64), psi_far_j_m3: f64, thickness_m: f64) -> FarField {
    let gamma_f_j_m2 = crate::strip::band_gamma_j_m2(s, lat, |p| frame.coords(p).0, (lo, hi), thickness_m);
    FarField { psi_far_j_m3, gamma_f_j_m2, band_m: [lo, hi], delta_gamma_j_m2: None, griffith_j_m2: None }
}

/// A striker measurement in progress.
struct StrikerWatch {
    axis: AxisDef,
    particles: Vec<usize>,
    every: u64,
    mass_kg: Option<f64>,
    v0: f64,
    series: StrikerSeries,
}

/// The specimen as an [`Experiment`].
pub struct SpecimenRun<'b> {
    b: &'b Built,
    keep_final_state: bool,
    /// The lattice without its pre-cracks (`numerics.stability_lattice = "uncut"`).
    uncut: Option<Lattice>,
    /// Particles whose three dofs are all held or held at a constant: prescribed, at these
    /// displacements (ux, uy, φ).
    full: Vec<(usize, [f64; 3])>,
    partial: Vec<(usize, Dof)>,
    struck: Vec<usize>,
    /// Loads whose constant value the run sets itself (`critical_opening.energy_from =
    /// "lattice"`), by load index.
    load_values: Vec<Option<f64>>,
    /// The critical opening the run settled on, when it set one, m.
    opening_m: Option<f64>,
    /// Under a `delta_opening`: (Γ its Δ counts against, the line's Γ_G), J/m².
    delta_against: Option<(f64, f64)>,
    /// Keep the ledger against time (the run's energy picture).
    pub keep_history: bool,
    cracks: Vec<Crack>,
    probes: Vec<(usize, Arc<Mutex<ReactionSeries>>)>,
    strikers: Vec<StrikerWatch>,
    strains: Vec<BeamStrain>,
    dt_s: f64,
    arrest_s: f64,
    stopped_by: StopReason,
    /// How the run's own pre-load ended.
    preload_report: Option<PreloadReport>,
    /// The slowest relaxation time, when the arrest rule or the strip's record asked for it.
    relaxation_s: Option<f64>,
    /// Also measure the slowest relaxation time when the arrest rule does not need it (the
    /// strip's record reports it always).
    pub(crate) always_relaxation: bool,
    /// Under the certified arrest: how long every crack must be still before a check, s, and
    /// the time of the next check.
    certify_after_s: f64,
    next_certify_s: f64,
    /// Certificates tried, and the one that ended the run.
    certificates: u32,
    /// The last forecast found the static state itself too near a threshold: no check until
    /// a bond breaks.
    futile: bool,
    certificate: Option<crate::certify::Certificate>,
}

/// A failed arrest certificate is tried again after this fraction of the stillness window,
/// doubled after every failure (a check costs a few thousand steps of the 46-cell strip).
pub const CERTIFY_RECHECK: f64 = 1.0;
/// The certified arrest's stillness window, in transits of the lattice's height at c2: by
/// then reflections from the grips have crossed the crack line.
pub const CERTIFY_STILL_TRANSITS: f64 = 1.0;
/// And at least this many e-folds of an underdamped mode's amplitude, which mass-proportional
/// damping decays as e^(−r·t/2): the forecast's backward Euler step of a relaxation time
/// represents the slow overdamped creep faithfully but damps oscillations away numerically, so
/// it may start only once they have decayed physically (e^(−10) in amplitude, e^(−20) in
/// energy). On the paper's strip (r = 3e5 1/s) that is 67 µs, inside the transit (74 µs); at
/// 3e4 1/s it is 0.67 ms, longer than the relaxation window itself, which then ends the run.
/// Regression (issue 41): with one transit only, 15 arrested runs of `honeycomb-conventions`
/// at 3e4 1/s (physical α, whose fast rotations are underdamped) ended before a wall their
/// ringing still broke under the relaxation rule.
pub const CERTIFY_AMPLITUDE_EFOLDS: f64 = 10.0;

/// How long every crack must stand still before the certified arrest is first checked, s.
pub fn certify_after_s(height_m: f64, c2_m_s: f64, damping_rate_per_s: f64) -> f64 {
    (CERTIFY_STILL_TRANSITS * height_m / c2_m_s).max(2.0 * CERTIFY_AMPLITUDE_EFOLDS / damping_rate_per_s)
}

/// Run a built specimen with the step's tasks on `pool`, Δt_crit remembered in `memo`.
pub fn run_specimen(b: &Built, keep_final_state: bool, pool: &dyn Pool, memo: &dyn StabilityMemo) -> Result<SpecimenResult, CoreError> {
    run_specimen_with(b, keep_final_state, None, pool, memo)
}

/// [`run_specimen`] handing frames to `sink` at the times it asks for (the same bits).
pub fn run_specimen_with(b: &Built, keep_final_state: bool, sink: Option<&mut dyn crate::history::FrameSink>, pool: &dyn Pool, memo: &dyn StabilityMemo) -> Result<SpecimenResult, CoreError> {
    pipeline::run_memo(SpecimenRun::new(b, keep_final_state)?, sink, pool, memo)
}

/// [`run_specimen_with`] for the run's pictures: the final state and the ledger against time
/// (the energy plot) kept too.
pub fn run_specimen_pictured(b: &Built, sink: Option<&mut dyn crate::history::FrameSink>, pool: &dyn Pool, memo: &dyn StabilityMemo) -> Result<SpecimenResult, CoreError> {
    let mut exp = SpecimenRun::new(b, true)?;
    exp.keep_history = true;
    pipeline::run_memo(exp, sink, pool, memo)
}

/// The window measurement of a crack whose front started at `tip` (the strip's fit, status
/// line and branch counts).
fn window_measure(c: &CrackCluster, tip: f64, (lo, hi): (f64, f64), lat: &Lattice) -> WindowMeasure {
    let crossed = c.front_m >= hi;
    let pitch = crate::measure::cell_pitch_m(lat);
    let gap = crate::measure::BRANCH_GAP_ROWS * lat.row_pitch_m;
    WindowMeasure {
        from_m: lo,
        to_m: hi,
        crossed,
        velocity_m_s: if crossed { crate::crack::fit_velocity(&c.t_s, &c.front_series_m, lo, hi).map(|f| f.v_m_s) } else { None },
        branches: if crossed { c.paths_at(hi, 0.5 * pitch, gap) } else { 0 },
        max_branches: c.max_paths(tip, pitch, 0.5 * pitch, gap),
        band_velocity_m_s: None,
    }
}

impl<'b> SpecimenRun<'b> {
    /// The run of `b`.
    pub fn new(b: &'b Built, keep_final_state: bool) -> Result<Self, CoreError> {
        let d = &b.def;
        let nodes = |r: &str| b.region(r).map(|r| r.nodes.iter().map(|&p| p as usize).collect::<Vec<_>>()).unwrap_or_default();
        // What fixes each dof at a constant: a support (0) or a constant load (its value).
        let mut fixed: Vec<[Option<f64>; 3]> = vec![[None; 3]; b.lattice.particles()];
        for s in &d.supports {
            for p in nodes(&s.region) {
                s.dofs.iter().for_each(|dof| fixed[p][dof.index()] = Some(0.0));
            }
        }
        for (l, f) in d.loads.iter().zip(&b.load_fns) {
            if let TimeFn::Constant(u) = f {
                nodes(&l.region).into_iter().for_each(|p| fixed[p][l.dof.index()] = Some(*u));
            }
        }
        let full: Vec<(usize, [f64; 3])> = fixed.iter().enumerate().filter_map(|(p, f)| Some((p, [f[0]?, f[1]?, f[2]?]))).collect();
        let is_full = |p: usize| fixed[p].iter().all(Option::is_some);
        let partial = d.supports.iter().flat_map(|s| nodes(&s.region).into_iter().filter(|&p| !is_full(p)).flat_map(|p| s.dofs.iter().map(move |&dof| (p, dof)))).collect();
        let struck = d.strikers.iter().flat_map(|s| nodes(&s.region)).collect();
        // The uncut specimen: the stability estimate's lattice when asked, the far field's.
        let far = d.measurements.iter().any(|m| m.has_far_field());
        let uncut = if d.numerics.stability_lattice == StabilityLattice::Uncut || far {
            let mut g = b.grid.clone();
            g.walls.iter_mut().for_each(|w| w.cut = false);
            Some(Lattice::from_grid_with(&g, d.lattice.segments(), d.material.thickness_m, b.material.rho_kg_m3, d.numerics.mass_rule, b.alpha, d.lattice.element_spec())?)
        } else {
            None
        };
        let load_values = vec![None; d.loads.len()];
        Ok(SpecimenRun { b, keep_final_state, uncut, full, partial, struck, load_values, opening_m: None, delta_against: None, keep_history: false, cracks: Vec::new(), probes: Vec::new(), strikers: Vec::new(), strains: Vec::new(), dt_s: 0.0, arrest_s: f64::INFINITY, stopped_by: StopReason::Time, preload_report: None, relaxation_s: None, always_relaxation: false, certify_after_s: f64::INFINITY, next_certify_s: 0.0, certificates: 0, futile: false, certificate: None })
    }

    /// Fully held particles and strikers: prescribed; a striker's contact particles' mass is
    /// its own.
    fn hold(&self, s: &mut System) {
        for &(p, _) in &self.full {
            s.prescribe(p);
        }
        crate::striker::hold_contact(s, &self.struck);
    }

    /// The fully held particles at their displacements.
    fn place_held(&self, s: &mut System) {
        for &(p, [ux, uy, phi]) in &self.full {
            s.ux[p] = ux;
            s.uy[p] = uy;
            s.phi[p] = phi;
        }
        s.sync_half_angles();
    }

    /// A particle the run prescribes whole.
    fn fully_held(&self, p: usize) -> bool {
        self.full.binary_search_by_key(&p, |&(q, _)| q).is_ok()
    }

    /// The Ψ0 the specimen's `[fracture]` gives before any pre-load: its value, its calibration
    /// strip's or its static load's (NaN for `"preload"`, which is read off the run's own
    /// pre-load), J/m³.
    pub fn fracture_psi0(&self) -> Result<f64, CoreError> {
        self.psi0()
    }

    fn psi0(&self) -> Result<f64, CoreError> {
        let b = self.b;
        let d = &b.def;
        match d.fracture.psi0_from() {
            Psi0From::Value => Ok(d.fracture.psi0_j_m3.unwrap_or(f64::NAN)),
            // Set once the pre-load is solved.
            Psi0From::Preload => Ok(f64::NAN),
            Psi0From::StaticLoad => self.static_load_psi0(),
            Psi0From::Strip => {
                let g = &b.grid;
                let width_over_l = g.walls.first().map(|w| w.width_m / g.spacing_m).unwrap_or(d.lattice.width_over_l());
                let n = &d.numerics;
                let mut strip = crate::strip::calibration_strip_of(g.kind, g.spacing_m, width_over_l, d.lattice.segments(), b.material, d.material.thickness_m, n.mass_rule, b.alpha, b.time_step, n.damping_rate_per_s, n.ledger_bound)?;
                // The strip of the specimen's own walls: its element, and the square and
                // triangular grids' beams at the file's width.
                strip.element = d.lattice.element_spec();
                if matches!(g.kind, crate::LatticeKind::Square | crate::LatticeKind::Triangular) {
                    strip.grid = strip.grid.with_wall_width_over_l(d.lattice.wall_width_over_l);
                }
                crate::strip::calibrate_psi0(&strip)
            }
        }
    }

    /// Ψ0 of `psi0_from = "static-load"`: the largest Ψ near its point of the static state
    /// under its dead load, the supports and its extra holds held (the hammer's calibration).
    fn static_load_psi0(&self) -> Result<f64, CoreError> {
        let (b, d) = (self.b, &self.b.def);
        let Some(l) = &d.fracture.static_load else { return Ok(f64::NAN) };
        let lat = &b.lattice;
        let mut st = System::new(lat, &b.material, d.material.thickness_m);
        let loaded = self.region_particles(&l.region);
        let mut f_ext = vec![0.0; 3 * st.particles()];
        for &p in &loaded {
            f_ext[3 * p + l.dof.index()] = l.force_n / loaded.len() as f64;
        }
        let held: Vec<usize> = d.supports.iter().chain(&l.hold).flat_map(|h| self.region_particles(&h.region).into_iter().flat_map(move |p| h.dofs.iter().map(move |dof| 3 * p + dof.index()))).collect();
        crate::statics::solve_static_held(&mut st, &f_ext, &held, crate::hammer::HAMMER_STATIC_TOL, crate::hammer::HAMMER_STATIC_ITERATIONS)?;
        let (e, g) = (b.material.e_pa, b.material.g_pa());
        let near = |k: usize| {
            let (x, y) = lat.bond_midpoint(st.bid[k] as usize);
            (x - l.near_m[0]).hypot(y - l.near_m[1]) <= l.within_m
        };
        let psi = |k: usize| {
            let (i, j) = st.ends(k);
            crate::bond::bond_psi(e, st.psi_shear_modulus(k, e, g), lat.bh[st.bid[k] as usize], &crate::bond::bond_strains(&st.frame(k), &st.dof(i), &st.dof(j)))
        };
        Ok(st.intact().filter(|&k| near(k)).map(psi).fold(0.0, f64::max))
    }

    /// The static equilibrium at the loads' u(0), every held and moved dof fixed.
    fn preload(&self, s: &mut System) -> Result<PreloadReport, CoreError> {
        let d = &self.b.def;
        let mut held: Vec<usize> = self.partial.iter().map(|&(p, dof)| 3 * p + dof.index()).collect();
        for (k, (l, f)) in d.loads.iter().zip(&self.b.load_fns).enumerate() {
            let u0 = self.load_values[k].unwrap_or_else(|| f.value(0.0));
            for p in self.region_particles(&l.region).into_iter().filter(|&p| !self.fully_held(p)) {
                match l.dof {
                    Dof::Ux => s.ux[p] = u0,
                    Dof::Uy => s.uy[p] = u0,
                    Dof::Phi => s.phi[p] = u0,
                }
                held.push(3 * p + l.dof.index());
            }
        }
        let is_held: std::collections::HashSet<usize> = held.iter().copied().collect();
        match d.numerics.preload_start {
            super::model::PreloadStart::Affine => self.affine_start(s, &held, &is_held),
            super::model::PreloadStart::Stretch => self.stretch_start(s, &held, &is_held),
        }
        s.sync_half_angles();
        let report = crate::statics::solve_static_held(s, &[], &held, crate::strip::STATIC_TOL, crate::strip::STATIC_MAX_ITERATIONS)?;
        s.sync_half_angles();
        Ok(PreloadReport { iterations: report.iterations, residual: report.residual })
    }

    /// `preload_start = "affine"`: every free dof on the affine field of the prescribed values
    /// of its kind.
    fn affine_start(&self, s: &mut System, held: &[usize], is_held: &std::collections::HashSet<usize>) {
        let lat = &self.b.lattice;
        for c in 0..3 {
            let points: Vec<(f64, f64, f64)> = held.iter().filter(|&&d| d % 3 == c).map(|&d| d / 3).chain(self.full.iter().map(|&(p, _)| p)).map(|p| (lat.x[p], lat.y[p], [s.ux[p], s.uy[p], s.phi[p]][c])).collect();
            let Some(u) = super::guess::affine_fit(&points) else { continue };
            let free: Vec<usize> = (0..s.particles()).filter(|&p| !s.is_prescribed(p) && !is_held.contains(&(3 * p + c))).collect();
            for p in free {
                let v = u(lat.x[p], lat.y[p]);
                match c {
                    0 => s.ux[p] = v,
                    1 => s.uy[p] = v,
                    _ => s.phi[p] = v,
                }
            }
        }
    }

    /// `preload_start = "stretch"`: ux = φ = 0 and uy = u_top·(y − y_row)/h on every free dof,
    /// the operations of the built-in strip's start (`crate::strip`'s `load`) in its order.
    fn stretch_start(&self, s: &mut System, held: &[usize], is_held: &std::collections::HashSet<usize>) {
        let lat = &self.b.lattice;
        let prescribed_uy = held.iter().filter(|&&d| d % 3 == 1).map(|&d| s.uy[d / 3]).chain(self.full.iter().map(|&(p, _)| s.uy[p]));
        let u_top = prescribed_uy.fold(0.0, f64::max);
        let h = 0.5 * lat.height_m;
        let free_particles: Vec<usize> = (0..s.particles()).filter(|&p| !s.is_prescribed(p)).collect();
        for p in free_particles {
            let free = |c: usize| !is_held.contains(&(3 * p + c));
            if free(0) {
                s.ux[p] = 0.0;
            }
            if free(1) {
                s.uy[p] = u_top * (lat.y[p] - lat.crack_y_m) / h;
            }
            if free(2) {
                s.phi[p] = 0.0;
            }
        }
    }

    /// A crack measurement's frame (across turned by its `across_sign`), the cells and cut
    /// walls' midpoints its cluster starts from, its front's start along it and its ligament
    /// (from there to the farthest particle along the crack); `None` when it has no start.
    #[allow(clippy::type_complexity)]
    fn crack_geometry(&self, m: &super::model::MeasurementDef) -> Option<(CrackFrame, Vec<u32>, Vec<(f64, f64)>, f64, f64)> {
        let (d, lat, g) = (&self.b.def, &self.b.lattice, &self.b.grid);
        let sign = m.across_sign.unwrap_or(1.0);
        let (frame, cells, mids, front0) = if let Some(c) = self.b.precracks.iter().find(|c| Some(&c.name) == m.precrack.as_ref()) {
            let wall_cells = g.wall_cells();
            let cells: Vec<u32> = c.walls.iter().flat_map(|&w| wall_cells[w as usize]).collect();
            let mids: Vec<(f64, f64)> = c.walls.iter().map(|&w| {
                let w = g.walls[w as usize];
                (0.5 * (g.x[w.i as usize] + g.x[w.j as usize]), 0.5 * (g.y[w.i as usize] + g.y[w.j as usize]))
            }).collect();
            let front0 = if m.front_from == Some(FrontFrom::Tip) { c.tip_along_m } else { c.front0_m };
            (c.frame, cells, mids, front0)
        } else {
            let (Some(f), Some(dir)) = (crack_start(d, m), m.direction) else { return None };
            let n = dir[0].hypot(dir[1]);
            let along = (dir[0] / n, dir[1] / n);
            let frame = CrackFrame { origin_m: (f[0], f[1]), along, across: (-along.1, along.0) };
            let reach = start_reach(d, m, g.spacing_m);
            let cells: Vec<u32> = (0..g.cells()).filter(|&c| g.cell(c).iter().any(|&p| (g.x[p as usize] - f[0]).hypot(g.y[p as usize] - f[1]) <= reach)).map(|c| c as u32).collect();
            (frame, cells, Vec::new(), 0.0)
        };
        let frame = CrackFrame { across: (sign * frame.across.0, sign * frame.across.1), ..frame };
        let far = (0..lat.particles()).map(|p| frame.coords((lat.x[p], lat.y[p])).0).fold(f64::NEG_INFINITY, f64::max);
        Some((frame, cells, mids, front0, far - front0))
    }

    /// Every crack measurement of the file, set up: its frame, the cells its cluster starts
    /// from, its window and stop line along its ligament, and what it also follows (the break
    /// log's ledger samples, the far field, the band tip).
    /// `far`: the uncut state at the pre-load, when the opening's calibration already solved it.
    fn crack_measures(&self, arrest_s: f64, far: Option<(System, f64)>) -> Result<Vec<Crack>, CoreError> {
        let (d, lat) = (&self.b.def, &self.b.lattice);
        let mut out = Vec::new();
        let far_state = match far {
            Some(f) => Some(f),
            None if d.measurements.iter().any(|m| m.has_far_field()) => Some(self.far_state()?),
            None => None,
        };
        for m in d.measurements.iter().filter(|m| m.kind == MeasureKind::Crack) {
            let watch = ArrestWatch::new(arrest_s, ARREST_PACE_FACTOR);
            let Some((frame, cells, mids, front0, lig)) = self.crack_geometry(m) else { continue };
            let join = m.join_distance_m.map_or(Join::Cells, Join::Distance);
            let cluster = frame.cluster(join, self.b.lattice.cells, &cells, &mids, front0);
            let window = m.window.map(|[lo, hi]| (front0 + lo * lig, front0 + hi * lig));
            let stop_at_m = d.stop.crack_reaches.as_ref().filter(|r| r.crack == m.name).and_then(|r| r.ligament_fraction).map(|f| front0 + f * lig);
            let release = d.numerics.log_breaks.then(|| crate::release::ReleaseSampler::new(front0, crate::release::SAMPLE_CELLS * cell_pitch_m(lat), window));
            let far_field = match (m.far_band_m(front0, lig), &far_state) {
                (Some(band), Some((fs, psi_far))) => Some(FarField {
                    delta_gamma_j_m2: self.delta_against.map(|g| g.0),
                    griffith_j_m2: self.delta_against.map(|g| g.1),
                    ..far_field_of(fs, self.uncut.as_ref().expect("built with the far state"), &frame, band, *psi_far, d.material.thickness_m)
                }),
                _ => None,
            };
            let band = m.band_rows.map(|rows| {
                let mut t = crate::crack::TipTracker::new(0.0, rows * lat.row_pitch_m, front0);
                t.max_jump_m = rows * lat.row_pitch_m;
                t
            });
            out.push(Crack { name: m.name.clone(), frame, tip: front0, cluster, watch, window, stop_at_m, history: m.front_history, release, far_field, band, arrest_before_growth: m.arrest_before_growth, first_break: None, static_tip: None });
        }
        Ok(out)
    }

    /// Every measurement's result, in file order.
    fn measured(&self) -> Vec<Measured> {
        let (lat, thickness_m) = (&self.b.lattice, self.b.def.material.thickness_m);
        let mut measurements: Vec<Measured> = Vec::new();
        let mut cracks = self.cracks.iter();
        let mut probes = self.probes.iter();
        let mut strains = self.strains.iter();
        let mut strikers = self.strikers.iter();
        for m in &self.b.def.measurements {
            match m.kind {
                MeasureKind::Crack => {
                    let Some(c) = cracks.next() else { continue };
                    let crack = c.measure(lat, thickness_m);
                    measurements.push(Measured::Crack { name: c.name.clone(), crack });
                }
                MeasureKind::BeamStrain => {
                    let Some(strain) = strains.next() else { continue };
                    measurements.push(Measured::BeamStrain { name: m.name.clone(), strain: strain.clone() });
                }
                MeasureKind::Striker => {
                    let Some(w) = strikers.next() else { continue };
                    let mut series = w.series.clone();
                    series.momentum_change_n_s = w.mass_kg.map(|m| m * (series.final_velocity_m_s - w.v0));
                    measurements.push(Measured::Striker { name: m.name.clone(), series });
                }
                MeasureKind::Reaction => {
                    let Some((_, s)) = probes.next() else { continue };
                    let series = s.lock().map(|s| s.clone()).unwrap_or_default();
                    measurements.push(Measured::Reaction { name: m.name.clone(), series });
                }
            }
        }
        measurements
    }

    /// Set the opening of every `energy_from = "lattice"` load to `v_m` (times its factor),
    /// where the run holds it: the pre-load's value and the fully held particles'.
    fn set_opening(&mut self, v_m: f64) {
        let d = &self.b.def;
        for (k, l) in d.loads.iter().enumerate() {
            let Some(factor) = self_set_factor(l) else { continue };
            let u = factor * v_m;
            self.load_values[k] = Some(u);
            let nodes: std::collections::HashSet<usize> = self.region_particles(&l.region).into_iter().collect();
            for (p, vals) in self.full.iter_mut() {
                if nodes.contains(p) {
                    vals[l.dof.index()] = u;
                }
            }
        }
        self.opening_m = Some(v_m);
    }

    /// `critical_opening.energy_from = "lattice"`: the opening at which the uncut specimen's far
    /// field (the `far_field` band of the crack measurement of that pre-crack) holds the bulk
    /// formula's γf at the bulk opening, v²E/(h(1 − ν²)) — the strip's rule, the same steps: from
    /// the bulk opening, v ← v·√(target/held) until within [`crate::strip::LATTICE_ENERGY_TOL`].
    fn calibrate_opening(&mut self) -> Result<Option<(System, f64)>, CoreError> {
        let d = &self.b.def;
        // One rule sets every such load: the build refuses a delta_opening beside a
        // critical_opening.energy_from = "lattice" (`checks::check_delta_loads`).
        let Some((k, load)) = d.loads.iter().enumerate().find(|(_, l)| self_set_factor(l).is_some()) else { return Ok(None) };
        let (key, precrack) = match (&load.delta_opening, &load.critical_opening) {
            (Some(c), _) => (format!("loads[{k}].delta_opening"), c.precrack.clone()),
            (None, Some(c)) => (format!("loads[{k}].critical_opening.energy_from"), c.precrack.clone()),
            (None, None) => unreachable!("a load the run sets has one of the two"),
        };
        let m = d.measurements.iter().find(|m| m.kind == MeasureKind::Crack && m.precrack.as_deref() == Some(precrack.as_str()) && m.has_far_field()).ok_or_else(|| CoreError::bad(&key, format!("needs a crack measurement of pre-crack {precrack:?} with a far_field band")))?;
        let (frame, _, _, front0, lig) = self.crack_geometry(m).ok_or_else(|| CoreError::bad(&key, "its crack measurement has no start"))?;
        let band = m.far_band_m(front0, lig).expect("found with one");
        let b = self.b;
        let (lat, mat) = (&b.lattice, &b.material);
        let pc = b.precracks.iter().find(|p| p.name == precrack).ok_or_else(|| CoreError::bad(&key, "no such pre-crack"))?;
        let (v_bulk, target) = match &load.delta_opening {
            Some(c) => {
                let (gamma, griffith) = self.delta_gamma(&key, c, &frame, band)?;
                self.delta_against = Some((gamma, griffith));
                // The first opening tried: DELTA_FIRST_STRAIN of half the height; the stored
                // energy is quadratic in it, so the rule's first correction lands within its
                // tolerance.
                (DELTA_FIRST_STRAIN * 0.5 * lat.height_m, 0.5 * c.delta * c.delta * gamma)
            }
            None => {
                let v_bulk = crate::strip::nilsson_opening_m(lat.height_m, pc.length_m, mat);
                (v_bulk, crate::strip::bulk_gamma_f_of(v_bulk, lat.height_m, mat))
            }
        };
        // The uncut state at the opening tried last: the one the run settles on, kept for the
        // far-field measurement rather than solved again.
        let mut last: Option<(System, f64)> = None;
        let mut held_at = |v: f64| -> Result<f64, CoreError> {
            self.set_opening(v);
            let (fs, psi_far) = self.far_state()?;
            let held = far_field_of(&fs, self.uncut.as_ref().expect("built for the far field"), &frame, band, psi_far, b.def.material.thickness_m).gamma_f_j_m2;
            last = Some((fs, psi_far));
            Ok(held)
        };
        let held_bulk = held_at(v_bulk)?;
        crate::strip::lattice_opening(v_bulk, held_bulk, target, &key, held_at)?;
        Ok(last)
    }

    /// A `delta_opening`'s Γ and the line's Griffith energy Γ_G over `band` (the Γ unless the
    /// file gives `gamma_j_m2`), J/m². The threshold is a material constant: the build refuses
    /// a Ψ0 read off the pre-load (`checks::check_delta_loads`).
    fn delta_gamma(&self, key: &str, c: &super::model::DeltaOpeningDef, frame: &CrackFrame, band: (f64, f64)) -> Result<(f64, f64), CoreError> {
        let d = &self.b.def;
        let threshold = match (d.fracture.break_rule, d.fracture.strength_pa) {
            (BreakRule::Stress, Some(sf)) => crate::toughness::Threshold::Strength(sf),
            _ => crate::toughness::Threshold::Psi0(self.psi0()?),
        };
        let uncut = self.uncut.as_ref().expect("built for the far field");
        let line = super::griffith::line_energy(uncut, frame, band, d.lattice.segments(), d.material.thickness_m, threshold, self.b.material.e_pa);
        if !line.gamma_j_m2.is_finite() {
            return Err(CoreError::bad(key, format!("the pre-crack's line crosses {} walls in the far_field band: Γ_G cannot be measured (widen the band)", line.walls)));
        }
        Ok((c.gamma_j_m2.unwrap_or(line.gamma_j_m2), line.gamma_j_m2))
    }

    /// Under a `delta_opening`: the pre-loaded state's most loaded breakable wall, its load
    /// over its threshold as an amplitude, and the Δ at which it would break, for every crack.
    fn mark_static_tip(&mut self, s: &System) {
        let (stress, in_tension) = (self.b.def.fracture.break_rule == BreakRule::Stress, self.b.def.fracture.break_rule == BreakRule::EnergyInTension);
        let ratio = |k: usize| -> f64 {
            let (i, j) = s.ends(k);
            let st = crate::bond::bond_strains(&s.frame(k), &s.dof(i), &s.dof(j));
            if stress {
                s.fibre_stress_pa(k) * s.barea[k] / s.bsig_crit[k]
            } else if in_tension && st.eps <= 0.0 {
                0.0
            } else {
                (crate::bond::bond_energy(&s.frame(k), &s.section(k), &s.dof(i), &s.dof(j)) / s.bphi_crit[k]).sqrt()
            }
        };
        let Some((k, r)) = s.intact().filter(|&k| s.bphi_crit[k].is_finite()).map(|k| (k, ratio(k))).max_by(|a, b| a.1.total_cmp(&b.1)) else { return };
        let delta = self.b.def.loads.iter().find_map(|l| l.delta_opening.as_ref()).map_or(f64::NAN, |c| c.delta);
        let mid = self.b.lattice.bond_midpoint(s.bid[k] as usize);
        for c in &mut self.cracks {
            let (along, across_m) = c.frame.coords(mid);
            c.static_tip = Some(StaticTip { ratio: r, delta_initiation: delta / r, along_m: along - c.tip, across_m });
        }
    }

    /// The Ψ0 at which the most strained beam of the specimen's static pre-load is critical,
    /// (1 − [`crate::strip::PSI0_MARGIN`]) × its largest Ψ, J/m³: the strip's calibration, which
    /// `psi0_from = "strip"` runs on a regular strip of a specimen's lattice.
    pub(crate) fn preload_psi0(&self) -> Result<f64, CoreError> {
        Ok((1.0 - crate::strip::PSI0_MARGIN) * self.static_state(&self.b.lattice)?.1)
    }

    /// The uncut specimen at its static pre-load, with Ψ_far: its largest Ψ.
    fn far_state(&self) -> Result<(System, f64), CoreError> {
        self.static_state(self.uncut.as_ref().expect("built when a far field is measured"))
    }

    /// A system of `lat` (the specimen's lattice, or its uncut twin: the same particles) at the
    /// static pre-load, and its largest Ψ, J/m³.
    fn static_state(&self, lat: &Lattice) -> Result<(System, f64), CoreError> {
        let mut s = System::new(lat, &self.b.material, self.b.def.material.thickness_m);
        s.scale_stiffness(&self.b.stiffness_scales(&s));
        self.hold(&mut s);
        self.place_held(&mut s);
        self.preload(&mut s)?;
        let psi_max = crate::strip::max_psi(&s, lat, self.b.material.e_pa, self.b.material.g_pa());
        Ok((s, psi_max))
    }

    /// The axial strain of the beams of region `name` along `dir` in the state `s`.
    fn beam_strain(&self, s: &System, name: &str, dir: [f64; 2]) -> BeamStrain {
        let mut inside = vec![false; s.particles()];
        for p in self.region_particles(name) {
            inside[p] = true;
        }
        let n = dir[0].hypot(dir[1]);
        let cone = BEAM_STRAIN_CONE_DEG.to_radians().cos();
        let lat = &self.b.lattice;
        let mut out = BeamStrain { beams: 0, max: f64::NEG_INFINITY, max_at_m: [f64::NAN; 2], mean: 0.0 };
        for k in s.intact() {
            let (i, j) = s.ends(k);
            let f = s.frame(k);
            if !(inside[i] || inside[j]) || (f.cos_b * dir[0] + f.sin_b * dir[1]).abs() < cone * n {
                continue;
            }
            let eps = crate::bond::bond_strains(&f, &s.dof(i), &s.dof(j)).eps;
            out.beams += 1;
            out.mean += eps;
            if eps > out.max {
                out.max = eps;
                let (x, y) = lat.bond_midpoint(s.bid[k] as usize);
                out.max_at_m = [x, y];
            }
        }
        out.mean /= out.beams.max(1) as f64;
        out
    }

    fn region_particles(&self, name: &str) -> Vec<usize> {
        self.b.region(name).map(|r| r.nodes.iter().map(|&p| p as usize).collect()).unwrap_or_default()
    }
}

impl SpecimenRun<'_> {
    /// Whether the certified arrest rule may end the run now: every crack has stood still for
    /// the certification time and the forecast proves no intact bond can still break. A failed
    /// check doubles the wait before the next, so a run that is still moving pays for few checks.
    fn certified_at_rest(&mut self, info: &StepInfo<'_>) -> bool {
        let still = !self.cracks.is_empty()
            && self.cracks.iter().all(|c| c.may_arrest() && c.watch.still_for(info.t_s, self.certify_after_s));
        if !info.broken.is_empty() {
            self.futile = false;
        }
        if !still || self.futile || info.t_s < self.next_certify_s {
            return false;
        }
        let held: Vec<usize> = self.partial.iter().map(|&(p, dof)| 3 * p + dof.index()).collect();
        let relaxation_s = self.relaxation_s.unwrap_or(f64::INFINITY);
        let cert = crate::certify::forecast(info.system, &held, self.b.def.numerics.damping_rate_per_s, relaxation_s);
        self.certificates += 1;
        self.next_certify_s = info.t_s + CERTIFY_RECHECK * self.certify_after_s * f64::from(1u32 << self.certificates.min(16));
        self.futile = cert.futile();
        let certified = cert.certified;
        if certified {
            self.certificate = Some(cert);
        }
        certified
    }
}

impl Experiment for SpecimenRun<'_> {
    type Output = SpecimenResult;

    fn lattice(&self) -> &Lattice {
        &self.b.lattice
    }

    fn setup(&self) -> Setup {
        let d = &self.b.def;
        Setup {
            material: self.b.material,
            thickness_m: d.material.thickness_m,
            time_step: self.b.time_step,
            damping_rate_per_s: d.numerics.damping_rate_per_s,
            ledger_bound: d.numerics.ledger_bound,
            keep_final_state: self.keep_final_state,
            keep_history: self.keep_history,
            log_breaks: self.b.def.numerics.log_breaks,
        }
    }

    fn stability_lattice(&self) -> &Lattice {
        match (&self.uncut, self.b.def.numerics.stability_lattice) {
            (Some(u), StabilityLattice::Uncut) => u,
            _ => &self.b.lattice,
        }
    }

    fn hold_for_stability(&self, s: &mut System) {
        s.scale_stiffness(&self.b.stiffness_scales(s));
        self.hold(s);
    }

    fn prepare(&mut self, s: &mut System, dt_s: f64) -> Result<f64, CoreError> {
        self.dt_s = dt_s;
        // `[[materials]]` before anything reads the beams' stiffness (the pre-load, the ledger).
        s.scale_stiffness(&self.b.stiffness_scales(s));
        let far = self.calibrate_opening()?;
        let strength = self.b.def.fracture.strength_pa.filter(|_| self.b.def.fracture.break_rule == BreakRule::Stress);
        // Under the stress rule the run reports the Ψ of a wall in pure tension at σ_f,
        // σ_f²/(2E), as its Ψ0 (pictures colour by it); no calibration runs.
        let mut psi0 = match strength {
            Some(sf) => sf * sf / (2.0 * self.b.material.e_pa),
            None => self.psi0()?,
        };
        self.hold(s);
        self.place_held(s);
        let d = &self.b.def;
        for v in &d.initial_velocity {
            for p in self.region_particles(&v.region) {
                if !s.is_prescribed(p) {
                    s.vx[p] = v.v_m_per_s[0];
                    s.vy[p] = v.v_m_per_s[1];
                }
            }
        }
        if d.numerics.preload {
            self.preload_report = Some(self.preload(s)?);
        }
        let lat = &self.b.lattice;
        if strength.is_none() && d.fracture.psi0_from() == Psi0From::Preload {
            psi0 = (1.0 - crate::strip::PSI0_MARGIN) * crate::strip::max_psi(s, lat, self.b.material.e_pa, self.b.material.g_pa());
        }
        self.strains = d
            .measurements
            .iter()
            .filter(|m| m.kind == MeasureKind::BeamStrain)
            .map(|m| self.beam_strain(s, m.region.as_deref().unwrap_or_default(), m.direction.unwrap_or([0.0, 1.0])))
            .collect();
        s.break_rule = d.fracture.break_rule;
        s.break_instant = d.numerics.break_instant;
        for k in 0..s.slots() {
            let factor = self.b.psi0_factor[s.bid[k] as usize];
            match strength {
                // A strength field scales σ_f itself.
                Some(sf) => s.set_strength(k, sf * factor),
                None => s.bphi_crit[k] = psi0 * factor * s.barea[k] * s.bl[k],
            }
        }
        let mut unbreakable = vec![false; s.particles()];
        for r in &d.fracture.unbreakable {
            for p in self.region_particles(r) {
                unbreakable[p] = true;
            }
        }
        for k in 0..s.slots() {
            let (i, j) = s.ends(k);
            if unbreakable[i] || unbreakable[j] {
                s.bphi_crit[k] = f64::INFINITY;
            }
        }
        for z in &d.fracture.load_zones {
            let anchors = self.region_particles(&z.region);
            for k in 0..s.slots() {
                let (xm, ym) = lat.bond_midpoint(s.bid[k] as usize);
                if anchors.iter().any(|&p| (lat.x[p] - xm).hypot(lat.y[p] - ym) < z.radius_m) {
                    s.bphi_crit[k] = f64::INFINITY;
                }
            }
        }
        let relaxed = d.stop.arrested_after_s.is_none() && matches!(d.stop.arrested_after, Some(ArrestRule::Relaxation | ArrestRule::Certified));
        if d.stop.arrested_after == Some(ArrestRule::Certified) {
            self.certify_after_s = certify_after_s(lat.height_m, self.b.material.c2_m_s(), d.numerics.damping_rate_per_s);
        }
        if relaxed || self.always_relaxation {
            self.relaxation_s = Some(relaxation_time_s(lowest_ritz_omega_sq(s, &crate::strip::strip_trials(lat)), d.numerics.damping_rate_per_s));
        }
        let arrest_s = match (d.stop.arrested_after_s, self.relaxation_s) {
            (Some(a), _) => a,
            (None, Some(relax)) if relaxed => relaxed_arrest_window_s(lat.height_m, self.b.material.c2_m_s(), relax),
            _ => f64::INFINITY,
        };
        self.arrest_s = arrest_s;
        self.cracks = self.crack_measures(arrest_s, far)?;
        if self.delta_against.is_some() {
            self.mark_static_tip(s);
        }
        let steps = (d.stop.time_s / dt_s).ceil() as u64;
        for m in d.measurements.iter().filter(|m| m.kind == MeasureKind::Striker) {
            let Some(st) = m.striker.and_then(|k| d.strikers.get(k)) else { continue };
            let every = m.every_steps.unwrap_or((steps / PROBE_SAMPLES).max(1));
            let series = StrikerSeries { final_velocity_m_s: st.speed_m_per_s, ..StrikerSeries::default() };
            self.strikers.push(StrikerWatch { axis: st.axis, particles: self.region_particles(&st.region), every, mass_kg: st.mass_kg, v0: st.speed_m_per_s, series });
        }
        Ok(psi0)
    }

    fn max_time_s(&self) -> f64 {
        self.b.def.stop.time_s
    }

    fn effects(&mut self) -> Vec<Box<dyn Effect>> {
        let d = &self.b.def;
        let mut out: Vec<Box<dyn Effect>> = Vec::new();
        let steps = (d.stop.time_s / self.dt_s).ceil() as u64;
        for (k, m) in d.measurements.iter().enumerate().filter(|(_, m)| m.kind == MeasureKind::Reaction) {
            let (probe, series) = Probe::new(self.region_particles(m.region.as_deref().unwrap_or_default()), m.dof.unwrap_or(Dof::Ux), steps / PROBE_SAMPLES);
            out.push(Box::new(probe));
            self.probes.push((k, series));
        }
        if !self.partial.is_empty() {
            out.push(Box::new(Holds { held: self.partial.clone() }));
        }
        let motions: Vec<Motion> = d
            .loads
            .iter()
            .zip(&self.b.load_fns)
            .zip(&self.load_values)
            .map(|((l, f), v)| Motion::new(self.region_particles(&l.region).into_iter().filter(|&p| !self.fully_held(p)).collect(), l.dof, v.map_or_else(|| f.clone(), TimeFn::Constant)))
            .filter(|m| !m.particles.is_empty())
            .collect();
        if !motions.is_empty() {
            out.push(Box::new(Motions(motions)));
        }
        for st in &d.strikers {
            let axis = if st.axis == AxisDef::X { Axis::X } else { Axis::Y };
            out.push(Box::new(Hammer::along(self.region_particles(&st.region), axis, st.mass_kg.unwrap_or(f64::INFINITY), st.speed_m_per_s)));
        }
        out
    }

    fn record_break(&mut self, t_s: f64, b: usize) {
        let pitch = cell_pitch_m(&self.b.lattice);
        for c in &mut self.cracks {
            if c.first_break.is_none_or(|f| f.t_s == t_s) {
                let (along, across_m) = c.frame.coords(self.b.lattice.bond_midpoint(b));
                let along_m = along - c.tip;
                let r = along_m.hypot(across_m);
                let near = r <= FIRST_BREAK_TIP_PITCHES * pitch;
                c.first_break = Some(match c.first_break {
                    None => FirstBreak { t_s, bonds: 1, along_m, across_m, at_tip: near },
                    Some(f) => {
                        let farther = r > f.along_m.hypot(f.across_m);
                        FirstBreak { bonds: f.bonds + 1, at_tip: f.at_tip && near, along_m: if farther { along_m } else { f.along_m }, across_m: if farther { across_m } else { f.across_m }, ..f }
                    }
                });
            }
            if c.cluster.record(c.frame.break_of(&self.b.lattice, t_s, b)) {
                c.watch.advanced(t_s);
            }
            if let Some(band) = c.band.as_mut() {
                let (along, across) = c.frame.coords(self.b.lattice.bond_midpoint(b));
                band.record(t_s, along, across);
            }
        }
    }

    fn control(&mut self, info: &StepInfo) -> Control {
        let dt = self.dt_s;
        for c in &mut self.cracks {
            if let Some(r) = c.release.as_mut() {
                r.observe(info.t_s, c.cluster.front_m, crate::release::released_j(info.ledger));
            }
        }
        for w in &mut self.strikers {
            let (f, v) = if w.axis == AxisDef::X { (&info.system.fx, &info.system.vx) } else { (&info.system.fy, &info.system.vy) };
            let force: f64 = w.particles.iter().map(|&p| f[p]).sum();
            w.series.impulse_n_s += force * dt;
            w.series.final_velocity_m_s = w.particles.first().map_or(w.v0, |&p| v[p]);
            if info.step.is_multiple_of(w.every) {
                w.series.t_s.push(info.t_s);
                w.series.velocity_m_s.push(w.series.final_velocity_m_s);
                w.series.force_n.push(force);
            }
        }
        let stop = &self.b.def.stop;
        if let Some(r) = &stop.crack_reaches {
            let reached = |c: &Crack| match (r.length_m, c.stop_at_m) {
                (Some(l), _) => c.cluster.front_m - c.tip >= l,
                (None, Some(x)) => c.cluster.front_m >= x,
                (None, None) => false,
            };
            if self.cracks.iter().any(|c| c.name == r.crack && reached(c)) {
                self.stopped_by = StopReason::CrackReached;
                return Control::Stop;
            }
        }
        if stop.arrested_after == Some(ArrestRule::Certified) && self.certified_at_rest(info) {
            self.stopped_by = StopReason::Arrested;
            return Control::Stop;
        }
        if (stop.arrested_after_s.is_some() || stop.arrested_after.is_some()) && !self.cracks.is_empty() && self.cracks.iter().all(|c| c.may_arrest() && c.watch.arrested(info.t_s)) {
            self.stopped_by = StopReason::Arrested;
            return Control::Stop;
        }
        Control::Continue
    }

    fn finish(self, run: Run<'_>) -> SpecimenResult {
        let outcome = &run.outcome;
        let lat = &self.b.lattice;
        let measurements = self.measured();
        let members: u32 = self.cracks.iter().map(|c| c.cluster.members).sum();
        let stopped_by = if outcome.unstable.is_some() { StopReason::Unstable } else { self.stopped_by };
        let broken = run.broken_pairs.len() as u32;
        let windowed: Vec<&Crack> = self.cracks.iter().filter(|c| c.window.is_some()).collect();
        let status = if outcome.unstable.is_some() {
            Status::Unstable
        } else if (self.cracks.is_empty() && broken == 0) || (!self.cracks.is_empty() && members == 0 && !self.cracks.iter().all(|c| c.arrest_before_growth)) {
            Status::NoInitiation
        } else if !windowed.is_empty() {
            // The strip's rule: propagated once every windowed front crossed its window.
            if windowed.iter().all(|c| c.window.is_some_and(|(_, hi)| c.cluster.front_m >= hi)) {
                Status::Propagated
            } else if stopped_by == StopReason::Arrested {
                Status::Arrested
            } else {
                Status::Timeout
            }
        } else if stopped_by == StopReason::Arrested {
            Status::Arrested
        } else if stopped_by == StopReason::Time && self.b.def.stop.crack_reaches.is_some() {
            // The crack the run waited for did not get there.
            Status::Timeout
        } else {
            Status::Propagated
        };
        let (c2_lattice_m_s, c_r_lattice_m_s) = {
            let l = &self.b.def.lattice;
            let speeds = |kind, t_over_l| crate::strip::regular_lattice_speeds(kind, self.b.grid.spacing_m, t_over_l, l.segments(), &self.b.material, self.b.def.material.thickness_m, self.b.def.numerics.mass_rule, l.element_spec(), l.wall_width_over_l);
            match (l.kind, l.voronoi.as_ref().and_then(|v| v.relative_density)) {
                // A foam's c_R: its regular honeycomb's, of its density (ρ = (2/√3)·t/L) and
                // walls; its c2 stays unmeasured, as the strip tables have it.
                (crate::LatticeKind::Voronoi, Some(rho)) => (f64::NAN, speeds(crate::LatticeKind::Honeycomb, 0.5 * 3f64.sqrt() * rho).1),
                _ => speeds(l.kind, l.width_over_l()),
            }
        };
        let in_crack = (0..run.broken_pairs.len()).filter(|&i| self.cracks.iter().any(|c| c.cluster.in_crack[i])).count() as u32;
        SpecimenResult {
            name: self.b.def.name.clone(),
            status,
            stopped_by,
            diagnostic: outcome.unstable.clone(),
            lattice: lat.kind,
            particles: lat.particles(),
            bonds: lat.bonds(),
            removed_nodes: self.b.removed_nodes,
            spacing_m: lat.spacing_m,
            c2_m_s: self.b.material.c2_m_s(),
            critical_opening_m: self.opening_m,
            history: run.history.clone(),
            c2_lattice_m_s,
            c_r_lattice_m_s,
            psi0: run.psi0,
            dt_s: run.dt_s,
            dt_crit_s: run.dt_crit_s,
            steps: outcome.steps,
            break_rule: self.b.def.fracture.break_rule,
            broken_bonds: broken,
            off_crack_broken: broken - in_crack,
            ledger: outcome.ledger,
            max_ledger_closure: outcome.max_closure,
            ledger_closure: outcome.closure,
            preload: self.preload_report,
            relaxation_time_s: self.relaxation_s,
            momentum_n_s: [(0..run.system.particles()).map(|p| run.system.mass[p] * run.system.vx[p]).sum(), (0..run.system.particles()).map(|p| run.system.mass[p] * run.system.vy[p]).sum()],
            arrest_window_s: self.arrest_s.is_finite().then_some(self.arrest_s),
            arrest_certificates: self.certificates,
            certificate: self.certificate,
            wall_s: run.wall_s,
            measurements,
            frames_error: run.frames_error,
            bursts: run.breaks.as_ref().map(|b| crate::breaks::bursts(b, crate::breaks::burst_pause_s(crate::measure::cell_pitch_m(lat), self.b.material.c2_m_s()))),
            breaks: run.breaks,
            final_state: run.final_state,
        }
    }
}
