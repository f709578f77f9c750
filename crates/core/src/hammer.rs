//! The drop-hammer three-point bend test (Zehnder & Rosakis 1990; paper 3.1–3.2): a notched
//! steel beam on two roller supports, struck at mid-span by a 195 kg hammer whose velocity
//! follows the reaction of the lattice. The crack is driven by moving boundaries.
//!
//! The notch is a slit one spacing wide at mid-span, between the two middle columns, from the
//! bottom edge to depth a0: every horizontal bond whose midpoint lies inside it is cut. Its tip
//! is the half-disc of radius d0/2 that closes the slit, so the last cut bond is the one whose
//! midpoint lies at y ≤ a0, and the first intact one sits on the rounded tip.

use crate::bond::{bond_psi, bond_strains};
use crate::cluster::{CrackCluster, CrackFrame, Join};
use crate::dynamics::{Control, StepInfo};
use crate::effects::Effect;
use crate::error::CoreError;
use crate::lattice::{square::square_grid, Alpha, Lattice, MassRule};
use crate::ledger::Ledger;
use crate::material::Material;
use crate::pipeline::{self, Experiment, Run, Setup};
use crate::pool::{Pool, Serial};
use crate::result::{FinalState, Status};
use crate::scene::TimeStep;
use crate::statics::solve_static_held;
use crate::system::System;

/// Radius of the unbreakable load-introduction zones around the hammer's contact and the
/// supports, in grid spacings (a choice of this scene: see [`HammerTest::prepare`]).
pub const DEFAULT_LOAD_ZONE_SPACINGS: f64 = 5.0;
/// Ψ0 is the largest Ψ of the static run's bonds within this many spacings of the notch tip.
pub const TIP_SEARCH_SPACINGS: f64 = 3.0;
/// Static residual target of the calibration run (linear at this load: two Newton steps).
pub const HAMMER_STATIC_TOL: f64 = 1e-10;

/// Everything the hammer run needs. Defaults are the paper's.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HammerScene {
    /// Particles along the span.
    pub nx: usize,
    /// Beam length (span) L, m.
    pub length_m: f64,
    /// Beam height h, m.
    pub height_m: f64,
    /// Thickness B, m.
    pub thickness_m: f64,
    /// Material (K_c = 62 MPa·√m for this steel).
    pub material: Material,
    /// Notch depth over h (0.29).
    pub notch_depth_over_h: f64,
    /// Hammer mass, kg.
    pub hammer_mass_kg: f64,
    /// Hammer velocity at impact, m/s (negative: downwards).
    pub impact_velocity_m_s: f64,
    /// Top particles moving with the hammer.
    pub contact_particles: usize,
    /// Geometry factor f(a0/h) of K_I = F·L/(B·h^{3/2})·f (1.5).
    pub k_factor: f64,
    /// Damping rate, 1/s (paper: λ = 1e-7 at 0.01 ns → 1e4).
    pub damping_rate_per_s: f64,
    /// Time step policy.
    pub time_step: TimeStep,
    /// Rotational inertia.
    pub alpha: Alpha,
    /// Simulated time limit, s.
    pub max_time_s: f64,
    /// Stop when the crack has run this fraction of the ligament.
    pub stop_at: f64,
    /// Record the series every this many steps.
    pub sample_every: u64,
    /// Bonds within this many grid spacings of a contact or support particle cannot break.
    pub load_zone_spacings: f64,
    /// Unstable above this ledger closure.
    pub ledger_bound: f64,
}

impl Default for HammerScene {
    fn default() -> Self {
        HammerScene {
            nx: 218,
            length_m: 0.304,
            height_m: 0.128,
            thickness_m: 0.0095,
            material: Material { e_pa: 196e9, nu: 0.3, rho_kg_m3: 7900.0, kc_pa_sqrt_m: 62e6 },
            notch_depth_over_h: 0.29,
            hammer_mass_kg: 195.0,
            impact_velocity_m_s: -5.0,
            contact_particles: 10,
            k_factor: 1.5,
            damping_rate_per_s: 1e4,
            // The square-grid default of the accuracy study, as the hammer study file has it.
            time_step: TimeStep::FractionOfCritical(0.1),
            alpha: Alpha::Fixed(1e-3),
            max_time_s: 400e-6,
            stop_at: 0.9,
            sample_every: 10,
            load_zone_spacings: DEFAULT_LOAD_ZONE_SPACINGS,
            ledger_bound: 1e-3,
        }
    }
}

