//! Effects a scene may call for, composed per run.
//!
//! Fracture and damping are compile-time switches of the hot loop (see [`crate::integrator`]);
//! clamped particles are prescribed through a zero inverse mass. Anything else — such as the
//! drop hammer of [`crate::striker`] — implements [`Effect`] and is called once per step,
//! never per bond, so adding one touches nothing else and a scene without it pays nothing.

use crate::system::System;

/// The effects of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Effects {
    /// Bonds break when Ψ ≥ Ψ0.
    pub fracture: bool,
    /// Velocity damping rate r, 1/s (0 for none).
    pub damping_rate_per_s: f64,
}

/// A per-step hook that acts on the whole system (e.g. prescribed motion driven by a reaction).
pub trait Effect: Send {
    /// Short name, for diagnostics.
    fn name(&self) -> &'static str;
    /// Called after the forces of step n are known and before the particles move.
    fn before_integrate(&mut self, _s: &mut System, _t_s: f64, _dt_s: f64) {}
    /// Called after the particles moved in step n.
    fn after_integrate(&mut self, _s: &mut System, _t_s: f64, _dt_s: f64) {}
    /// Work done on the lattice so far, J.
    fn external_work_j(&self) -> f64 {
        0.0
    }
}
