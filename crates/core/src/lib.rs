//! `brittle-core`: the particle–beam fracture solver of Persson & Isaksson (2015), corrected.
//!
//! An experiment goes in, its result comes out, through one pipeline ([`pipeline`]): the
//! Nilsson strip ([`strip`]: a [`Scene`] in, a [`RunResult`] out), the drop hammer
//! ([`hammer`]), the Kalthoff–Winkler impact ([`kalthoff`]) and any specimen described as data
//! ([`specimen`]: domain, holes, notches, pre-cracks, regions, supports, loads, strikers). Particles carry (u_x, u_y, φ); bonds are
//! geometrically nonlinear beams ([`bond`]); lattices are square or honeycomb grids
//! ([`lattice`]); the pre-load is solved statically ([`statics`]); dynamics is semi-implicit
//! Euler with a damping rate ([`integrator`], [`dynamics`]) at a step below the estimated
//! stability limit ([`stability`]); the crack is the connected cluster of broken bonds
//! ([`cluster`]), its front and velocity measured as it grows ([`measure`], [`crack`]) and
//! every run closes an energy ledger ([`ledger`]). What a lattice itself is — its elastic
//! constants and wave speeds, from static tests of a periodic cell — is [`properties`].
//!
//! This crate does no I/O and starts no threads: the step's tasks run on a [`pool::Pool`] the
//! caller hands in (rayon, in the ensemble crate), with the same bits for any pool.

pub mod bond;
pub mod breaks;
pub mod certify;
pub mod cluster;
pub mod crack;
pub mod dynamics;
pub mod effects;
pub mod error;
pub mod hammer;
pub mod history;
pub mod integrator;
pub mod kalthoff;
pub mod kernel;
pub mod lattice;
pub mod ledger;
pub mod material;
pub mod measure;
pub mod pipeline;
pub mod pool;
pub mod properties;
pub mod release;
pub mod result;
pub mod roughness;
pub mod scene;
pub mod specimen;
pub mod stability;
pub mod statics;
pub mod strip;
pub mod striker;
pub mod system;
pub mod tangent;
pub mod tiles;
pub mod toughness;

pub use error::CoreError;
pub use lattice::{honeycomb::honeycomb_grid, square::square_grid, Alpha, Grid, Lattice, LatticeKind, MassRule};
pub use material::Material;
pub use result::{RunResult, Status};
pub use scene::{Scene, StopRules, TimeStep};
pub use strip::{run_strip, run_strip_in, run_strip_memo, run_strip_with};