/// What the hammer run measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HammerResult {
    /// Propagated (the crack crossed `stop_at`), timeout, no initiation, or unstable.
    pub status: Status,
    /// Diagnostic of an unstable run.
    pub diagnostic: Option<String>,
    /// Grid spacing d0, m.
    pub spacing_m: f64,
    /// Notch depth a0, m.
    pub a0_m: f64,
    /// Shear wave speed, m/s.
    pub c2_m_s: f64,
    /// Force of the static run that gives K_I = K_c, N.
    pub static_force_n: f64,
    /// Ψ0 from the static run (largest Ψ at the notch tip), J/m³.
    pub psi0: f64,
    /// Time step, s.
    pub dt_s: f64,
    /// Stability limit, s.
    pub dt_crit_s: f64,
    /// Steps.
    pub steps: u64,
    /// Time of the first break, s.
    pub initiation_s: Option<f64>,
    /// Tip events: time, s.
    pub tip_t_s: Vec<f64>,
    /// Tip events: crack length from the bottom edge, m.
    pub tip_len_m: Vec<f64>,
    /// Sampled time, s.
    pub t_s: Vec<f64>,
    /// Hammer velocity, m/s.
    pub hammer_v_m_s: Vec<f64>,
    /// Reaction force of the contact particles on the hammer, N (positive: upwards).
    pub reaction_n: Vec<f64>,
    /// Crack length at the samples, m.
    pub crack_len_m: Vec<f64>,
    /// m_h·(v_h − v_I) at the end, N·s.
    pub hammer_momentum_change_n_s: f64,
    /// Σ F_r·Δt at the end, N·s.
    pub reaction_impulse_n_s: f64,
    /// Bonds broken.
    pub broken_bonds: u32,
    /// Bonds broken but not connected to the crack cluster.
    pub off_crack_broken: u32,
    /// Bonds in the crack cluster.
    pub crack_bonds: u32,
    /// Largest horizontal distance of a crack bond from the notch line, m.
    pub crack_x_extent_m: f64,
    /// Energy ledger.
    pub ledger: Ledger,
    /// Largest ledger closure.
    pub max_ledger_closure: f64,
    /// Wall seconds.
    pub wall_s: f64,
    /// Supported particles (rollers), for the picture.
    pub support_particles: Vec<u32>,
    /// Particles moving with the hammer, for the picture.
    pub contact_particles: Vec<u32>,
    /// Final state for the picture.
    pub final_state: FinalState,
}

/// Roller supports: the vertical degree of freedom of these particles is held at zero.
pub struct Rollers {
    /// The supported particles.
    pub particles: Vec<usize>,
}

impl Effect for Rollers {
    fn name(&self) -> &'static str {
        "rollers"
    }
    fn before_integrate(&mut self, s: &mut System, _t: f64, _dt: f64) {
        for &p in &self.particles {
            s.fy[p] = 0.0;
            s.vy[p] = 0.0;
        }
    }
}

/// The direction a [`Hammer`] moves in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Axis {
    /// Along x.
    X,
    /// Along y.
    Y,
}

/// The drop hammer: its contact particles move with it, and it slows by their reaction,
/// m_h·dv_h/dt = F_r. With an infinite mass it is a driven edge moving at a constant speed.
pub struct Hammer {
    /// The direction of motion.
    pub axis: Axis,
    /// Contact particles (prescribed, their mass counted with the hammer).
    pub particles: Vec<usize>,
    /// Hammer mass, kg.
    pub mass_kg: f64,
    /// Hammer velocity, m/s.
    pub v_m_s: f64,
    /// Hammer displacement along its axis, m.
    pub y_m: f64,
    /// Σ F_r·Δt, N·s.
    pub impulse_n_s: f64,
    /// The last reaction, N.
    pub reaction_n: f64,
    last_dy: f64,
    work_j: f64,
}

impl Hammer {
    /// A hammer of `mass_kg` moving along y at `v0` (m/s) on `particles`.
    pub fn new(particles: Vec<usize>, mass_kg: f64, v0: f64) -> Self {
        Hammer { axis: Axis::Y, particles, mass_kg, v_m_s: v0, y_m: 0.0, impulse_n_s: 0.0, reaction_n: 0.0, last_dy: 0.0, work_j: 0.0 }
    }

