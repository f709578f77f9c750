//! A scene: everything one strip run needs — lattice, material, loading, effects, time
//! stepping, measurement window and stop rules. `core` receives it fully formed; reading it from
//! a file is the caller's business.

use crate::error::CoreError;
use crate::lattice::{Alpha, Grid, MassRule};
use crate::material::Material;

/// How the time step is chosen.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum TimeStep {
    /// Δt = f·Δt_crit, 0 < f ≤ 1.
    FractionOfCritical(f64),
    /// Δt in seconds (refused above Δt_crit).
    Seconds(f64),
    /// Δt in seconds, not refused above Δt_crit: the run is then expected to go unstable and
    /// be reported so (fault and stability tests; a scene's `unchecked_dt = true`).
    Unchecked(f64),
}

/// The checks of an impact scene's time step (a fraction in (0, 1] or positive seconds) and
/// rotational inertia (positive), naming the scene-file keys.
pub fn check_step_and_alpha(time_step: TimeStep, alpha: Alpha) -> Result<(), CoreError> {
    let bad = |k: &str, why: String| Err(CoreError::bad(k, why));
    match time_step {
        TimeStep::FractionOfCritical(f) if !(f > 0.0 && f <= 1.0) => bad("dt_fraction", format!("{f} must lie in (0, 1]")),
        TimeStep::Seconds(t) | TimeStep::Unchecked(t) if !(t.is_finite() && t > 0.0) => bad("dt_s", format!("{t} must be a positive finite number")),
        _ => match alpha {
            Alpha::Fixed(a) if !(a.is_finite() && a > 0.0) => bad("alpha", format!("{a} must be a positive finite number")),
            _ => Ok(()),
        },
    }
}

/// When a run's measurement is complete. Scene files use it as their `[stop]` table.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopRules {
    /// Start of the velocity window, fraction of the initial ligament (0.3).
    pub window_from: f64,
    /// End of the velocity window, fraction of the ligament (0.7); a crack that stops before it is arrested.
    pub window_to: f64,
    /// Stop once the tip has passed this fraction of the ligament (0.75).
    pub stop_at: f64,
    /// Base of the arrest window, s: the front has stopped when it has not advanced for
    /// max(this, 3 × its longest gap so far). `None`: the larger of 2·(2h)/c2 and three slowest
    /// relaxation times of the damped lattice.
    pub arrest_window_s: Option<f64>,
    /// Or a named arrest rule: "relaxation" (wait out that window) or "certified" (end as soon
    /// as no bond can break again, see [`crate::certify`]). `None`: [`strip_arrest`].
    pub arrested_after: Option<crate::specimen::model::ArrestRule>,
    /// Simulated time limit, s. `None`: 100·w/c2.
    pub max_time_s: Option<f64>,
    /// Join a broken bond to the crack when its midpoint is within this distance of a crack
    /// bond's, m, instead of through shared cells (for comparison and scenes without cells).
    #[serde(alias = "join_distance")]
    pub join_distance_m: Option<f64>,
    /// Half-width of the crack band in spacings (square) or cell rows (honeycomb) (3).
    pub band_rows: f64,
}

impl Default for StopRules {
    fn default() -> Self {
        StopRules { window_from: 0.3, window_to: 0.7, stop_at: 0.75, arrest_window_s: None, arrested_after: None, max_time_s: None, join_distance_m: None, band_rows: 3.0 }
    }
}

/// The strip's arrest rule when its `[stop]` names neither a window nor a rule: end an
/// arrested run once the forecast proves nothing more breaks (validated against the relaxation
/// rule on every arrested run of the shipped strip studies: no status or broken-bond count
/// moved). Undamped strips wait out the transit window: nothing there settles for a forecast
/// to certify.
pub const STRIP_ARREST: crate::specimen::model::ArrestRule = crate::specimen::model::ArrestRule::Certified;

/// [`STRIP_ARREST`] for a strip damped at `damping_rate_per_s`.
pub fn strip_arrest(damping_rate_per_s: f64) -> crate::specimen::model::ArrestRule {
    if damping_rate_per_s > 0.0 {
        STRIP_ARREST
    } else {
        crate::specimen::model::ArrestRule::Relaxation
    }
}

