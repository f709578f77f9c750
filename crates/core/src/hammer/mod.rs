//! The drop-hammer three-point bend test (Zehnder & Rosakis 1990; paper 3.1–3.2): a notched
//! steel beam on two roller supports, struck at mid-span by a 195 kg hammer whose velocity
//! follows the reaction of the lattice. The crack is driven by moving boundaries.
//!
//! The notch is a slit one spacing wide at mid-span, between the two middle columns, from the
//! bottom edge to depth a0: every horizontal bond whose midpoint lies inside it is cut. Its tip
//! is the half-disc of radius d0/2 that closes the slit, so the last cut bond is the one whose
//! midpoint lies at y ≤ a0, and the first intact one sits on the rounded tip.

mod history;
mod scene;

pub use crate::striker::{Axis, Hammer, Rollers};
pub use history::{crack_history, CrackHistory};
pub use scene::{HammerResult, HammerScene};

use crate::bond::{bond_psi, bond_strains};
use crate::cluster::{CrackCluster, CrackFrame, Join};
use crate::dynamics::{Control, StepInfo};
use crate::effects::Effect;
use crate::error::CoreError;
use crate::lattice::{square::square_grid, Lattice, MassRule};
use crate::pipeline::{self, Experiment, Run, Setup};
use crate::pool::{Pool, Serial};
use crate::result::Status;
use crate::statics::solve_static_held;
use crate::system::System;

/// Radius of the unbreakable load-introduction zones around the hammer's contact and the
/// supports, in grid spacings (a choice of this scene: see [`HammerTest::prepare`]).
pub const DEFAULT_LOAD_ZONE_SPACINGS: f64 = 5.0;
/// Ψ0 is the largest Ψ of the static run's bonds within this many spacings of the notch tip.
pub const TIP_SEARCH_SPACINGS: f64 = 3.0;
/// Static residual target of the calibration run (linear at this load: two Newton steps).
pub const HAMMER_STATIC_TOL: f64 = 1e-10;
/// Newton iterations allowed for it.
pub const HAMMER_STATIC_ITERATIONS: u32 = 20;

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
    support_impulse: std::sync::Arc<std::sync::atomic::AtomicU64>,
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
        Ok(HammerTest { sc, lat, contact, supports: vec![0, nx - 1], mid_m: mid, a0_m: a0, force_n, frame, cluster: None, series, dt_s: f64::NAN, support_impulse: Default::default() })
    }

    /// The contact particles move with the hammer: prescribed, their mass the hammer's.
    fn hold_contact(&self, s: &mut System) {
        crate::striker::hold_contact(s, &self.contact);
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
        solve_static_held(&mut st, &f_ext, &held, HAMMER_STATIC_TOL, HAMMER_STATIC_ITERATIONS)?;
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

    /// The contact only: the rollers hold just u_y, which a whole-particle hold would
    /// over-constrain (holding more only lowers the largest eigenvalue, so the estimate would
    /// promise a longer step than the run's own system allows); left free they give a bound.
    fn hold_for_stability(&self, s: &mut System) {
        self.hold_contact(s);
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
        let rollers = Rollers::new(self.supports.clone());
        self.support_impulse = rollers.impulse_bits.clone();
        vec![Box::new(rollers), Box::new(Hammer::new(self.contact.clone(), self.sc.hammer_mass_kg, self.sc.impact_velocity_m_s))]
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
            lattice_momentum_n_s: (0..run.system.particles()).filter(|p| !self.contact.contains(p)).map(|p| run.system.mass[p] * run.system.vy[p]).sum(),
            support_impulse_n_s: f64::from_bits(self.support_impulse.load(std::sync::atomic::Ordering::Relaxed)),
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
