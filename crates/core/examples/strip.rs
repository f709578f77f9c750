//! Run one full-size strip from the command line: `cargo run --release --example strip -- KIND N DTF RATE`.
use brittle_core::*;
fn main() {
    let a: Vec<String> = std::env::args().collect();
    let kind = a.get(1).map(|s| s.as_str()).unwrap_or("square");
    let n: usize = a.get(2).and_then(|s| s.parse().ok()).unwrap_or(2);
    let dtf: f64 = a.get(3).and_then(|s| s.parse().ok()).unwrap_or(0.5);
    let rate: f64 = a.get(4).and_then(|s| s.parse().ok()).unwrap_or(3e5);
    let nx: usize = a.get(5).and_then(|s| s.parse().ok()).unwrap_or(if kind == "square" { 200 } else { 46 });
    let grid = if kind == "square" { square_grid(nx, 0.305, 0.23, n, true).unwrap() } else { honeycomb_grid(nx, 0.305, 0.23, n, 0.1).unwrap() };
    let scene = Scene {
        grid,
        wall_segments: 1,
        material: Material::NILSSON_STEEL,
        thickness_m: 1e-4,
        mass_rule: MassRule::Cell,
        alpha: Alpha::Fixed(1e-3),
        time_step: TimeStep::FractionOfCritical(dtf),
        damping_rate_per_s: rate,
        stop: StopRules::default(),
        ledger_bound: 0.05,
        keep_final_state: false,
    };
    let t = std::time::Instant::now();
    let r = run_strip(&scene).unwrap();
    let el = t.elapsed().as_secs_f64();
    println!("status={:?} v/c2={:?} r2={:?} steps={} dt={:.3e} dtcrit={:.3e} broken={} branch={} off={} closure={:.2e} max={:.2e} static_it={} res={:.1e} psi0/far={:.2} g/g0={:.3} run={:.3} wall={:.2}s bond-steps/s={:.3e}",
        r.status, r.v_over_c2, r.fit_r2, r.steps, r.dt_s, r.dt_crit_s, r.broken_bonds, r.branch_broken, r.off_crack_broken, r.ledger_closure, r.max_ledger_closure, r.static_iterations, r.static_residual, r.psi0_over_psi_far, r.gamma_f_over_gamma_0, r.run_distance_m, el, r.steps as f64 * r.bonds as f64 / el);
    println!("ledger {:?}", r.ledger);
}
