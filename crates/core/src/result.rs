//! What one run reports.

use crate::ledger::Ledger;

/// How a run ended: one enum for every scene and every crate (core, ensemble, report, the
/// command line); files and tables carry its lower-case name.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The crack front ran through the velocity window (branched or not); v is measured (or
    /// the diagnostic says why not).
    Propagated,
    /// The front stopped before the end of the velocity window; v is empty.
    Arrested,
    /// The simulated time limit came first while the front was still advancing.
    Timeout,
    /// A non-finite value or a broken energy ledger; nothing is measured.
    Unstable,
    /// The run could not be set up (the error says why); nothing is measured.
    Failed,
    /// An impact scene in which the crack never left the notch.
    NoInitiation,
}

impl Status {
    /// Every status, in table order.
    pub const ALL: [Status; 6] = [Status::Propagated, Status::Arrested, Status::Timeout, Status::Unstable, Status::Failed, Status::NoInitiation];

    /// Lower-case name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Status::Propagated => "propagated",
            Status::Arrested => "arrested",
            Status::Timeout => "timeout",
            Status::Unstable => "unstable",
            Status::Failed => "failed",
            Status::NoInitiation => "no_initiation",
        }
    }

    /// True for runs that went wrong (unstable or failed): the study exits 1.
    pub fn is_failure(self) -> bool {
        matches!(self, Status::Unstable | Status::Failed)
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The deformed lattice at the end of a run, for pictures.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FinalState {
    /// Reference x, m.
    pub x_m: Vec<f64>,
    /// Reference y, m.
    pub y_m: Vec<f64>,
    /// Displacement u_x at the end, m.
    pub ux_m: Vec<f64>,
    /// Displacement u_y at the end, m.
    pub uy_m: Vec<f64>,
    /// Nominal spacing, m.
    pub spacing_m: f64,
    /// Intact bonds as particle pairs.
    pub intact: Vec<[u32; 2]>,
    /// Broken bonds (pre-crack excluded) as particle pairs.
    pub broken: Vec<[u32; 2]>,
}

/// Everything a run measured.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunResult {
    /// How the run ended.
    pub status: Status,
    /// What went wrong (unstable runs), or why a propagated run has no velocity.
    pub diagnostic: Option<String>,
    /// Lattice family.
    pub lattice: String,
    /// Particles.
    pub particles: usize,
    /// Intact bonds at the start (pre-crack cut).
    pub bonds: usize,
    /// Pre-crack length a0, m.
    pub a0_m: f64,
    /// a0 over the nominal spacing.
    pub a0_over_l0: f64,
    /// Nominal spacing l0 (or L), m.
    pub spacing_m: f64,
    /// Half the modelled height h, m.
    pub h_m: f64,
    /// Edge displacement at initiation v_c, m.
    pub v_c_m: f64,
    /// The shear wave speed the speeds are divided by (`normalise_by`: the bulk's by default), m/s.
    pub c2_m_s: f64,
    /// γf of the run's `energy_from` (the bulk formula by default), J/m².
    pub gamma_f_j_m2: f64,
    /// γf of the bulk formula at the run's v_c, J/m².
    #[serde(default)]
    pub gamma_f_bulk_j_m2: f64,
    /// γf the lattice itself holds at the run's v_c (half its far-field stored energy per unit
    /// length and thickness), J/m².
    #[serde(default)]
    pub gamma_f_lattice_j_m2: f64,
    /// Which of the two γf and γf/γ0 report.
    #[serde(default)]
    pub energy_from: crate::scene::EnergyFrom,
    /// The bulk c2, m/s.
    #[serde(default)]
    pub c2_bulk_m_s: f64,
    /// The regular lattice's own long-wave shear speed along the crack, m/s (NaN where the
    /// lattice has no periodic cell: a foam; written as null, read back as NaN).
    #[serde(default, deserialize_with = "null_as_nan")]
    pub c2_lattice_m_s: f64,
    /// Which of the two c2 the speeds are divided by.
    #[serde(default)]
    pub normalise_by: crate::scene::SpeedScale,
    /// γ0 = K_c²/(2E), J/m².
    pub gamma_0_j_m2: f64,
    /// γf/γ0.
    pub gamma_f_over_gamma_0: f64,
    /// Critical strain energy density Ψ0, J/m³.
    pub psi0: f64,
    /// Ψ of the uncracked strip at the same v0 (its largest bond value), J/m³.
    pub psi_far: f64,
    /// Ψ0/Ψ_far.
    pub psi0_over_psi_far: f64,
    /// Steady-state velocity of the crack front, m/s (empty unless propagated).
    pub v_m_s: Option<f64>,
    /// v/c2.
    pub v_over_c2: Option<f64>,
    /// v over the bulk c2.
    #[serde(default)]
    pub v_over_c2_bulk: Option<f64>,
    /// v over the lattice's own c2.
    #[serde(default)]
    pub v_over_c2_lattice: Option<f64>,
    /// R² of the velocity fit.
    pub fit_r2: Option<f64>,
    /// Front advances in the fit.
    pub fit_points: usize,
    /// Velocity of the straight-band tip over the same window (the first version's
    /// measurement, kept for comparison), m/s; empty when the band tip did not cross it.
    pub band_v_m_s: Option<f64>,
    /// band_v/c2.
    pub band_v_over_c2: Option<f64>,
    /// Separate crack paths crossing the end of the velocity window.
    pub branches: u32,
    /// The most separate paths across any line the front passed.
    pub max_branches: u32,
    /// True when the crack split into two or more paths somewhere.
    pub branched: bool,
    /// Largest distance of a crack bond from the crack line, m.
    pub crack_y_extent_m: f64,
    /// Broken bonds in the crack cluster.
    pub crack_bonds: u32,
    /// The arrest window in force at the end, s (it grows with the crack's pace).
    pub arrest_window_s: f64,
    /// Arrest certificates tried (`stop.arrested_after = "certified"`), and whether one
    /// ended the run.
    #[serde(default)]
    pub arrest_certificates: u32,
    #[serde(default)]
    pub arrest_certified: bool,
    /// Slowest relaxation time of the damped lattice, s (what the arrest window's base waits
    /// for; infinite without damping, written as null and read back as infinite).
    #[serde(default, deserialize_with = "null_as_infinity")]
    pub relaxation_time_s: f64,
    /// Start of the velocity window (x of the front), m.
    pub window_from_m: f64,
    /// End of the velocity window, m.
    pub window_to_m: f64,
    /// Distance the front ran, m.
    pub run_distance_m: f64,
    /// Mean speed from release to the last front advance, m/s.
    pub mean_speed_m_s: f64,
    /// Time step used, s.
    pub dt_s: f64,
    /// Estimated stability limit, s.
    pub dt_crit_s: f64,
    /// Damping rate, 1/s.
    pub damping_rate_per_s: f64,
    /// Per-step damping factor used, λ' = 1 − exp(−r·Δt).
    pub lambda_per_step: f64,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub t_end_s: f64,
    /// Bonds broken in the dynamic phase.
    pub broken_bonds: u32,
    /// Crack bonds off the crack line (branches, side cracks).
    pub branch_broken: u32,
    /// Broken bonds not connected to the crack (damage elsewhere).
    pub off_crack_broken: u32,
    /// Energy ledger at the end.
    pub ledger: Ledger,
    /// Ledger closure at the end.
    pub ledger_closure: f64,
    /// Largest ledger closure during the run.
    pub max_ledger_closure: f64,
    /// Static residual relative to the largest bond force.
    pub static_residual: f64,
    /// Newton iterations of the static pre-load.
    pub static_iterations: u32,
    /// Wall-clock seconds of the whole run.
    pub wall_s: f64,
    /// Where the run's seconds went.
    #[serde(default)]
    pub phase_s: crate::pipeline::PhaseSeconds,
    /// Times of front advances, s.
    pub tip_t_s: Vec<f64>,
    /// Front positions, m.
    pub tip_x_m: Vec<f64>,
    /// Times of band-tip advances, s.
    pub band_t_s: Vec<f64>,
    /// Band-tip positions, m.
    pub band_x_m: Vec<f64>,
    /// The ledger against time and every break, when asked for.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub history: Option<crate::history::History>,
    /// A frame sink that failed: why (the run itself is complete).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub frames_error: Option<String>,
    /// Every break, when asked for (`log_breaks`).
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub breaks: Option<Vec<crate::breaks::BreakEvent>>,
    /// The breaks' bursts ([`crate::breaks::bursts`]), with the break log.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub bursts: Option<Vec<crate::breaks::Burst>>,
    /// The energy released per unit of new crack surface while the front crossed the velocity
    /// window, J/m² (G over the window, comparable to γf), with the break log.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub g_window_j_m2: Option<f64>,
    /// The running G(v) along the front ([`crate::release`]), with the break log.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub g_running: Option<Vec<crate::release::ReleasePoint>>,
    /// The crack path's roughness ([`crate::roughness`]), with the break log.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub roughness: Option<crate::roughness::Roughness>,
    /// The final deformed state, when asked for.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub final_state: Option<FinalState>,
}

/// NaN: the serde default of a speed a record written before it existed does not hold.
pub fn nan() -> f64 {
    f64::NAN
}

/// An f64 that JSON may hold as null: serde_json writes a NaN as null, so a journal keeps a
/// missing value as null, and reading it back gives the NaN again (regression: a foam strip's
/// `c2_lattice_m_s`, NaN, made its own study journal unreadable on resume).
pub fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// An f64 that JSON may hold as null because it is infinite: a lattice without damping never
/// relaxes. Regression (issue 21's table check, which reads the records back as a journal
/// does): an undamped strip's `relaxation_time_s` made its study's journal unreadable on resume.
pub fn null_as_infinity<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}
