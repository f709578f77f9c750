//! `just bench`: throughput of the step loop (bond-steps per second, fracture and damping on)
//! on the full strip grids and on a large grid with one and two threads, and runs per minute
//! of whole runs. Medians of repeated runs.

use brittle_core::dynamics::{simulate_in, Control, StepConfig};
use brittle_core::effects::Effects;
use brittle_core::kernel::Kernel;
use brittle_core::pool::{Pool, Serial};
use brittle_core::strip::{build_lattice, critical_time_step};
use brittle_core::system::System;
use brittle_core::*;
use brittle_ensemble::pool::RayonPool;
use std::time::Instant;

mod common;

brittle_ensemble::huge_page_allocator!();

fn scene(kind: LatticeKind, nx: usize, crack: usize) -> Scene {
    common::strip_scene(kind, nx, crack)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// A strained strip, clamped rows held, fracture on with a threshold no bond reaches (the
/// break test runs every step at full cost), and its time step.
fn loaded(kind: LatticeKind, nx: usize, dt_s: Option<f64>) -> (System, f64) {
    let sc = scene(kind, nx, 2);
    let lat = build_lattice(&sc, &sc.grid).unwrap();
    let dt = dt_s.unwrap_or_else(|| 0.5 * critical_time_step(&sc, &lat));
    let mut s = System::new(&lat, &sc.material, sc.thickness_m);
    let h = 0.5 * lat.height_m;
    for p in 0..s.particles() {
        s.uy[p] = 1e-4 * (lat.y[p] - lat.crack_y_m) / h;
        if lat.top_edge[p] || lat.bottom_edge[p] {
            s.prescribe(p);
        }
    }
    for k in 0..s.slots() {
        s.bphi_crit[k] = 1e9;
    }
    (s, dt)
}

/// Median bond-steps/s of `reps` runs of `steps` steps on `pool`, and the final state of one.
fn rate(base: &System, dt: f64, steps: u64, reps: usize, pool: &dyn Pool) -> (f64, System) {
    let cfg = StepConfig {
        dt_s: dt,
        effects: Effects { fracture: true, damping_rate_per_s: 3e5 },
        max_steps: steps,
        ledger_bound: 1.0,
        kernel: Kernel::Dispatched,
    };
    let mut rates = Vec::new();
    let mut last = None;
    for _ in 0..reps {
        let mut s = base.clone();
        let t = Instant::now();
        let out = simulate_in(&mut s, &cfg, pool, &mut [], &mut |_| Control::Continue);
        let el = t.elapsed().as_secs_f64();
        assert!(out.unstable.is_none());
        rates.push(out.steps as f64 * s.intact_bonds() as f64 / el);
        last = Some(s);
    }
    (median(rates), last.unwrap())
}

fn step_loop(name: &str, kind: LatticeKind, nx: usize, steps: u64, reps: usize) {
    let (s, dt) = loaded(kind, nx, None);
    let (r, _) = rate(&s, dt, steps, reps, &Serial);
    println!("{name} ({} particles, {} bonds) bond-steps/s = {r:.3e} (median of {reps} runs of {steps} steps)", s.particles(), s.slots());
}

/// A Voronoi foam strip of the strip's rectangle, `nx` honeycomb cells' density across
/// (hard-core δ = 0.6, walls of `segments` beams), strained and clamped as [`loaded`]; with
/// `foam` false the specimen honeycomb of the same cells and walls.
fn voronoi_loaded(nx: usize, segments: u32, foam: bool) -> (System, f64) {
    let lattice = if foam { "voronoi" } else { "honeycomb" };
    let seeds = if foam { "[lattice.voronoi]\nregularity = 0.6\nseed = 1\n" } else { "" };
    let text = format!(
        "scene = \"specimen\"\n[lattice]\nkind = \"{lattice}\"\nnx = {nx}\nwall_segments = {segments}\n{seeds}[domain]\nrectangle_m = [[0.0, 0.0], [0.305, 0.23]]\n[[regions]]\nname = \"bottom\"\nedge = \"bottom\"\n[[supports]]\nregion = \"bottom\"\ndofs = [\"ux\", \"uy\", \"phi\"]\n[stop]\ntime_s = 1e-6\n"
    );
    let b = brittle_ensemble::specimen_file::load(&text, "bench-voronoi.toml").unwrap();
    let lat = &b.lattice;
    let mut s = System::new(lat, &b.material, b.def.material.thickness_m);
    let h = 0.5 * lat.height_m;
    for p in 0..s.particles() {
        s.uy[p] = 1e-4 * (lat.y[p] - h) / h;
        if lat.top_edge[p] || lat.bottom_edge[p] {
            s.prescribe(p);
        }
    }
    let dt = 0.5 * brittle_core::stability::stability_limit(&s, 60).dt_crit_s;
    for k in 0..s.slots() {
        s.bphi_crit[k] = 1e9;
    }
    (s, dt)
}

fn voronoi_step_loop(name: &str, nx: usize, segments: u32, foam: bool, steps: u64, reps: usize) {
    let (s, dt) = voronoi_loaded(nx, segments, foam);
    let (r, _) = rate(&s, dt, steps, reps, &Serial);
    println!("{name} ({} particles, {} bonds) bond-steps/s = {r:.3e} (median of {reps} runs of {steps} steps, one thread)", s.particles(), s.slots());
}

fn big(steps: u64, reps: usize) {
    // The 200-spacing strip's step scaled by the spacing (Δt_crit ∝ l0 at fixed material).
    let (_, dt200) = loaded(LatticeKind::Square, 200, None);
    let (s, dt) = loaded(LatticeKind::Square, 1000, Some(dt200 * 0.2));
    let (r1, s1) = rate(&s, dt, steps, reps, &Serial);
    println!("big-square-1000x760 threads=1 ({} particles, {} bonds) bond-steps/s = {r1:.3e} (median of {reps} runs of {steps} steps)", s.particles(), s.slots());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
    let (r2, s2) = pool.install(|| rate(&s, dt, steps, reps, &RayonPool));
    let same = s1.ux.iter().zip(&s2.ux).chain(s1.vphi.iter().zip(&s2.vphi)).all(|(a, b)| a.to_bits() == b.to_bits());
    println!("big-square-1000x760 threads=2 speedup = {:.2} (bond-steps/s = {r2:.3e}; final state bit-identical to threads=1: {same})", r2 / r1);
}

fn runs_per_minute(name: &str, kind: LatticeKind, nx: usize, crack: usize, reps: usize) {
    let sc = scene(kind, nx, crack);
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

/// Whole runs of a shipped strip scene file on the built-in strip and of its specimen file,
/// alternately (the same grid, steps and breaks: the specimen pipeline must not cost more).
fn builtin_against_specimen(name: &str, scene_file: &str, specimen_file: &str, reps: usize) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/scenes");
    let read = |f: &str| (std::fs::read_to_string(dir.join(f)).unwrap(), dir.join(f).display().to_string());
    let (text, p) = read(scene_file);
    let sc = brittle_ensemble::scene_file::SceneKeys::parse(&text, &p).unwrap().build(&p, None).unwrap().scene;
    let (text, p) = read(specimen_file);
    let b = brittle_ensemble::specimen_file::load(&text, &p).unwrap();
    let (mut tb, mut ts) = (Vec::new(), Vec::new());
    let mut steps = (0, 0);
    for _ in 0..reps {
        let r = run_strip(&sc).unwrap();
        tb.push(r.wall_s);
        let s = brittle_core::specimen::run_specimen(&b, false, &Serial, &brittle_core::stability::NoMemo).unwrap();
        ts.push(s.wall_s);
        steps = (r.steps, s.steps);
    }
    let (mb, ms) = (median(tb), median(ts));
    println!("{name} runs/min = {:.1} built-in {scene_file}, {:.1} specimen {specimen_file} (medians of {reps} alternated whole runs; {} and {} steps; specimen/built-in time {:.3})", 60.0 / mb, 60.0 / ms, steps.0, steps.1, ms / mb);
}

/// Whole runs of the built-in strip with the break log off and on, alternately (the log keeps
/// every break, the bursts, the running G(v) and the roughness: it must cost next to nothing).
fn log_off_against_on(name: &str, kind: LatticeKind, nx: usize, crack: usize, reps: usize) {
    let off = scene(kind, nx, crack);
    let on = brittle_core::Scene { log_breaks: true, ..off.clone() };
    let (mut t0, mut t1) = (Vec::new(), Vec::new());
    let mut breaks = 0;
    for _ in 0..reps {
        t0.push(run_strip(&off).unwrap().wall_s);
        let r = run_strip(&on).unwrap();
        t1.push(r.wall_s);
        breaks = r.breaks.map_or(0, |b| b.len());
    }
    let (m0, m1) = (median(t0), median(t1));
    println!("{name} runs/min = {:.1} log off, {:.1} log on (medians of {reps} alternated whole runs; {breaks} breaks logged; on/off time {:.3})", 60.0 / m0, 60.0 / m1, m1 / m0);
}

/// The 46-cell honeycomb strip's step with the paper's beams and with frame walls, alternated:
/// the frame element costs what the paper's does (one more stiffness read per bond).
fn frame_against_paper(name: &str, steps: u64, reps: usize) {
    let (paper, dt) = loaded(LatticeKind::Honeycomb, 46, None);
    let frame = {
        let mut sc = scene(LatticeKind::Honeycomb, 46, 2);
        sc.element = brittle_core::lattice::ElementSpec { element: brittle_core::lattice::Element::Frame, kappa: 1.0 };
        let lat = build_lattice(&sc, &sc.grid).unwrap();
        let mut s = System::new(&lat, &sc.material, sc.thickness_m);
        s.ux.clone_from(&paper.ux);
        s.uy.clone_from(&paper.uy);
        for p in 0..s.particles() {
            if paper.is_prescribed(p) {
                s.prescribe(p);
            }
        }
        s.bphi_crit.iter_mut().for_each(|c| *c = 1e9);
        s
    };
    let (mut rp, mut rf) = (Vec::new(), Vec::new());
    for _ in 0..reps {
        rp.push(rate(&paper, dt, steps, 1, &Serial).0);
        rf.push(rate(&frame, dt, steps, 1, &Serial).0);
    }
    let (mp, mf) = (median(rp), median(rf));
    println!("{name} ({} particles, {} bonds) bond-steps/s = {mp:.3e} paper, {mf:.3e} frame (medians of {reps} alternated runs of {steps} steps; frame/paper {:.3})", paper.particles(), paper.slots(), mf / mp);
}

/// Whole runs of the shipped frame plate and of the same plate with eight of the paper's beams
/// a wall, alternated: fewer particles and a longer step.
fn frame_against_eight_beams(name: &str, reps: usize) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../studies/scenes");
    let p = dir.join("frame-honeycomb-pull.toml");
    let text = std::fs::read_to_string(&p).unwrap();
    let path = p.display().to_string();
    let frame = brittle_ensemble::specimen_file::load(&text, &path).unwrap();
    let eight = brittle_ensemble::specimen_file::load(&text.replace("\nelement = \"frame\"\n", "\nwall_segments = 8\n"), &path).unwrap();
    let (mut tf, mut t8) = (Vec::new(), Vec::new());
    let mut steps = (0, 0);
    for _ in 0..reps {
        let f = brittle_core::specimen::run_specimen(&frame, false, &Serial, &brittle_core::stability::NoMemo).unwrap();
        let e = brittle_core::specimen::run_specimen(&eight, false, &Serial, &brittle_core::stability::NoMemo).unwrap();
        tf.push(f.wall_s);
        t8.push(e.wall_s);
        steps = (f.steps, e.steps);
    }
    let (mf, m8) = (median(tf), median(t8));
    println!("{name} runs/min = {:.1} frame walls, {:.2} eight beams a wall (medians of {reps} alternated whole runs of frame-honeycomb-pull.toml; {} and {} steps; {} and {} particles; eight-beam/frame time {:.1})", 60.0 / mf, 60.0 / m8, steps.0, steps.1, frame.lattice.particles(), eight.lattice.particles(), m8 / mf);
}