    /// `particles` driven along `axis` at a constant `v_m_s` (an infinite mass).
    pub fn driven(particles: Vec<usize>, axis: Axis, v_m_s: f64) -> Self {
        Hammer { axis, ..Hammer::new(particles, f64::INFINITY, v_m_s) }
    }
}

impl Effect for Hammer {
    fn name(&self) -> &'static str {
        "hammer"
    }
    fn before_integrate(&mut self, s: &mut System, _t: f64, dt: f64) {
        // The lattice pushes the contact particles with Σ f: that is the reaction on the hammer.
        let force = if self.axis == Axis::X { &s.fx } else { &s.fy };
        let f: f64 = self.particles.iter().map(|&p| force[p]).sum();
        // Work on the lattice over the last move, by the trapezoid the scheme conserves.
        self.work_j -= 0.5 * (self.reaction_n + f) * self.last_dy;
        self.reaction_n = f;
        self.impulse_n_s += f * dt;
        self.v_m_s += f / self.mass_kg * dt;
        self.last_dy = self.v_m_s * dt;
        self.y_m += self.last_dy;
    }
    fn after_integrate(&mut self, s: &mut System, _t: f64, _dt: f64) {
        let (u, v) = if self.axis == Axis::X { (&mut s.ux, &mut s.vx) } else { (&mut s.uy, &mut s.vy) };
        for &p in &self.particles {
            u[p] = self.y_m;
            v[p] = self.v_m_s;
        }
    }
    fn external_work_j(&self) -> f64 {
        self.work_j
    }
}

impl HammerScene {
    /// Check every number of the scene, so no value can make the run panic.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.material.validate()?;
        let bad = |k: &str, why: String| Err(CoreError::Invalid(format!("{k}: {why}")));
        if self.nx < 20 || self.nx % 2 != 0 {
            return bad("nx", format!("{} must be an even number of at least 20", self.nx));
        }
        if self.contact_particles == 0 || self.contact_particles > self.nx - 2 {
            return bad("contact_particles", format!("{} must lie between 1 and nx − 2 = {}", self.contact_particles, self.nx - 2));
        }
        if self.sample_every == 0 {
            return bad("sample_every", "must be at least 1 step".into());
        }
        for (k, v) in [("length_m", self.length_m), ("height_m", self.height_m), ("thickness_m", self.thickness_m), ("hammer_mass_kg", self.hammer_mass_kg), ("k_factor", self.k_factor), ("max_time_s", self.max_time_s), ("load_zone_spacings", self.load_zone_spacings), ("ledger_bound", self.ledger_bound)] {
            if !(v.is_finite() && v > 0.0) {
                return bad(k, format!("{v} must be a positive finite number"));
            }
        }
        if !(self.notch_depth_over_h > 0.0 && self.notch_depth_over_h < 0.9) {
            return bad("notch_depth_over_h", format!("{} must lie in (0, 0.9)", self.notch_depth_over_h));
        }
        if !(self.stop_at > 0.0 && self.stop_at <= 1.0) {
            return bad("stop_at", format!("{} must lie in (0, 1]", self.stop_at));
        }
        if !(self.damping_rate_per_s.is_finite() && self.damping_rate_per_s >= 0.0) {
            return bad("damping_rate_per_s", format!("{} must be finite and not negative", self.damping_rate_per_s));
        }
        if !self.impact_velocity_m_s.is_finite() {
            return bad("impact_velocity_m_s", "must be finite".into());
        }
        match self.time_step {
            TimeStep::FractionOfCritical(f) if !(f > 0.0 && f <= 1.0) => bad("dt_fraction", format!("{f} must lie in (0, 1]")),
            TimeStep::Seconds(t) if !(t.is_finite() && t > 0.0) => bad("dt_s", format!("{t} must be a positive finite number")),
            _ => match self.alpha {
                Alpha::Fixed(a) if !(a.is_finite() && a > 0.0) => bad("alpha", format!("{a} must be a positive finite number")),
                _ => Ok(()),
            },
        }
    }
}

