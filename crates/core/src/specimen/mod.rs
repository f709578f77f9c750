//! Specimens as data: a lattice over a domain with holes, notches and pre-cracks, named
//! regions, supports, loads u(t), strikers, initial velocities, how bonds break, what is
//! measured and when the run stops — read from a file by the ensemble crate, checked key by
//! key here, and run as one [`crate::pipeline::Experiment`] on the shared pipeline.
//!
//! The model ([`model`]) is the file's shape, so the file layer adds no second set of checks;
//! [`build`] turns it into a lattice with the built-in generators and `geo` geometry
//! ([`geometry`], [`regions`]), [`checks`] refuses what cannot run, [`boundary`] holds the
//! per-step effects, and [`run`] is the experiment and its [`SpecimenResult`]. The
//! special physics of the built-in experiments enters as named pieces the file switches on:
//! Ψ0 from a calibration strip (`psi0_from = "strip"`), the striker slowed by the reaction,
//! a notch line snapped to a row of walls (`snap_to_walls`).

pub mod boundary;
pub mod build;
pub mod checks;
pub mod disorder;
pub mod geometry;
pub mod griffith;
pub mod guess;
pub mod model;
pub mod regions;
pub mod run;

pub use build::{build, on_grid, voronoi_spec, with_grid, Built, BuiltPreCrack};
pub use model::SpecimenDef;
pub use run::{run_specimen, PreloadReport, run_specimen_pictured, run_specimen_with, SpecimenResult};
