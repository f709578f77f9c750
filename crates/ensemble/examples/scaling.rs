//! `just scaling`: cost of one whole square-strip run against grid size (nx = 50 … 800
//! spacings across, the pre-crack a fixed 12 mm), with its peak memory, the shares of the
//! stability estimate, the static pre-load and the step (the run's own phase clocks) and the
//! fitted exponent of cost against nx. One thread; sizes ascending, so the
//! process's peak resident size after each run is that run's peak.

use brittle_core::*;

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

fn main() {
    // Sizes as separate arguments or comma-separated (`50 100 200` or `50,100,200`).
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut sizes = Vec::new();
    for a in args.iter().flat_map(|a| a.split(',')).filter(|v| !v.trim().is_empty()) {
        match a.trim().parse::<usize>() {
            Ok(n) if n >= 10 => sizes.push(n),
            _ => {
                eprintln!("error: scaling: {a:?} is not a grid size (a whole number of spacings across, at least 10)");
                std::process::exit(2);
            }
        }
    }
    if sizes.is_empty() {
        sizes = vec![50, 100, 200, 400, 800];
    }
    sizes.sort_unstable();
    println!("| nx | particles | bonds | steps | run s | peak MB | build | stability | pre-load | of it static | step | status |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut pts = Vec::new();
    for nx in sizes {
        let sc = scene(nx);
        let r = run_strip(&sc).unwrap();
        let mem = peak_mb();
        // Shares of the run's own phase clocks (build: both lattices; the pre-load: both static
        // solves, Ψ0 and the relaxation time, of which the static solves alone are shown too),
        // so build, stability, pre-load and step add up to the run.
        let ph = r.phase_s;
        let share = |x: f64| 100.0 * x / r.wall_s;
        println!(
            "| {nx} | {} | {} | {} | {:.2} | {mem:.0} | {:.0} % | {:.0} % | {:.0} % | {:.0} % | {:.0} % | {} |",
            r.particles,
            r.bonds,
            r.steps,
            r.wall_s,
            share(ph.build_s),
            share(ph.stability_s),
            share(ph.prepare_s),
            share(ph.static_s),
            share(ph.step_s),
            r.status.name()
        );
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
