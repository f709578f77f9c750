//! What the hammer run takes and what it reports, with the checks that keep every value from
//! making it panic.

use super::DEFAULT_LOAD_ZONE_SPACINGS;
use crate::error::CoreError;
use crate::lattice::Alpha;
use crate::ledger::Ledger;
use crate::material::Material;
use crate::result::{FinalState, Status};
use crate::scene::{check_step_and_alpha, TimeStep};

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
    /// The lattice's momentum along y at the end (every particle but the hammer's contact
    /// ones, whose mass moves with the hammer), N·s. The lattice starts at rest.
    #[serde(default)]
    pub lattice_momentum_n_s: f64,
    /// The impulse the roller supports gave the lattice along y, N·s.
    #[serde(default)]
    pub support_impulse_n_s: f64,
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
    /// The break log's bursts ([`crate::breaks::bursts`]: breaks following each other faster
    /// than a crack at 0.1·c2 crosses a spacing), every break counted, on the crack or not.
    #[serde(default)]
    pub bursts: Vec<crate::breaks::Burst>,
    /// Final state for the picture.
    pub final_state: FinalState,
}

impl HammerScene {
    /// Check every number of the scene, so no value can make the run panic.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.material.validate()?;
        let bad = |k: &str, why: String| Err(CoreError::bad(k, why));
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
        check_step_and_alpha(self.time_step, self.alpha)
    }
}
