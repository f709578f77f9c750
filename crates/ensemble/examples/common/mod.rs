//! The strip the examples time: the paper's specimen (0.305 m × 0.23 m, Nilsson's steel), the
//! paper's α and damping, Δt = 0.5·Δt_crit.

use brittle_core::*;

/// The strip on a square grid of `nx` particles or a honeycomb of `nx` cells, pre-crack of
/// `crack` spacings or cells.
pub fn strip_scene(kind: LatticeKind, nx: usize, crack: usize) -> Scene {
    let grid = match kind {
        LatticeKind::Square => square_grid(nx, 0.305, 0.23, crack, true).unwrap(),
        LatticeKind::Honeycomb => honeycomb_grid(nx, 0.305, 0.23, crack, 0.1).unwrap(),
        LatticeKind::Voronoi | LatticeKind::Triangular | LatticeKind::File => panic!("the benches' built-in strip is square or honeycomb"),
    };
    Scene {
        grid,
        wall_segments: 1,
        element: brittle_core::lattice::ElementSpec::default(),
        material: Material::NILSSON_STEEL,
        thickness_m: 1e-4,
        mass_rule: MassRule::Cell,
        alpha: Alpha::Fixed(1e-3),
        time_step: TimeStep::FractionOfCritical(0.5),
        damping_rate_per_s: 3e5,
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
