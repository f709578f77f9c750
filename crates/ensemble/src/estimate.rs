//! A rough wall-time estimate of a plan before anything runs, from the measured cost per
//! bond-step of the step loop and a guess at each run's simulated time.
//!
//! The guess: the front crosses 75 % of the ligament at a quarter of c2, plus the transits of
//! the height the arrest rule waits (one before the certified rule's first check, two for the
//! relaxation window). Slow or arrested cracks can take several times longer;
//! the figure is for planning, and says so.

use crate::study::Plan;
use crate::EnsembleError;
use brittle_core::LatticeKind;

/// Bond-steps per second of one core, as `just bench` measures on the strip (fracture and
/// damping on): the figure the estimate divides by.
pub const BOND_STEPS_PER_S: f64 = 1.0e8;
/// Assumed front speed for the estimate, in units of c2.
pub const ASSUMED_SPEED_OVER_C2: f64 = 0.25;

/// Estimated wall seconds of `plan` on `threads` cores.
pub fn plan_seconds(plan: &Plan, path: &str, threads: usize) -> Result<f64, EnsembleError> {
    let study = &plan.study;
    let mut total = 0.0;
    let mut cache: std::collections::HashMap<(usize, u64), f64> = std::collections::HashMap::new();
    for run in &plan.runs {
        let key = (run.sweep, run.crack.to_bits());
        if let Some(&s) = cache.get(&key) {
            total += s;
            continue;
        }
        let keys = study.scene_at(&plan.sweep, run.sweep, 0.0, run.crack, path)?;
        let s = run_seconds(&keys, path)?;
        cache.insert(key, s);
        total += s;
    }
    Ok(total / threads.max(1) as f64)
}

/// The estimate's Δt, s: the policy's fraction of the interior stability limit of the grid
/// (l0/c_long on a square grid, √2·L/c_long over the beams per wall on a honeycomb).
fn estimated_dt_s(g: &brittle_core::Grid, segments: u32, m: &brittle_core::Material, policy: brittle_core::TimeStep) -> f64 {
    let c_long = ((m.e_pa + m.g_pa()) / m.rho_kg_m3).sqrt();
    let dt_crit = match g.kind {
        LatticeKind::Square | LatticeKind::Triangular => g.spacing_m / c_long,
        LatticeKind::Honeycomb => 2f64.sqrt() * g.spacing_m / c_long / segments as f64,
        // A foam's shortest walls are the merge floor's.
        // A network's shortest beam.
        LatticeKind::File => {
            let shortest = g.walls.iter().map(|w| (g.x[w.j as usize] - g.x[w.i as usize]).hypot(g.y[w.j as usize] - g.y[w.i as usize])).fold(f64::INFINITY, f64::min);
            2f64.sqrt() * shortest / c_long / segments as f64
        }
        LatticeKind::Voronoi => 2f64.sqrt() * brittle_core::lattice::voronoi::DEFAULT_MERGE_BELOW * g.spacing_m / c_long / segments as f64,
    };
    match policy {
        brittle_core::TimeStep::FractionOfCritical(f) => f * dt_crit,
        brittle_core::TimeStep::Seconds(s) | brittle_core::TimeStep::Unchecked(s) => s,
    }
}

/// Estimated wall seconds of one run of `keys` on one core.
pub fn run_seconds(keys: &crate::scene_file::SceneKeys, path: &str) -> Result<f64, EnsembleError> {
    let b = keys.build(path, None)?;
    let sc = &b.scene;
    let g = &sc.grid;
    let bonds = g.walls.len() as f64 * sc.wall_segments as f64;
    let dt = estimated_dt_s(g, sc.wall_segments, &sc.material, sc.time_step);
    let c2 = sc.material.c2_m_s();
    let t = 0.75 * (g.width_m - g.tip0_x_m) / (ASSUMED_SPEED_OVER_C2 * c2) + arrest_transits(sc) * g.height_m / c2;
    Ok(bonds * (t / dt) / BOND_STEPS_PER_S)
}

/// The transits of the height an arrested run waits after its front stops: the certified rule
/// checks after [`brittle_core::specimen::run::certify_after_s`]; the relaxation rule
/// waits at least two (more where three relaxation times are longer, which the estimate does not
/// know before the lattice is built).
fn arrest_transits(sc: &brittle_core::Scene) -> f64 {
    use brittle_core::specimen::model::ArrestRule;
    let rule = sc.stop.arrested_after.unwrap_or(brittle_core::scene::strip_arrest(sc.damping_rate_per_s));
    match (sc.stop.arrest_window_s, rule) {
        (None, ArrestRule::Certified) => {
            let wait_s = brittle_core::specimen::run::certify_after_s(sc.grid.height_m, sc.material.c2_m_s(), sc.damping_rate_per_s);
            (wait_s * sc.material.c2_m_s() / sc.grid.height_m).min(2.0)
        }
        _ => 2.0,
    }
}

/// Estimated wall seconds of one hammer run on one core, up to its time limit (it stops earlier
/// when the crack crosses `stop_at` of the ligament): the beam grid's bonds times its steps.
pub fn hammer_seconds(s: &brittle_core::hammer::HammerScene) -> f64 {
    let l0 = s.length_m / (s.nx.max(2) - 1) as f64;
    let rows = (s.height_m / l0).round() + 1.0;
    let bonds = 2.0 * s.nx as f64 * rows;
    let m = s.material;
    let c_long = ((m.e_pa + m.g_pa()) / m.rho_kg_m3).sqrt();
    let dt = match s.time_step {
        brittle_core::TimeStep::FractionOfCritical(f) => f * l0 / c_long,
        brittle_core::TimeStep::Seconds(x) | brittle_core::TimeStep::Unchecked(x) => x,
    };
    bonds * (s.max_time_s / dt) / BOND_STEPS_PER_S
}

/// Estimated wall seconds of one Kalthoff–Winkler plate on one core: its bonds times the steps
/// of its fixed simulated time.
pub fn kalthoff_seconds(s: &brittle_core::kalthoff::KalthoffScene) -> f64 {
    let bonds = s.grid.walls.len() as f64 * s.wall_segments as f64;
    bonds * (s.max_time_s / estimated_dt_s(&s.grid, s.wall_segments, &s.material, s.time_step)) / BOND_STEPS_PER_S
}
