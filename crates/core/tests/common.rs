//! Small lattices and seeded random states shared by the physics tests.
#![allow(dead_code)]

use brittle_core::system::System;
use brittle_core::*;
use rand::{RngExt, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

pub const B: f64 = 1e-4;

pub fn rng(seed: u64) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(seed)
}

pub fn uniform(r: &mut Xoshiro256PlusPlus, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * r.random::<f64>()
}

pub fn small_square(nx: usize, crack: usize) -> Lattice {
    let g = square_grid(nx, 0.305, 0.305 * 0.75, crack, true).unwrap();
    Lattice::from_grid(&g, 1, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap()
}

pub fn small_honeycomb(cells: usize, crack: usize, segments: u32) -> Lattice {
    let g = honeycomb_grid(cells, 0.305, 0.305 * 0.75, crack, 0.1).unwrap();
    Lattice::from_grid(&g, segments, B, 7900.0, MassRule::Cell, Alpha::Fixed(1e-3)).unwrap()
}

pub fn system(l: &Lattice) -> System {
    System::new(l, &Material::NILSSON_STEEL, B)
}

/// A strip scene on a small grid.
pub fn small_strip(kind: LatticeKind, n: usize, crack: usize, dt_fraction: f64, rate: f64) -> Scene {
    let grid = match kind {
        LatticeKind::Square => square_grid(n, 0.305, 0.23, crack, true).unwrap(),
        LatticeKind::Honeycomb => honeycomb_grid(n, 0.305, 0.23, crack, 0.1).unwrap(),
        LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => panic!("the strip of these tests is square or honeycomb"),
    };
    Scene {
        grid,
        wall_segments: 1,
        element: brittle_core::lattice::ElementSpec::default(),
        material: Material::NILSSON_STEEL,
        thickness_m: B,
        mass_rule: MassRule::Cell,
        alpha: Alpha::Fixed(1e-3),
        time_step: TimeStep::FractionOfCritical(dt_fraction),
        damping_rate_per_s: rate,
        stop: StopRules::default(),
        ledger_bound: 1e-3,
        energy_from: brittle_core::scene::EnergyFrom::Bulk,
        normalise_by: brittle_core::scene::SpeedScale::Bulk,
        keep_final_state: false,
        keep_history: false,
        log_breaks: false,
        break_instant: brittle_core::system::BreakInstant::Step,
    }
}
