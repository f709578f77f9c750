//! A lattice's own elastic constants and long-wave speeds, measured by static tests of a
//! periodic cell of it.
//!
//! The strip, the hammer and the plate quote speeds against the *bulk* c2 and energies from
//! the bulk formulas; what the lattice itself does is measured here. A periodic cell
//! ([`cell::PeriodicCell`]) — a whole number of the lattice's repeat units, or a perturbed
//! supercell — is given a macroscopic displacement gradient H; its nodes relax
//! (periodic fluctuations, rotations free or held), and the energy per unit area is the
//! quadratic form ½ H:A:H ([`homogenize`]). From A come the engineering constants (E1, E2,
//! ν12, ν21, G12, per unit out-of-plane thickness) and, with the lattice's mass per area, the
//! longitudinal and shear wave speeds along both axes. A periodic cell has no edges, so a
//! regular lattice's constants are exact for any number of repeat units (no boundary layer:
//! a window with prescribed edges would stiffen a bending-dominated honeycomb by its
//! stretch-dominated boundary cells); a perturbed lattice's converge with the cell's size.
//! [`closed_form`] has the analytic values the tests check against.

pub mod cell;
pub mod closed_form;
pub mod homogenize;

pub use cell::{honeycomb_cell, square_cell, triangular_cell, PeriodicCell, PeriodicWall};
pub use homogenize::{gradient_stiffness, gradient_stiffness_with, Constants, Rotations, WaveSpeeds};
