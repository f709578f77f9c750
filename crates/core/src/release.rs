//! The energy release rate along the front, G(v): the energy the lattice released (damped plus
//! broken, less the external work) per unit of new crack surface, as a running estimate over a
//! stated stretch of front advance, against the front's mean velocity over the same stretch.
//!
//! The ledger is sampled each time the front has advanced [`SAMPLE_CELLS`] cell pitches past
//! the last sample; a point of the running estimate is the balance between a sample and the
//! first later one at least [`RUNNING_WINDOW_CELLS`] pitches further on. Energy differences
//! telescope, so the length-weighted mean of the points that tile a stretch is the balance over
//! the whole stretch (G over the velocity window, the run's steady-state figure). A front that
//! jumps (a branch joining the main crack) makes one stretch longer than the window; its point
//! is still a balance, over a longer stretch.

use serde::{Deserialize, Serialize};

use crate::ledger::Ledger;

/// The ledger is sampled every this many cell pitches of front advance.
pub const SAMPLE_CELLS: f64 = 1.0;
/// A running point balances the energy over at least this many cell pitches of advance: long
/// enough that the energy in transit between the front and the lattice behind it (one cell's
/// worth moves back and forth as a bond loads and breaks) is a small part of the balance.
pub const RUNNING_WINDOW_CELLS: f64 = 10.0;

/// What the balance counts as released so far: damped plus broken, J. The energy equation
/// W = ΔU + ΔK + D + B makes G = d(D + B)/dA whatever the loading; with fixed grips (W = 0, the
/// strip) it is the drop of the stored energy −d(U + K)/dA. Damping acts everywhere, so what the
/// damper takes far from the crack (a striker's waves) is counted too.
pub fn released_j(l: &Ledger) -> f64 {
    l.damped_j + l.broken_j
}

/// One point of the running G(v).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ReleasePoint {
    /// Midpoint of the stretch of front advance, m (along the crack).
    pub front_m: f64,
    /// The front's mean velocity over the stretch, m/s.
    pub v_m_s: f64,
    /// The energy released per unit of new crack surface over the stretch, J/m².
    pub g_j_m2: f64,
}

/// The ledger's released energy sampled along the front.
#[derive(Clone, Debug, Default)]
pub struct ReleaseSampler {
    every_m: f64,
    next_m: f64,
    /// (time s, front m, released J) at each sample.
    pub samples: Vec<(f64, f64, f64)>,
    window: Option<(f64, f64)>,
    /// (front, released) at the first observation with the front past the window's start and
    /// its end.
    at_window: [Option<(f64, f64)>; 2],
}

impl ReleaseSampler {
    /// Sample from the front at `start_m` on, every `every_m` of advance, and at the first
    /// observations past the ends of `window` (from, to along the crack, m).
    pub fn new(start_m: f64, every_m: f64, window: Option<(f64, f64)>) -> Self {
        ReleaseSampler { every_m, next_m: start_m, samples: Vec::new(), window, at_window: [None; 2] }
    }

    /// After a step at `t_s` with the front at `front_m` and `released_j` released so far.
    pub fn observe(&mut self, t_s: f64, front_m: f64, released_j: f64) {
        if front_m >= self.next_m {
            self.samples.push((t_s, front_m, released_j));
            self.next_m = front_m + self.every_m;
        }
        if let Some((lo, hi)) = self.window {
            for (k, line) in [lo, hi].into_iter().enumerate() {
                if self.at_window[k].is_none() && front_m >= line {
                    self.at_window[k] = Some((front_m, released_j));
                }
            }
        }
    }

    /// G over the window, J/m²: the balance between the first observations past its ends.
    pub fn window_g_j_m2(&self, thickness_m: f64) -> Option<f64> {
        let ((a0, e0), (a1, e1)) = (self.at_window[0]?, self.at_window[1]?);
        (a1 > a0).then(|| (e1 - e0) / (2.0 * thickness_m * (a1 - a0)))
    }

    /// The running G(v) over stretches of at least `window_m`, on a specimen `thickness_m`
    /// thick (two surfaces per unit of crack area, as γf counts them).
    pub fn running(&self, window_m: f64, thickness_m: f64) -> Vec<ReleasePoint> {
        let s = &self.samples;
        let mut out = Vec::new();
        let mut j = 0;
        for i in 0..s.len() {
            j = j.max(i + 1);
            while j < s.len() && s[j].1 - s[i].1 < window_m {
                j += 1;
            }
            if j == s.len() {
                break;
            }
            let (da, dt) = (s[j].1 - s[i].1, s[j].0 - s[i].0);
            if dt > 0.0 {
                out.push(ReleasePoint { front_m: 0.5 * (s[i].1 + s[j].1), v_m_s: da / dt, g_j_m2: (s[j].2 - s[i].2) / (2.0 * thickness_m * da) });
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A front at constant speed releasing a constant G per unit surface gives back that G and
    /// speed at every point, to rounding; a front that pauses and resumes keeps the right G and
    /// a lower mean speed over the stretch with the pause.
    #[test]
    fn a_steady_front_gives_back_its_g_and_speed() {
        let (b, g, v) = (0.002, 3.5, 1200.0);
        let mut s = ReleaseSampler::new(0.0, 1e-4, Some((2e-3, 6e-3)));
        for k in 0..20_000 {
            let t = k as f64 * 1e-9;
            let a = if t < 1e-5 { v * t } else if t < 1.2e-5 { v * 1e-5 } else { v * (t - 2e-6) };
            s.observe(t, a, 2.0 * b * g * a);
        }
        assert!((s.window_g_j_m2(b).unwrap() / g - 1.0).abs() < 1e-12);
        let pts = s.running(1e-3, b);
        assert!(pts.len() > 100, "{}", pts.len());
        for p in &pts {
            assert!((p.g_j_m2 / g - 1.0).abs() < 1e-12, "{p:?}");
            let crosses_pause = (p.front_m - v * 1e-5).abs() < 0.6e-3;
            if !crosses_pause {
                // Both ends of a stretch on the straight part: exact but for rounding.
                assert!((p.v_m_s / v - 1.0).abs() < 1e-12, "{p:?}");
            } else {
                assert!(p.v_m_s < v, "{p:?}");
            }
        }
    }
}
