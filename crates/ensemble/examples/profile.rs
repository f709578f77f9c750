//! `just profile STUDY [RUNS]`: where a strip study's time goes, run by run, on one thread.
//!
//! Takes every k-th run of the study's plan (RUNS of them, 60 by default; the plan is ordered
//! longest expected first, so the sample spans long and short runs alike), and times each
//! piece of a run as the study does it: the scene keys, the grid, the perturbation, the two
//! lattices (with and without the pre-crack), the stability estimate (remembered per lattice
//! as in a study, so a realisation's first run pays it), the static solves, the rest of the
//! preparation (Ψ0, thresholds, the relaxation time), the time loop, and the journal line's
//! serialisation. The run's phases come from its own clocks (`phase_s`); the ensemble's pieces
//! are timed here. One thread, so the figures are the work, not the scheduling.

use brittle_core::pipeline::PhaseSeconds;
use brittle_ensemble::schedule::SharedStability;
use brittle_ensemble::study::Study;
use std::time::Instant;

brittle_ensemble::huge_page_allocator!();

#[derive(Default)]
struct Totals {
    keys_s: f64,
    grid_s: f64,
    perturb_s: f64,
    phases: PhaseSeconds,
    record_s: f64,
    runs: usize,
    steps: u64,
}

fn add(a: &mut PhaseSeconds, b: &PhaseSeconds) {
    a.build_s += b.build_s;
    a.stability_s += b.stability_s;
    a.prepare_s += b.prepare_s;
    a.static_s += b.static_s;
    a.step_s += b.step_s;
    a.finish_s += b.finish_s;
}

fn fail(msg: String) -> ! {
    eprintln!("error: profile: {msg}");
    std::process::exit(2);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(name) = args.first() else { fail("give a study name or file, e.g. `just profile perturbed-honeycomb`".into()) };
    let runs: usize = match args.get(1) {
        None => 60,
        Some(v) => v.parse().ok().filter(|&n| n > 0).unwrap_or_else(|| fail(format!("{v:?} is not a number of runs"))),
    };
    let path = if name.ends_with(".toml") { name.clone() } else { format!("studies/{name}.toml") };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| fail(format!("{path}: {e}")));
    let study = Study::parse(&text, &path).unwrap_or_else(|e| fail(e.to_string()));
    let plan = study.plan(&path).unwrap_or_else(|e| fail(e.to_string()));
    let stride = plan.runs.len().div_ceil(runs).max(1);
    let memo = SharedStability::default();
    let mut t = Totals::default();
    for run in plan.runs.iter().step_by(stride) {
        let c = Instant::now();
        let keys = plan.study.scene_at(&plan.sweep, run.sweep, run.level, run.crack, &path).unwrap_or_else(|e| fail(e.to_string()));
        t.keys_s += c.elapsed().as_secs_f64();
        // The grid alone (the level set to 0 perturbs nothing), then the study's own build with
        // the perturbation: the difference is the perturbation.
        let mut flat = keys.clone();
        flat.perturbation = 0.0;
        let c = Instant::now();
        flat.build(&path, None).unwrap_or_else(|e| fail(e.to_string()));
        let grid_s = c.elapsed().as_secs_f64();
        let c = Instant::now();
        let built = keys.build(&path, Some(run.key)).unwrap_or_else(|e| fail(e.to_string()));
        let both_s = c.elapsed().as_secs_f64();
        t.grid_s += grid_s;
        t.perturb_s += (both_s - grid_s).max(0.0);
        let r = brittle_core::run_strip_memo(&built.scene, None, &brittle_core::pool::Serial, &memo).unwrap_or_else(|e| fail(format!("{}: {e}", run.id)));
        add(&mut t.phases, &r.phase_s);
        t.steps += r.steps;
        let c = Instant::now();
        let line = serde_json::to_string(&r).unwrap_or_default();
        t.record_s += c.elapsed().as_secs_f64();
        std::hint::black_box(line);
        t.runs += 1;
    }
    let ph = t.phases;
    let rest_of_prepare = ph.prepare_s - ph.static_s;
    let rows = [
        ("scene keys", t.keys_s),
        ("grid", t.grid_s),
        ("perturbation", t.perturb_s),
        ("lattices (cut and uncut)", ph.build_s),
        ("stability (Lanczos, once per lattice)", ph.stability_s),
        ("static solves", ph.static_s),
        ("Ψ0, thresholds, relaxation time", rest_of_prepare),
        ("time loop (step, breaks, measurement)", ph.step_s),
        ("after the loop", ph.finish_s),
        ("journal line", t.record_s),
    ];
    let total: f64 = rows.iter().map(|r| r.1).sum();
    println!("{name}: {} of its {} runs (every {stride}th), {} steps, one thread", t.runs, plan.runs.len(), t.steps);
    println!("| piece | s per run | share |");
    println!("|---|---|---|");
    for (what, s) in rows {
        println!("| {what} | {:.4} | {:.1} % |", s / t.runs as f64, 100.0 * s / total);
    }
    println!("| whole run | {:.4} | 100 % |", total / t.runs as f64);
}
