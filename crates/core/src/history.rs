//! What a run leaves for pictures: the energy ledger against time, every break with its time
//! and place, and a hook for frames of the state.
//!
//! Sampling keeps at most [`MAX_SAMPLES`] ledger rows whatever the run's length: when full, every
//! other row is dropped and the stride doubles, so the series is deterministic and evenly
//! spaced. Frames go to a [`FrameSink`] the caller supplies; core copies nothing for a run
//! that asks for none.

use crate::ledger::Ledger;
use crate::system::System;

/// Most ledger rows kept.
pub const MAX_SAMPLES: usize = 1024;

/// The ledger's accounts against time, and the breaks.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// Sample times, s.
    pub t_s: Vec<f64>,
    /// Strain energy of intact bonds, J.
    pub strain_j: Vec<f64>,
    /// Kinetic energy, J.
    pub kinetic_j: Vec<f64>,
    /// Removed by damping so far, J.
    pub damped_j: Vec<f64>,
    /// Held by bonds when they broke, so far, J.
    pub broken_j: Vec<f64>,
    /// Work done by prescribed motion, so far, J.
    pub external_j: Vec<f64>,
    /// Every break: time, s.
    pub break_t_s: Vec<f64>,
    /// Every break: reference midpoint x, m.
    pub break_x_m: Vec<f64>,
    /// Every break: reference midpoint y, m.
    pub break_y_m: Vec<f64>,
    /// Every break: part of the crack cluster at the end.
    pub break_in_crack: Vec<bool>,
    #[serde(skip)]
    stride: u64,
}

impl History {
    /// An empty history sampling every step until it fills.
    pub fn new() -> Self {
        History { stride: 1, ..Default::default() }
    }

    /// Offer the ledger after step `step` at `t_s`.
    pub fn sample(&mut self, step: u64, t_s: f64, l: &Ledger) {
        if step % self.stride.max(1) != 0 {
            return;
        }
        if self.t_s.len() == MAX_SAMPLES {
            for v in [&mut self.t_s, &mut self.strain_j, &mut self.kinetic_j, &mut self.damped_j, &mut self.broken_j, &mut self.external_j] {
                let kept: Vec<f64> = v.iter().step_by(2).copied().collect();
                *v = kept;
            }
            self.stride = 2 * self.stride.max(1);
            if step % self.stride != 0 {
                return;
            }
        }
        self.t_s.push(t_s);
        self.strain_j.push(l.strain_j);
        self.kinetic_j.push(l.kinetic_j);
        self.damped_j.push(l.damped_j);
        self.broken_j.push(l.broken_j);
        self.external_j.push(l.external_j);
    }
}

/// One frame of a run as core sees it.
pub struct Frame<'a> {
    /// Frame number, from 0.
    pub index: usize,
    /// Time, s.
    pub t_s: f64,
    /// The state.
    pub system: &'a System,
    /// Ψ0 of the run, J/m³ (bonds carry Ψ/Ψ0 in frames).
    pub psi0: f64,
    /// Lattice bonds broken since the previous frame, with their break times (s).
    pub broken_since: &'a [(u32, f64)],
}

/// Where frames go; implemented outside core (files are not core's business).
pub trait FrameSink {
    /// Take one frame. An error stops asking for frames and is reported with the run.
    fn frame(&mut self, f: &Frame) -> Result<(), String>;
    /// Frame times wanted, s, ascending; a frame is taken at the first step at or after each.
    fn times_s(&self) -> &[f64];
}