/// Run the hammer scene.
pub fn run_hammer(sc: &HammerScene) -> Result<HammerResult, CoreError> {
    run_hammer_in(sc, &Serial)
}

/// [`run_hammer`] with the step's tasks on `pool`: the same bits for any pool.
pub fn run_hammer_in(sc: &HammerScene, pool: &dyn Pool) -> Result<HammerResult, CoreError> {
    pipeline::run(HammerTest::new(sc)?, None, pool)
}

/// The hammer test as an [`Experiment`].
pub struct HammerTest<'s> {
    sc: &'s HammerScene,
    lat: Lattice,
    contact: Vec<usize>,
    supports: Vec<usize>,
    mid_m: f64,
    a0_m: f64,
    force_n: f64,
    frame: CrackFrame,
    cluster: Option<CrackCluster>,
    series: Series,
    dt_s: f64,
}

/// What the hammer records while it runs.
#[derive(Default)]
struct Series {
    t_s: Vec<f64>,
    crack_len_m: Vec<f64>,
    reaction_n: Vec<f64>,
    hammer_v_m_s: Vec<f64>,
    reaction_impulse_n_s: f64,
    last_v_m_s: f64,
}

impl<'s> HammerTest<'s> {
    /// The beam of `sc`, checked, its notch cut and its lattice built.
    ///
    /// The notch is a slit one spacing wide at mid-span, between the two middle columns, from
    /// the bottom edge to depth a0: every horizontal bond whose midpoint lies inside it is cut.
    pub fn new(sc: &'s HammerScene) -> Result<Self, CoreError> {
        sc.validate()?;
        let mut grid = square_grid(sc.nx, sc.length_m, sc.height_m, 0, true)?;
        let d0 = grid.spacing_m;
        let nx = sc.nx;
        let ny = grid.len() / nx;
        let a0 = sc.notch_depth_over_h * sc.height_m;
        let mid = 0.5 * grid.width_m;
        for w in grid.walls.iter_mut() {
            let (xi, yi, xj, yj) = (grid.x[w.i as usize], grid.y[w.i as usize], grid.x[w.j as usize], grid.y[w.j as usize]);
            let horizontal = (yi - yj).abs() < 1e-12 * d0;
            if horizontal && (0.5 * (xi + xj) - mid).abs() < 0.25 * d0 && 0.5 * (yi + yj) <= a0 {
                w.cut = true;
            }
        }
        if !grid.walls.iter().any(|w| w.cut) {
            return Err(CoreError::Invalid("the notch cuts no bond: nx must be even so mid-span lies between two columns".into()));
        }
        let lat = Lattice::from_grid(&grid, 1, sc.thickness_m, sc.material.rho_kg_m3, MassRule::Cell, sc.alpha)?;
        let top = ny - 1;
        let c0 = nx / 2 - sc.contact_particles / 2;
        let contact: Vec<usize> = (c0..c0 + sc.contact_particles).map(|c| top * nx + c).collect();
        // Static force at mid-span with K_I = F·L/(B·h^{3/2})·f = K_c.
        let m = sc.material;
        let force_n = m.kc_pa_sqrt_m * sc.thickness_m * sc.height_m.powf(1.5) / (sc.length_m * sc.k_factor);
        let series = Series { last_v_m_s: sc.impact_velocity_m_s, ..Series::default() };
        // The crack runs upwards from the notch along x = L/2.
        let frame = CrackFrame::along_y(mid);
        Ok(HammerTest { sc, lat, contact, supports: vec![0, nx - 1], mid_m: mid, a0_m: a0, force_n, frame, cluster: None, series, dt_s: f64::NAN })
    }

    /// The contact particles move with the hammer: prescribed, their mass the hammer's.
    fn hold_contact(&self, s: &mut System) {
        for &p in &self.contact {
            s.prescribe(p);
            s.mass[p] = 0.0;
            s.inertia[p] = 0.0;
        }
    }