/// Where the strip's fracture energy γf comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EnergyFrom {
    /// The bulk formula γf = v_c²E/(2h(1 − ν²)), v_c from the bulk (the paper).
    #[default]
    Bulk,
    /// The lattice itself: half its far-field stored energy per unit length and thickness in
    /// the static pre-load, with v_c raised or lowered until that is the crack length's γf.
    Lattice,
}

/// Which shear wave speed a strip's velocities are divided by.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SpeedScale {
    /// The bulk c2 = √(G/ρ) (the paper).
    #[default]
    Bulk,
    /// The regular lattice's own long-wave shear speed along the crack (rotations free),
    /// from a periodic cell ([`crate::properties`]).
    Lattice,
}

/// The strip of Nilsson (paper 3.1) on a given grid.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The grid, possibly perturbed, with its pre-crack marked.
    pub grid: Grid,
    /// Beams per honeycomb wall (1 = the paper).
    pub wall_segments: u32,
    /// The element every wall is (the paper's beam unless the file says `element = "frame"`).
    pub element: crate::lattice::ElementSpec,
    /// Bulk material.
    pub material: Material,
    /// Out-of-plane thickness B, m.
    pub thickness_m: f64,
    /// Mass lumping rule.
    pub mass_rule: MassRule,
    /// Rotational inertia factor.
    pub alpha: Alpha,
    /// Time step policy.
    pub time_step: TimeStep,
    /// Damping rate r, 1/s (paper: 3e5).
    pub damping_rate_per_s: f64,
    /// Measurement and stop rules.
    pub stop: StopRules,
    /// A ledger closure above this marks the run unstable.
    pub ledger_bound: f64,
    /// Where γf (and so v_c) comes from.
    pub energy_from: EnergyFrom,
    /// Which c2 the velocities are divided by.
    pub normalise_by: SpeedScale,
    /// Keep the final deformed state in the result (for pictures).
    pub keep_final_state: bool,
    /// Keep the ledger against time and every break in the result (for pictures).
    pub keep_history: bool,
    /// Keep every break (time, beam, place, Ψ/Ψ0, energy) and the bursts they form.
    pub log_breaks: bool,
    /// When within its step a breaking bond lets go.
    pub break_instant: crate::system::BreakInstant,
}

impl Scene {
    /// Check every number of the scene.
    pub fn validate(&self) -> Result<(), CoreError> {
        self.material.validate()?;
        let pos = |k: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(CoreError::Invalid(format!("{k} = {v} must be a positive finite number")))
            }
        };
        pos("thickness_m", self.thickness_m)?;
        if !(self.damping_rate_per_s.is_finite() && self.damping_rate_per_s >= 0.0) {
            return Err(CoreError::Invalid(format!("damping_rate_per_s = {} must be finite and not negative", self.damping_rate_per_s)));
        }
        match self.time_step {
            TimeStep::FractionOfCritical(f) => {
                pos("dt_fraction", f)?;
            }
            TimeStep::Seconds(s) | TimeStep::Unchecked(s) => pos("dt_s", s)?,
        }
        if let Alpha::Fixed(a) = self.alpha {
            pos("alpha", a)?;
        }
        let st = &self.stop;
        if !(0.0 <= st.window_from && st.window_from < st.window_to && st.window_to <= st.stop_at && st.stop_at <= 1.0) {
            return Err(CoreError::Invalid(format!(
                "the velocity window {}..{} and stop line {} must satisfy 0 <= from < to <= stop <= 1",
                st.window_from, st.window_to, st.stop_at
            )));
        }
        if let Some(v) = st.arrest_window_s {
            pos("arrest_window_s", v)?;
        }
        if let Some(v) = st.max_time_s {
            pos("max_time_s", v)?;
        }
        pos("band_rows", st.band_rows)?;
        if let Some(v) = st.join_distance_m {
            pos("join_distance", v)?;
        }
        pos("ledger_bound", self.ledger_bound)?;
        Ok(())
    }
}
