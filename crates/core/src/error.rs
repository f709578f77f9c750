//! Typed errors of the solver. A run that goes numerically wrong is not an error: it returns a
//! result with status `unstable` and a diagnostic.

impl CoreError {
    /// Value `key` is refused for `reason`.
    pub fn bad(key: &str, reason: impl Into<String>) -> Self {
        CoreError::Bad { key: key.to_string(), reason: reason.into() }
    }
}

/// What can go wrong before or while setting up a run.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
pub enum CoreError {
    /// A parameter is out of its domain (the message names it).
    #[error("{0}")]
    Invalid(String),
    /// A named scene value is out of its domain.
    #[error("{key}: {reason}")]
    Bad {
        /// The scene's name for the value (the file key it comes from).
        key: String,
        /// Why.
        reason: String,
    },
    /// Node positions that would invert a cell or make a bond too short.
    #[error("the perturbed grid breaks the topology: {0}")]
    Topology(String),
    /// A time step above the stability limit.
    #[error("time step {dt_s:.4e} s is above the stability limit dt_crit = {dt_crit_s:.4e} s")]
    TimeStepTooLarge {
        /// Requested step, s.
        dt_s: f64,
        /// Estimated limit, s.
        dt_crit_s: f64,
    },
    /// The static pre-load did not converge.
    #[error("static equilibrium did not converge: {0}")]
    Static(String),
}
