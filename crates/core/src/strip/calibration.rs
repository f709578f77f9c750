//! The Nilsson strip a plate or specimen of another experiment calibrates Ψ0 on: the same
//! lattice, spacing, walls and material, regular, at its critical load, so it breaks at the K_c
//! the strip studies use.

use crate::error::CoreError;
use crate::lattice::{honeycomb::honeycomb_grid, square::square_grid, Alpha, LatticeKind, MassRule};
use crate::material::Material;
use crate::scene::{Scene, StopRules, TimeStep};

/// Particles across the calibration strip's width (square grid): the paper's 200.
pub const CALIBRATION_NX_SQUARE: usize = 200;
/// Cells across the calibration strip's width (honeycomb): the shipped honeycomb strip's 46.
pub const CALIBRATION_NX_HONEYCOMB: usize = 46;
/// The calibration strip's height over its width: the paper's 0.23 m / 0.305 m.
pub const CALIBRATION_ASPECT: f64 = 0.23 / 0.305;
/// The calibration strip's pre-crack: 2 spacings (square), 5 cells (honeycomb), the scene-file defaults.
pub const CALIBRATION_CRACK_SQUARE: usize = 2;
/// See [`CALIBRATION_CRACK_SQUARE`].
pub const CALIBRATION_CRACK_HONEYCOMB: usize = 5;
/// The Nilsson strip of a lattice kind, spacing `d` (l0 or L) and wall width whose critical
/// state sets Ψ0 for a plate or specimen of that lattice: regular, [`CALIBRATION_NX_SQUARE`] or
/// [`CALIBRATION_NX_HONEYCOMB`] across, [`CALIBRATION_ASPECT`] high.
#[allow(clippy::too_many_arguments)]
pub fn calibration_strip_of(kind: LatticeKind, d: f64, width_over_l: f64, wall_segments: u32, material: Material, thickness_m: f64, mass_rule: MassRule, alpha: Alpha, time_step: TimeStep, damping_rate_per_s: f64, ledger_bound: f64) -> Result<Scene, CoreError> {
    let grid = match kind {
        LatticeKind::Square => {
            let w = (CALIBRATION_NX_SQUARE - 1) as f64 * d;
            square_grid(CALIBRATION_NX_SQUARE, w, CALIBRATION_ASPECT * w, CALIBRATION_CRACK_SQUARE, true)?
        }
        // The triangular strip of the square's size, its pre-crack as long (two diagonals a
        // spacing).
        LatticeKind::Triangular => {
            let w = (CALIBRATION_NX_SQUARE - 1) as f64 * d;
            crate::lattice::triangular::triangular_strip(CALIBRATION_NX_SQUARE, w, CALIBRATION_ASPECT * w, 2 * CALIBRATION_CRACK_SQUARE)?
        }
        // A Voronoi foam calibrates on the regular honeycomb of its cell density and walls.
        LatticeKind::File => return Err(CoreError::bad("fracture.psi0_from", "a network read from a file has no regular strip to calibrate Ψ0 on: give psi0_from = \"value\" with psi0_j_m3, or psi0_from = \"preload\" or \"static-load\"")),
        LatticeKind::Honeycomb | LatticeKind::Voronoi => {
            let w = CALIBRATION_NX_HONEYCOMB as f64 * 3f64.sqrt() * d;
            honeycomb_grid(CALIBRATION_NX_HONEYCOMB, w, CALIBRATION_ASPECT * w, CALIBRATION_CRACK_HONEYCOMB, width_over_l)?
        }
    };
    Ok(Scene {
        grid,
        wall_segments,
        element: crate::lattice::ElementSpec::default(),
        material,
        thickness_m,
        mass_rule,
        alpha,
        time_step,
        damping_rate_per_s,
        stop: StopRules::default(),
        ledger_bound,
        energy_from: crate::scene::EnergyFrom::Bulk,
        normalise_by: crate::scene::SpeedScale::Bulk,
        keep_final_state: false,
        keep_history: false,
        log_breaks: false,
        break_instant: crate::system::BreakInstant::Step,
    })
}