/// `just bench [FILTER]`: only the lines whose name contains FILTER (all without one); a
/// filter that names no line is refused with the names.
fn main() {
    type Line = (&'static str, fn());
    let lines: [Line; 15] = [
        ("strip-square-200x152", || step_loop("strip-square-200x152", LatticeKind::Square, 200, 2000, 5)),
        // The same strip on a grid whose whole state stays in the L2 cache: the step's compute
        // alone, against the 200-spacing grid's compute and memory traffic.
        ("strip-square-50x38", || step_loop("strip-square-50x38", LatticeKind::Square, 50, 20000, 5)),
        ("strip-honeycomb-46", || step_loop("strip-honeycomb-46", LatticeKind::Honeycomb, 46, 20000, 5)),
        // About 5,200 cells (the density of the 76-cell honeycomb), one and six beams per wall.
        ("strip-voronoi-5000cells-1beam", || voronoi_step_loop("strip-voronoi-5000cells-1beam", 76, 1, true, 10000, 5)),
        ("strip-voronoi-5000cells-6beams", || voronoi_step_loop("strip-voronoi-5000cells-6beams", 76, 6, true, 2000, 5)),
        ("specimen-honeycomb-76-6beams", || voronoi_step_loop("specimen-honeycomb-76-6beams", 76, 6, false, 2000, 5)),
        ("big-square-1000x760", || big(40, 3)),
        ("run-square-a0=2", || runs_per_minute("run-square-a0=2", LatticeKind::Square, 200, 2, 3)),
        ("run-honeycomb-5cells", || runs_per_minute("run-honeycomb-5cells", LatticeKind::Honeycomb, 46, 5, 5)),
        ("file-square-a0=2", || builtin_against_specimen("file-square-a0=2", "strip-square.toml", "strip-square-specimen.toml", 5)),
        ("file-honeycomb-5cells", || builtin_against_specimen("file-honeycomb-5cells", "strip-honeycomb.toml", "strip-honeycomb-specimen.toml", 9)),
        ("log-square-a0=2", || log_off_against_on("log-square-a0=2", LatticeKind::Square, 200, 2, 5)),
        ("log-honeycomb-5cells", || log_off_against_on("log-honeycomb-5cells", LatticeKind::Honeycomb, 46, 5, 9)),
        ("frame-honeycomb-46", || frame_against_paper("frame-honeycomb-46", 20000, 7)),
        ("run-frame-plate", || frame_against_eight_beams("run-frame-plate", 3)),
    ];
    let filter = std::env::args().nth(1).unwrap_or_default();
    let chosen: Vec<&Line> = lines.iter().filter(|(name, _)| name.contains(filter.as_str())).collect();
    if chosen.is_empty() {
        let names: Vec<&str> = lines.iter().map(|l| l.0).collect();
        eprintln!("bench: no line named like \"{filter}\"; the lines are {}", names.join(", "));
        std::process::exit(2);
    }
    for (_, line) in chosen {
        line();
    }
}
