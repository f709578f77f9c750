//! `just scaling`: cost of one whole square-strip run against grid size (nx = 50 … 800
//! spacings across, the pre-crack a fixed 12 mm), with its peak memory, the static pre-load's
//! share and the fitted exponent of cost against nx. One thread; sizes ascending, so the
//! process's peak resident size after each run is that run's peak.

use brittle_core::statics::solve_static;
use brittle_core::strip::{build_lattice, STATIC_TOL};
use brittle_core::system::System;
use brittle_core::*;
use std::time::Instant;

mod common;

brittle_ensemble::huge_page_allocator!();

fn scene(nx: usize) -> Scene {
    common::strip_scene(LatticeKind::Square, nx, nx / 25)
}

/// Peak resident set of this process so far, MB (Linux `VmHWM`).
fn peak_mb() -> f64 {
    let s = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    s.lines().find(|l| l.starts_with("VmHWM:")).and_then(|l| l.split_whitespace().nth(1)).and_then(|v| v.parse::<f64>().ok()).map_or(f64::NAN, |kb| kb / 1024.0)
}

/// Seconds of one static pre-load of the strip at its critical clamp displacement.
fn static_seconds(sc: &Scene, v0_m: f64) -> f64 {
    let lat = build_lattice(sc, &sc.grid).unwrap();
    let mut s = System::new(&lat, &sc.material, sc.thickness_m);
    for p in 0..s.particles() {
        if lat.top_edge[p] || lat.bottom_edge[p] {
            s.uy[p] = if lat.top_edge[p] { v0_m } else { -v0_m };
            s.prescribe(p);
        }
    }
    let t = Instant::now();
    solve_static(&mut s, STATIC_TOL, 30).unwrap();
    t.elapsed().as_secs_f64()
}

fn main() {
    let sizes: Vec<usize> = std::env::args().nth(1).map_or(vec![50, 100, 200, 400, 800], |a| a.split(',').filter_map(|v| v.parse().ok()).collect());
    println!("| nx | particles | bonds | steps | run s | peak MB | static pre-load share | status |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut pts = Vec::new();
    for nx in sizes {
        let sc = scene(nx);
        let r = run_strip(&sc).unwrap();
        let mem = peak_mb();
        // The run solves the pre-load twice (the strip and the uncracked strip for Ψ_far).
        let st = 2.0 * static_seconds(&sc, r.v_c_m);
        println!("| {nx} | {} | {} | {} | {:.2} | {mem:.0} | {:.0} % | {} |", r.particles, r.bonds, r.steps, r.wall_s, 100.0 * st / r.wall_s, r.status.name());
        pts.push(((nx as f64).ln(), r.wall_s.ln()));
    }
    // Least squares slope of ln(cost) on ln(nx), over the sizes from 100 up (the smallest is
    // dominated by fixed costs).
    let fit: Vec<_> = pts.iter().skip(1).collect();
    if fit.len() >= 2 {
        let n = fit.len() as f64;
        let (mx, my) = (fit.iter().map(|p| p.0).sum::<f64>() / n, fit.iter().map(|p| p.1).sum::<f64>() / n);
        let sxy: f64 = fit.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
        let sxx: f64 = fit.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
        println!("cost ∝ nx^{:.2} (least squares over nx ≥ 100)", sxy / sxx);
    }
}
