//! `brittle study` of a Kalthoff–Winkler study file (`kind = "kalthoff-winkler"`): every plate
//! on the pool, a table per plate, the angle summary per lattice and level, the angle plot and
//! a crack picture per lattice and level; and `brittle run` of a Kalthoff–Winkler scene file.

use crate::study_cmd::{manifest_of, output_dir, unix_now};
use crate::Failure;
use brittle_core::kalthoff::{run_kalthoff_in, KalthoffResult};
use brittle_ensemble::kalthoff_file::{summarise_angles, KalthoffKeys, KalthoffStudy, KwRun};
use brittle_ensemble::pool::RayonPool;
use brittle_report::kalthoff::{angles_svg, marks, runs_frame, summary_frame, thinned, PlateRow};
use brittle_report::tables::write_frame;
use brittle_report::write_atomic;
use indicatif::{ProgressBar, ProgressDrawTarget};
use std::path::{Path, PathBuf};

/// Seconds between progress lines in `progress.log` (and on stderr off a terminal).
const PROGRESS_EVERY_S: f64 = 10.0;

/// One line per crack angle pair, for the terminal and the log.
fn angles_line(r: &KalthoffResult) -> String {
    let a = |x: Option<f64>| x.map(|v| format!("{v:.1}°")).unwrap_or_else(|| "—".into());
    format!("{}: angles {} (upper), {} (lower), {} broken ({} off the cracks)", r.status, a(r.upper.angle_deg), a(r.lower.angle_deg), r.broken_bonds, r.off_crack_broken)
}

/// The study: every plate, the tables, the plot, the pictures, the manifest.
pub fn study(text: &str, p: &str, out: Option<PathBuf>, threads: usize, quick: bool) -> Result<u8, Failure> {
    use rayon::prelude::*;
    let base = KalthoffStudy::parse(text, p).map_err(|e| Failure::input(e.to_string()))?;
    if quick {
        // The full study is checked too, so --quick never hides a value the full run refuses.
        base.plan(p).map_err(|e| Failure::input(e.to_string()))?;
    }
    let st = if quick { base.quick() } else { base.clone() };
    let runs = st.plan(p).map_err(|e| Failure::input(e.to_string()))?;
    let stem = Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "kalthoff-winkler".into());
    let name = if quick { format!("{stem}-quick") } else { stem };
    let dir = output_dir(out, &name)?;
    let started = unix_now();
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = ProgressBar::with_draw_target(Some(runs.len() as u64), if tty { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() });
    bar.set_message(format!("{name}: {} plates", runs.len()));
    let log = crate::study_cmd::ProgressLog::open(&dir, tty);
    let say = |line: String| log.say(line);
    let clock = std::time::Instant::now();
    let last = std::sync::Mutex::new(0.0f64);
    let done = std::sync::atomic::AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    // Threads inside a plate only when the plates alone cannot fill the pool.
    let inner: &dyn brittle_core::pool::Pool = if runs.len() < pool.current_num_threads() { &RayonPool } else { &brittle_core::pool::Serial };
    let results: Vec<Result<(KwRun, f64, KalthoffResult), String>> = pool.install(|| {
        runs.par_iter()
            .with_max_len(1)
            .map(|run| {
                let built = run.keys.build(p, Some(run.key)).map_err(|e| e.to_string())?;
                let mut scene = built.scene;
                // Pictures of the first realisation of every lattice and level.
                scene.keep_final_state = run.key.index == 0;
                let r = run_kalthoff_in(&scene, inner).map_err(|e| format!("{p}: {}: {e}", run.id))?;
                let n = done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                bar.inc(1);
                let secs = clock.elapsed().as_secs_f64();
                let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
                if secs - *l >= PROGRESS_EVERY_S || n == runs.len() {
                    *l = secs;
                    say(format!("{name}: {n}/{} plates, {secs:.0} s elapsed; {} {}", runs.len(), run.id, angles_line(&r)));
                }
                Ok((run.clone(), built.mean_displacement, r))
            })
            .collect()
    });
    bar.finish_and_clear();
    let results: Vec<(KwRun, f64, KalthoffResult)> = results.into_iter().collect::<Result<_, _>>().map_err(|e| Failure { code: 1, message: e })?;
    write_outputs(&dir, &name, &st, &results, p, quick, started)
}

