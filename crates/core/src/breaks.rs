//! The break log and its bursts: every beam that broke, when and where, how far past its
//! threshold and with what energy; and the run's breaks grouped into bursts separated by
//! pauses, the events that random-fuse and beam-lattice studies of disordered solids count
//! (avalanche sizes and waiting times) and that the paper describes for the drop hammer
//! (bursts separated by arrests).
//!
//! The burst rule is a velocity threshold on the succession of breaks, not a multiple of the
//! run's mean interval: a break joins the current burst when it follows the previous one
//! within the time a crack at [`BURST_SPEED_FRACTION`]·c2 takes to cross one cell pitch. A
//! mean-interval rule would depend on the pauses it is meant to find (a run with long arrests
//! has a long mean interval and merges its bursts); the velocity rule is the scale the crack
//! itself moves on, the same as the hammer's crack history uses for its front.

use serde::{Deserialize, Serialize};

/// A burst goes on while breaks follow each other faster than a crack at this fraction of c2
/// crosses a cell pitch.
pub const BURST_SPEED_FRACTION: f64 = 0.1;

/// One broken beam.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakEvent {
    /// When, s.
    pub t_s: f64,
    /// Lattice bond index.
    pub bond: u32,
    /// Its reference midpoint, m.
    pub x_m: f64,
    /// See `x_m`.
    pub y_m: f64,
    /// Ψ/Ψ0 when it broke (≥ 1: how far past its threshold the step carried it).
    pub psi_over_psi0: f64,
    /// Its strain energy when it broke, J (the ledger books it with half the beam's work over
    /// the last step).
    pub energy_j: f64,
}

/// One burst of breaks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Burst {
    /// First break, s.
    pub start_s: f64,
    /// Last break minus first, s.
    pub duration_s: f64,
    /// Breaks in it.
    pub breaks: u32,
    /// The largest distance between two of its breaks, m.
    pub extent_m: f64,
    /// Σ energy of its breaks, J.
    pub energy_j: f64,
    /// extent / duration, m/s (none for a single instant).
    pub mean_velocity_m_s: Option<f64>,
    /// From its last break to the next burst's first, s (none for the last burst).
    pub wait_s: Option<f64>,
}

/// The pause that ends a burst: a cell pitch at [`BURST_SPEED_FRACTION`]·c2, s.
pub fn burst_pause_s(pitch_m: f64, c2_m_s: f64) -> f64 {
    pitch_m / (BURST_SPEED_FRACTION * c2_m_s)
}

/// `events` (in time order) grouped into bursts: a gap longer than `pause_s` starts a new one.
pub fn bursts(events: &[BreakEvent], pause_s: f64) -> Vec<Burst> {
    let mut out: Vec<Burst> = Vec::new();
    let mut start = 0;
    for k in 1..=events.len() {
        if k == events.len() || events[k].t_s - events[k - 1].t_s > pause_s {
            if k > start {
                out.push(burst_of(&events[start..k]));
            }
            start = k;
        }
    }
    for k in 1..out.len() {
        let next = out[k].start_s;
        let prev = &mut out[k - 1];
        prev.wait_s = Some(next - (prev.start_s + prev.duration_s));
    }
    out
}

fn burst_of(ev: &[BreakEvent]) -> Burst {
    let mut extent: f64 = 0.0;
    for (i, a) in ev.iter().enumerate() {
        for b in &ev[i + 1..] {
            extent = extent.max((a.x_m - b.x_m).hypot(a.y_m - b.y_m));
        }
    }
    let duration = ev[ev.len() - 1].t_s - ev[0].t_s;
    Burst {
        start_s: ev[0].t_s,
        duration_s: duration,
        breaks: ev.len() as u32,
        extent_m: extent,
        energy_j: ev.iter().map(|e| e.energy_j).sum(),
        mean_velocity_m_s: (duration > 0.0).then(|| extent / duration),
        wait_s: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t_s: f64, x_m: f64) -> BreakEvent {
        BreakEvent { t_s, bond: 0, x_m, y_m: 0.0, psi_over_psi0: 1.0, energy_j: 1e-3 }
    }

    /// Three planted bursts — 5 breaks a microsecond apart moving 1 mm each, a lone break, 4
    /// more — separated by pauses of 50 and 80 µs against a pause threshold of 10 µs: found
    /// as planted, with their sizes, extents, energies, speeds and waits exactly.
    #[test]
    fn planted_bursts_are_found_with_their_sizes_extents_and_waits() {
        let mut ev: Vec<BreakEvent> = (0..5).map(|k| at(k as f64 * 1e-6, k as f64 * 1e-3)).collect();
        ev.push(at(54e-6, 10e-3));
        ev.extend((0..4).map(|k| at(134e-6 + k as f64 * 2e-6, 20e-3 + k as f64 * 1e-3)));
        let b = bursts(&ev, 10e-6);
        assert_eq!(b.iter().map(|b| b.breaks).collect::<Vec<_>>(), [5, 1, 4]);
        assert!((b[0].extent_m - 4e-3).abs() < 1e-15 && (b[0].duration_s - 4e-6).abs() < 1e-18);
        assert!((b[0].mean_velocity_m_s.unwrap() - 1000.0).abs() < 1e-9);
        assert!((b[0].energy_j - 5e-3).abs() < 1e-15);
        assert_eq!(b[1].mean_velocity_m_s, None, "a single break has no speed");
        assert!((b[0].wait_s.unwrap() - 50e-6).abs() < 1e-18 && (b[1].wait_s.unwrap() - 80e-6).abs() < 1e-18);
        assert_eq!(b[2].wait_s, None);
        assert!(bursts(&[], 1.0).is_empty());
    }
}