    /// Ψ0: the largest Ψ near the notch tip of the static run at the force that gives K_c.
    fn calibrate(&self) -> Result<f64, CoreError> {
        let (sc, lat) = (self.sc, &self.lat);
        let m = sc.material;
        let mut st = System::new(lat, &m, sc.thickness_m);
        let mut f_ext = vec![0.0; 3 * st.particles()];
        for &p in &self.contact {
            f_ext[3 * p + 1] = -self.force_n / self.contact.len() as f64;
        }
        let sup = &self.supports;
        let held = [3 * sup[0] + 1, 3 * sup[1] + 1, 3 * sup[0]];
        solve_static_held(&mut st, &f_ext, &held, HAMMER_STATIC_TOL, 20)?;
        let tip = (self.mid_m, self.a0_m);
        let near_tip = |k: usize| {
            let (xm, ym) = lat.bond_midpoint(st.bid[k] as usize);
            (xm - tip.0).hypot(ym - tip.1) <= TIP_SEARCH_SPACINGS * lat.spacing_m
        };
        let psi = |k: usize| bond_psi(m.e_pa, m.g_pa(), lat.bh[st.bid[k] as usize], &bond_strains(&st.frame(k), &st.dof(st.ends(k).0), &st.dof(st.ends(k).1)));
        Ok(st.intact().filter(|&k| near_tip(k)).map(psi).fold(0.0, f64::max))
    }
}

impl Experiment for HammerTest<'_> {
    type Output = HammerResult;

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
            keep_final_state: true,
            keep_history: false,
        }
    }

    fn hold_for_stability(&self, s: &mut System) {
        self.hold_contact(s);
        for &p in &self.supports {
            s.prescribe(p);
        }
    }

    /// Load introduction zones: the bonds within `load_zone_spacings` of a contact or support
    /// particle are kept unbreakable. A rigid 10-particle punch and point supports are singular
    /// in a brittle lattice: left breakable they are crushed past Ψ0 (at the punch corners and
    /// the supports) long before the notch initiates, where the real tup and rollers are rounded
    /// and the steel yields locally. This is a choice of this scene, and it is reported.
    fn prepare(&mut self, s: &mut System, dt_s: f64) -> Result<f64, CoreError> {
        self.dt_s = dt_s;
        let psi0 = self.calibrate()?;
        self.hold_contact(s);
        let lat = &self.lat;
        let zone = self.sc.load_zone_spacings * lat.spacing_m;
        let anchors: Vec<usize> = self.contact.iter().chain(self.supports.iter()).copied().collect();
        for k in 0..s.slots() {
            let (xm, ym) = lat.bond_midpoint(s.bid[k] as usize);
            let near = anchors.iter().any(|&p| (lat.x[p] - xm).hypot(lat.y[p] - ym) < zone);
            s.bphi_crit[k] = if near { f64::INFINITY } else { psi0 * s.barea[k] * s.bl[k] };
        }
        // A crushed bond under the hammer joins the crack only if the crack reaches its cells.
        self.cluster = Some(self.frame.cluster(Join::Cells, lat.cells, &lat.precrack_cells, &lat.precrack_midpoints, self.a0_m));
        Ok(psi0)
    }

    fn max_time_s(&self) -> f64 {
        self.sc.max_time_s
    }

    fn effects(&mut self) -> Vec<Box<dyn Effect>> {
        vec![Box::new(Rollers { particles: self.supports.clone() }), Box::new(Hammer::new(self.contact.clone(), self.sc.hammer_mass_kg, self.sc.impact_velocity_m_s))]
    }

    fn record_break(&mut self, t_s: f64, b: usize) {
        let br = self.frame.break_of(&self.lat, t_s, b);
        self.cluster.as_mut().expect("prepared").record(br);
    }

    fn control(&mut self, info: &StepInfo) -> Control {
        let front = self.cluster.as_ref().expect("prepared").front_m;
        let se = &mut self.series;
        // Independent bookkeeping of the reaction impulse from the forces of this step.
        let f: f64 = self.contact.iter().map(|&p| info.system.fy[p]).sum();
        se.reaction_impulse_n_s += f * self.dt_s;
        se.last_v_m_s = info.system.vy[self.contact[0]];
        if info.step % self.sc.sample_every == 0 {
            se.t_s.push(info.t_s);
            se.crack_len_m.push(front);
            se.reaction_n.push(f);
            se.hammer_v_m_s.push(se.last_v_m_s);
        }
        if front >= self.stop_len_m() {
            Control::Stop
        } else {
            Control::Continue
        }
    }

    fn finish(self, run: Run<'_>) -> HammerResult {
        let sc = self.sc;
        let cluster = self.cluster.as_ref().expect("prepared");
        let outcome = &run.outcome;
        let status = if outcome.unstable.is_some() {
            Status::Unstable
        } else if cluster.front_m >= self.stop_len_m() {
            Status::Propagated
        } else if cluster.t_s.is_empty() {
            Status::NoInitiation
        } else {
            Status::Timeout
        };
        let se = self.series;
        HammerResult {
            status,
            diagnostic: outcome.unstable.clone(),
            spacing_m: self.lat.spacing_m,
            a0_m: self.a0_m,
            c2_m_s: sc.material.c2_m_s(),
            static_force_n: self.force_n,
            psi0: run.psi0,
            dt_s: run.dt_s,
            dt_crit_s: run.dt_crit_s,
            steps: outcome.steps,
            initiation_s: cluster.t_s.first().copied(),
            tip_t_s: cluster.t_s.clone(),
            tip_len_m: cluster.front_series_m.clone(),
            t_s: se.t_s,
            hammer_v_m_s: se.hammer_v_m_s,
            reaction_n: se.reaction_n,
            crack_len_m: se.crack_len_m,
            hammer_momentum_change_n_s: sc.hammer_mass_kg * (se.last_v_m_s - sc.impact_velocity_m_s),
            reaction_impulse_n_s: se.reaction_impulse_n_s,
            broken_bonds: run.broken_pairs.len() as u32,
            off_crack_broken: cluster.off_crack(),
            crack_bonds: cluster.members,
            crack_x_extent_m: cluster.across_extent_m(),
            ledger: outcome.ledger,
            max_ledger_closure: outcome.max_closure,
            wall_s: run.wall_s,
            support_particles: self.supports.iter().map(|&p| p as u32).collect(),
            contact_particles: self.contact.iter().map(|&p| p as u32).collect(),
            final_state: run.final_state.unwrap_or_default(),
        }
    }
}