fn write_outputs(dir: &Path, name: &str, st: &KalthoffStudy, results: &[(KwRun, f64, KalthoffResult)], p: &str, quick: bool, started: f64) -> Result<u8, Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    let rows: Vec<PlateRow> = results
        .iter()
        .map(|(run, realised, r)| PlateRow { id: run.id.clone(), level: run.key.level, realisation: run.key.index, seed: run.key.seed(), level_realised: *realised, result: r })
        .collect();
    let mut df = runs_frame(&rows).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "runs", &mut df).map_err(|e| fail(e.to_string()))?;
    let keyed: Vec<_> = results.iter().map(|(run, _, r)| (run.keys.lattice, run.key.level, r)).collect();
    let summary = summarise_angles(&keyed);
    let mut sf = summary_frame(&summary).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "summary", &mut sf).map_err(|e| fail(e.to_string()))?;
    let svg = angles_svg(&summary, &format!("{name}: crack angle against perturbation")).map_err(fail)?;
    write_atomic(&dir.join("angles.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    for (run, _, r) in results.iter().filter(|(run, _, _)| run.key.index == 0) {
        if let Some(state) = &r.final_state {
            let a = |x: Option<f64>| x.map(|v| format!("{v:.1}°")).unwrap_or_else(|| "—".into());
            let title = format!("{name}: {} grid, r̃Δ/l0 = {}: angles {} / {}", r.lattice.name(), run.key.level, a(r.upper.angle_deg), a(r.lower.angle_deg));
            let pic = brittle_report::crack_svg::crack_svg(&thinned(state), &title, 900.0, &marks(r));
            write_atomic(&dir.join(format!("crack-{}-L{}.svg", r.lattice.name(), run.key.level)), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
        }
    }
    let mut manifest = manifest_of(st, p, quick, started);
    manifest["summary"] = serde_json::json!(summary);
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    println!("{name}: {} plates → {}", results.len(), dir.display());
    for s in &summary {
        let f = |x: Option<f64>| x.map(|v| format!("{v:.1}°")).unwrap_or_else(|| "—".into());
        println!(
            "  {:<9} r̃Δ/l0 = {:<5} angle {} ± {} over {} cracks, outer branch {} ± {} ({} of {} plates propagated; experiment 70°)",
            s.lattice.name(),
            s.level,
            f(s.angle_mean_deg),
            f(s.angle_sd_deg),
            s.cracks,
            f(s.outer_angle_mean_deg),
            f(s.outer_angle_sd_deg),
            s.propagated,
            s.runs
        );
    }
    let bad = results.iter().filter(|(_, _, r)| r.status.is_failure()).count();
    Ok(if bad > 0 { 1 } else { 0 })
}

/// `brittle run` of a Kalthoff–Winkler scene file: the result (`--json`: all of it), and with
/// `--out DIR` the crack picture and `run.json`.
pub fn run(text: &str, p: &str, json: bool, out: Option<PathBuf>) -> Result<u8, Failure> {
    let keys = KalthoffKeys::parse(text, p).map_err(|e| Failure::input(e.to_string()))?;
    let mut scene = keys.build(p, None).map_err(|e| Failure::input(e.to_string()))?.scene;
    scene.keep_final_state = out.is_some();
    let r = run_kalthoff_in(&scene, brittle_ensemble::pool::for_bonds(scene.grid.walls.len() * scene.wall_segments as usize)).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    if let Some(dir) = &out {
        let fail = |e: String| Failure { code: 1, message: e };
        std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
        if let Some(state) = &r.final_state {
            let pic = brittle_report::crack_svg::crack_svg(&thinned(state), &format!("{p}: {}", angles_line(&r)), 900.0, &marks(&r));
            write_atomic(&dir.join("crack.svg"), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
        }
        let mut lean = r.clone();
        lean.final_state = None;
        write_atomic(&dir.join("run.json"), serde_json::to_string_pretty(&lean).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    let mut r = r;
    r.final_state = None;
    if json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        println!(
            "{p}: kalthoff-winkler on a {} grid ({} particles, {} bonds), struck at {} m/s\n  {}\n  initiation {} µs (upper), crack lengths {:.1} / {:.1} mm, Ψ0 = {:.3e} J/m³, dt = {:.3e} s, {} steps, ledger closure {:.1e}, {:.1} s",
            r.lattice.name(),
            r.particles,
            r.bonds,
            keys.impact_velocity_m_s,
            angles_line(&r),
            r.upper.initiation_s.map(|t| format!("{:.1}", t * 1e6)).unwrap_or_else(|| "—".into()),
            r.upper.length_m * 1e3,
            r.lower.length_m * 1e3,
            r.psi0,
            r.dt_s,
            r.steps,
            r.max_ledger_closure,
            r.wall_s
        );
    }
    Ok(if r.status.is_failure() { 1 } else { 0 })
}
