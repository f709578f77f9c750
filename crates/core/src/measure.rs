//! The crack measurement's modelling constants, shared by every crack a specimen measures
//! (the strip's among them): when a front has stopped (the arrest window's base and its
//! growth with the crack's pace), when two crack paths are branches, and the cell pitch along
//! the crack that the break statistics and the energy samples count in.

use crate::lattice::{Lattice, LatticeKind};

/// The arrest window's base is at least this many transits of the height 2h at c2.
pub const ARREST_TRANSITS: f64 = 2.0;
/// ... and at least this many slowest relaxation times of the damped lattice: a creeping crack
/// breaks its next bond while the lattice relaxes; after a few relaxation times nothing moves.
pub const ARREST_RELAXATIONS: f64 = 3.0;
/// The window is at least this many times the longest gap between front advances so far.
pub const ARREST_PACE_FACTOR: f64 = 3.0;
/// Crack bonds further apart across the line than this many row pitches are separate paths.
pub const BRANCH_GAP_ROWS: f64 = 2.0;

/// The pitch of cells along the crack line: l0 on the square grid, √3·L on the honeycomb, m.
pub fn cell_pitch_m(lat: &Lattice) -> f64 {
    match lat.kind {
        LatticeKind::Square | LatticeKind::Triangular => lat.spacing_m,
        LatticeKind::Honeycomb | LatticeKind::Voronoi => 3f64.sqrt() * lat.spacing_m,
        // A network's beams: its median length.
        LatticeKind::File => lat.spacing_m,
    }
}

/// The strip's arrest window: the longer of [`ARREST_TRANSITS`] transits of the height at c2
/// and [`ARREST_RELAXATIONS`] times the slowest relaxation time (when it is finite), s.
pub fn relaxed_arrest_window_s(height_m: f64, c2_m_s: f64, relaxation_s: f64) -> f64 {
    let transit = ARREST_TRANSITS * height_m / c2_m_s;
    let relax = if relaxation_s.is_finite() { ARREST_RELAXATIONS * relaxation_s } else { 0.0 };
    transit.max(relax)
}
