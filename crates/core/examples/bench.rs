//! `just bench`: throughput of the step loop (bond-steps per second, fracture and damping on)
//! on the full strip grids, and runs per minute of whole runs. Medians of repeated runs.

use brittle_core::dynamics::{simulate, Control, StepConfig};
use brittle_core::effects::Effects;
use brittle_core::strip::{build_lattice, critical_time_step};
use brittle_core::system::System;
use brittle_core::*;
use std::time::Instant;

fn scene(kind: LatticeKind, crack: usize) -> Scene {
    let grid = match kind {
        LatticeKind::Square => square_grid(200, 0.305, 0.23, crack, true).unwrap(),
        LatticeKind::Honeycomb => honeycomb_grid(46, 0.305, 0.23, crack, 0.1).unwrap(),
    };
    Scene {
        grid,
        wall_segments: 1,
        material: Material::NILSSON_STEEL,
        thickness_m: 1e-4,
        mass_rule: MassRule::Cell,
        alpha: Alpha::Fixed(1e-3),
        time_step: TimeStep::FractionOfCritical(0.5),
        damping_rate_per_s: 3e5,
        stop: StopRules::default(),
        ledger_bound: 1e-3,
        keep_final_state: false,
        keep_history: false,
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn step_loop(name: &str, kind: LatticeKind, steps: u64, reps: usize) {
    let sc = scene(kind, 2);
    let lat = build_lattice(&sc, &sc.grid).unwrap();
    let dt = 0.5 * critical_time_step(&sc, &lat);
    let mut base = System::new(&lat, &sc.material, sc.thickness_m);
    let h = 0.5 * lat.height_m;
    for p in 0..base.particles() {
        base.uy[p] = 1e-4 * (lat.y[p] - lat.crack_y_m) / h;
        if lat.clamped_top[p] || lat.clamped_bottom[p] {
            base.prescribe(p);
        }
    }
    // Fracture on with a threshold no bond reaches: the test runs every step at full cost.
    for k in 0..base.bonds() {
        base.bphi_crit[k] = 1e9;
    }
    let cfg = StepConfig { dt_s: dt, effects: Effects { fracture: true, damping_rate_per_s: 3e5 }, max_steps: steps, ledger_bound: 1.0 };
    let mut rates = Vec::new();
    for _ in 0..reps {
        let mut s = base.clone();
        let t = Instant::now();
        let out = simulate(&mut s, &cfg, &mut [], &mut |_| Control::Continue);
        let el = t.elapsed().as_secs_f64();
        assert!(out.unstable.is_none());
        rates.push(out.steps as f64 * s.bonds() as f64 / el);
    }
    println!("{name} ({} particles, {} bonds) bond-steps/s = {:.3e} (median of {reps} runs of {steps} steps)", lat.particles(), lat.bonds(), median(rates));
}

fn runs_per_minute(name: &str, kind: LatticeKind, crack: usize, reps: usize) {
    let sc = scene(kind, crack);
    let mut t = Vec::new();
    let mut last = None;
    for _ in 0..reps {
        let r = run_strip(&sc).unwrap();
        t.push(r.wall_s);
        last = Some(r);
    }
    let r = last.unwrap();
    println!(
        "{name} runs/min = {:.1} (median of {reps} whole runs: static pre-load, dt_crit, {} steps, status {})",
        60.0 / median(t),
        r.steps,
        r.status.name()
    );
}

fn main() {
    step_loop("strip-square-200x152", LatticeKind::Square, 400, 7);
    step_loop("strip-honeycomb-46", LatticeKind::Honeycomb, 4000, 7);
    runs_per_minute("run-square-a0=2", LatticeKind::Square, 2, 3);
    runs_per_minute("run-honeycomb-5cells", LatticeKind::Honeycomb, 5, 5);
}