impl HammerTest<'_> {
    /// The crack length at which the run stops, m.
    fn stop_len_m(&self) -> f64 {
        self.a0_m + self.sc.stop_at * (self.sc.height_m - self.a0_m)
    }
}

/// Headline numbers of a hammer run's crack history.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CrackHistory {
    /// Time of the first break at the notch, s.
    pub initiation_s: Option<f64>,
    /// (last length − first length)/(last time − first time), m/s.
    pub average_speed_m_s: Option<f64>,
    /// Mean least-squares speed within bursts (runs of ≥ 3 tip advances without a pause), m/s.
    pub burst_speed_m_s: Option<f64>,
    /// Bursts found.
    pub bursts: usize,
    /// End of the first burst after initiation: the first departure from the initial speed, s.
    pub first_departure_after_initiation_s: Option<f64>,
    /// A gap between tip advances longer than this is a pause, s.
    pub pause_s: f64,
}

/// Summarise tip events: a pause is a gap longer than the time a crack at 0.1·c2 needs to
/// advance one spacing.
pub fn crack_history(t: &[f64], len: &[f64], spacing_m: f64, c2_m_s: f64) -> CrackHistory {
    let pause = spacing_m / (0.1 * c2_m_s);
    let n = t.len();
    let mut bursts: Vec<(usize, usize)> = Vec::new();
    let mut start = 0;
    for k in 1..=n {
        if k == n || t[k] - t[k - 1] > pause {
            if k - start >= 3 {
                bursts.push((start, k));
            }
            start = k;
        }
    }
    let mut wsum = 0.0;
    let mut vsum = 0.0;
    for &(a, b) in &bursts {
        if let Some(f) = crate::crack::fit_velocity(&t[a..b], &len[a..b], f64::NEG_INFINITY, f64::INFINITY) {
            vsum += f.v_m_s * (b - a) as f64;
            wsum += (b - a) as f64;
        }
    }
    CrackHistory {
        initiation_s: t.first().copied(),
        average_speed_m_s: (n >= 2 && t[n - 1] > t[0]).then(|| (len[n - 1] - len[0]) / (t[n - 1] - t[0])),
        burst_speed_m_s: (wsum > 0.0).then(|| vsum / wsum),
        bursts: bursts.len(),
        first_departure_after_initiation_s: bursts.first().map(|&(_, b)| t[b - 1] - t[0]),
        pause_s: pause,
    }
}
