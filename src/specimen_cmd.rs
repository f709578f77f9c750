//! `brittle run` and `brittle check` of a specimen file (`scene = "specimen"`): the result by
//! measurement name (`--json`: all of it), and with `--out DIR` the crack picture with the
//! domain, its cut-outs, pre-cracks and boundary regions drawn, and `run.json`.

use crate::Failure;
use brittle_core::specimen::run::{Measured, SpecimenRun};
use brittle_core::specimen::{run_specimen, Built, SpecimenResult};
use brittle_report::crack_svg::{crack_svg, Mark};
use brittle_report::kalthoff::thinned;
use brittle_report::write_atomic;
use std::path::PathBuf;

fn load(text: &str, p: &str) -> Result<Built, Failure> {
    brittle_ensemble::specimen_file::load(text, p).map_err(|e| Failure::input(e.to_string()))
}

/// What the picture points out: the outline and cut-outs, the pre-cracks, and where each
/// support, load and striker acts (at its region's centroid).
fn marks(b: &Built) -> Vec<Mark> {
    let mut m = Vec::new();
    let mut loop_marks = |pts: &[[f64; 2]], label: &str| {
        for (k, w) in pts.windows(2).enumerate() {
            m.push(Mark::Segment { from_m: (w[0][0], w[0][1]), to_m: (w[1][0], w[1][1]), label: if k == 0 { label.to_string() } else { String::new() } });
        }
    };
    if b.def.domain.polygon_m.is_some() {
        loop_marks(&b.outline, "");
    }
    for c in &b.cutouts {
        loop_marks(c, "");
    }
    for c in &b.precracks {
        m.push(Mark::Segment { from_m: (c.from_m[0], c.from_m[1]), to_m: (c.to_m[0], c.to_m[1]), label: c.name.clone() });
    }
    let d = &b.def;
    let centroid = |name: &str| {
        let r = b.region(name)?;
        let n = r.nodes.len() as f64;
        Some((r.nodes.iter().map(|&p| b.grid.x[p as usize]).sum::<f64>() / n, r.nodes.iter().map(|&p| b.grid.y[p as usize]).sum::<f64>() / n))
    };
    let named = d.supports.iter().map(|s| (&s.region, "support".to_string()))
        .chain(d.strikers.iter().map(|s| (&s.region, "striker".to_string())));
    for (r, what) in named {
        if let Some((x, y)) = centroid(r) {
            m.push(Mark::Point { x_m: x, y_m: y, label: format!("{what} ({r})"), below: true });
        }
    }
    // Loads above their point, so a held and pulled edge shows both labels.
    for l in &d.loads {
        if let Some((x, y)) = centroid(&l.region) {
            m.push(Mark::Point { x_m: x, y_m: y, label: format!("load {} ({})", l.dof.name(), l.region), below: false });
        }
    }
    m
}

fn measurement_line(m: &Measured) -> String {
    match m {
        Measured::Crack { name, crack } => {
            let a = crack.path.angle_deg.map(|v| format!("{v:.1}°")).unwrap_or_else(|| "—".into());
            let v = crack.mean_velocity_m_s.map(|v| format!("{v:.0} m/s")).unwrap_or_else(|| "—".into());
            let t = crack.path.initiation_s.map(|t| format!("{:.2} µs", t * 1e6)).unwrap_or_else(|| "—".into());
            format!("crack {name}: {} bonds, initiation {t}, front {:.2} mm past the tip, length {:.2} mm, angle {a}, mean front speed {v}", crack.path.bonds, crack.front_past_tip_m * 1e3, crack.path.length_m * 1e3)
        }
        Measured::BeamStrain { name, strain } => format!("beam strain {name}: {} beams, max {:.4e} at ({:.4e}, {:.4e}) m, mean {:.4e}", strain.beams, strain.max, strain.max_at_m[0], strain.max_at_m[1], strain.mean),
        Measured::Reaction { name, series } => format!("reaction {name}: peak {:.4e} at {:.2} µs, {} samples", series.peak_force_n, series.peak_t_s * 1e6, series.t_s.len()),
    }
}

/// `brittle run` of a specimen file.
pub fn run(text: &str, p: &str, json: bool, out: Option<PathBuf>) -> Result<u8, Failure> {
    let b = load(text, p)?;
    let pool = brittle_ensemble::pool::for_bonds(b.lattice.bonds());
    let r = run_specimen(&b, out.is_some(), pool, &brittle_core::stability::NoMemo).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    if let Some(dir) = &out {
        write_outputs(&b, &r, p, dir)?;
    }
    let mut r = r;
    r.final_state = None;
    if json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        println!(
            "{p}: specimen {} on a {} grid ({} particles, {} bonds, {} grid nodes cut away)\n  status {}, stopped by {:?}, Ψ0 = {:.4e} J/m³, dt = {:.3e} s (dt_crit {:.3e} s), {} steps, {} broken ({} off-crack), ledger closure {:.1e}, {:.2} s",
            r.name, r.lattice.name(), r.particles, r.bonds, r.removed_nodes, r.status, r.stopped_by, r.psi0, r.dt_s, r.dt_crit_s, r.steps, r.broken_bonds, r.off_crack_broken, r.max_ledger_closure, r.wall_s
        );
        for m in &r.measurements {
            println!("  {}", measurement_line(m));
        }
    }
    Ok(if r.status.is_failure() { 1 } else { 0 })
}

fn write_outputs(b: &Built, r: &SpecimenResult, p: &str, dir: &std::path::Path) -> Result<(), Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    if let Some(state) = &r.final_state {
        let title = format!("{p}: {} — {} broken, {}", if r.name.is_empty() { "specimen" } else { &r.name }, r.broken_bonds, r.status);
        let pic = crack_svg(&thinned(state), &title, 900.0, &marks(b));
        write_atomic(&dir.join("crack.svg"), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    let mut lean = r.clone();
    lean.final_state = None;
    write_atomic(&dir.join("run.json"), serde_json::to_string_pretty(&lean).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))
}

/// `brittle check` of a specimen file: what it builds, and the step it will take.
pub fn check(text: &str, p: &str) -> Result<u8, Failure> {
    let b = load(text, p)?;
    let exp = SpecimenRun::new(&b, false).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let dt_crit = brittle_core::pipeline::critical_time_step(&exp);
    let dt = brittle_core::pipeline::choose_time_step(b.time_step, dt_crit).map_err(|e| Failure::input(format!("{p}: numerics.dt_fraction: {e}")))?;
    println!(
        "{p}: specimen {} on a {} grid, {} particles, {} bonds, spacing {:.4e} m, {} grid nodes cut away; dt = {:.3e} s (dt_crit {:.3e} s), {} steps to {:.3e} s",
        b.def.name,
        b.lattice.kind.name(),
        b.lattice.particles(),
        b.lattice.bonds(),
        b.lattice.spacing_m,
        b.removed_nodes,
        dt,
        dt_crit,
        (b.def.stop.time_s / dt).ceil(),
        b.def.stop.time_s
    );
    let regions: Vec<String> = b.regions.iter().map(|r| format!("{} ({})", r.name, r.nodes.len())).collect();
    println!("  regions: {}", if regions.is_empty() { "none".into() } else { regions.join(", ") });
    for c in &b.precracks {
        println!("  pre-crack {}: {} walls cut, tip ({:.4e}, {:.4e}) m, front starts {:.3e} m along", c.name, c.walls.len(), c.to_m[0], c.to_m[1], c.front0_m);
    }
    let names: Vec<&str> = b.def.measurements.iter().map(|m| m.name.as_str()).collect();
    println!("  measurements: {}", if names.is_empty() { "none (the ledger is always kept)".into() } else { names.join(", ") });
    Ok(0)
}

/// Seconds between progress lines in `progress.log` (and on stderr off a terminal).
const PROGRESS_EVERY_S: f64 = 10.0;

/// `brittle study` of a specimen study file (`kind = "specimen"`): every run on the pool, each
/// appended to the folder's journal as it ends (a rerun resumes; `--fresh` starts over), the
/// run and summary tables, each quantity against the first sweep axis, a crack picture per
/// sweep point (its regular grid), the manifest.
pub fn study(text: &str, p: &str, out: Option<PathBuf>, threads: usize, quick: bool, fresh: bool) -> Result<u8, Failure> {
    use brittle_ensemble::journal::journal_path;
    use brittle_ensemble::specimen_file::{SpecimenRecord, SpecimenStudy};
    use rayon::prelude::*;
    use std::io::Write;
    let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    let base = SpecimenStudy::parse(text, p).map_err(input)?;
    if quick {
        base.plan(p, false).map_err(input)?;
    }
    let st = if quick { base.quick() } else { base.clone() };
    // The specimen is read once: every run, the fingerprint and the manifest use these values.
    let (def, sp) = st.base(p, quick).map_err(input)?;
    let runs = st.plan_of(&def, &sp, p).map_err(input)?;
    let axes = st.axes(p).map_err(input)?.names();
    let hash = st.settings_hash(&def, quick);
    let stem = std::path::Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "specimen".into());
    let name = if quick { format!("{stem}-quick") } else { stem };
    let dir = crate::study_cmd::output_dir(out, &name)?;
    let _lock = crate::guard::lock_folder(&dir, None)?;
    let jpath = journal_path(&dir, None);
    let (done, journal) = open_journal(&jpath, fresh, &hash, &runs)?;
    let done_ids: std::collections::HashSet<String> = done.iter().map(|r| r.id.clone()).collect();
    let todo: Vec<_> = runs.iter().filter(|r| !done_ids.contains(&r.id)).cloned().collect();
    let started = crate::study_cmd::unix_now();
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::with_draw_target(Some(runs.len() as u64), if tty { indicatif::ProgressDrawTarget::stderr() } else { indicatif::ProgressDrawTarget::hidden() });
    bar.set_message(format!("{name}: {} runs", runs.len()));
    bar.set_position(done.len() as u64);
    let log = std::sync::Mutex::new(std::fs::OpenOptions::new().create(true).append(true).open(dir.join("progress.log")).ok());
    let clock = std::time::Instant::now();
    let last = std::sync::Mutex::new(0.0f64);
    let count = std::sync::atomic::AtomicUsize::new(done.len());
    let say = |line: String| {
        if !tty {
            eprintln!("{line}");
        }
        if let Ok(mut g) = log.lock() {
            if let Some(f) = g.as_mut() {
                let _ = writeln!(f, "{line}");
            }
        }
    };
    if !done.is_empty() {
        say(format!("{name}: {} of {} runs from the journal", done.len(), runs.len()));
    }
    let journal = std::sync::Mutex::new(journal);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let inner: &dyn brittle_core::pool::Pool = if todo.len() < pool.current_num_threads() { &brittle_ensemble::pool::RayonPool } else { &brittle_core::pool::Serial };
    let one = |run: &brittle_ensemble::specimen_file::SpecimenRunKey, picture: bool| -> Result<(SpecimenRecord, Built, SpecimenResult), String> {
        let b = st.build_run(&def, &sp, p, run).map_err(|e| e.to_string())?;
        let r = run_specimen(&b.built, picture, inner, &brittle_core::stability::NoMemo).map_err(|e| format!("{p}: {}: {e}", run.id))?;
        let mut lean = r.clone();
        lean.final_state = None;
        let rec = SpecimenRecord { settings_hash: hash.clone(), id: run.id.clone(), sweep_index: run.sweep_index, sweep: run.sweep.clone(), level: run.key.level, level_realised: b.level_realised, realisation: run.key.index, seed: run.key.seed(), code_version: brittle_ensemble::schedule::CODE_VERSION.to_string(), result: lean };
        Ok((rec, b.built, r))
    };
    let new: Vec<Result<(SpecimenRecord, Option<(Built, SpecimenResult)>), String>> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .map(|run| {
                // Pictures of each sweep point's regular grid.
                let picture = run.key.level == 0.0;
                let (rec, b, r) = one(run, picture)?;
                journal.lock().map_err(|e| e.to_string())?.append(&rec).map_err(|e| e.to_string())?;
                let n = count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                bar.inc(1);
                let secs = clock.elapsed().as_secs_f64();
                let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
                if secs - *l >= PROGRESS_EVERY_S || n == runs.len() {
                    *l = secs;
                    say(format!("{name}: {n}/{} runs, {secs:.0} s elapsed; {} {}, {} broken", runs.len(), run.id, r.status, r.broken_bonds));
                }
                Ok((rec, picture.then_some((b, r))))
            })
            .collect()
    });
    bar.finish_and_clear();
    let mut all: Vec<(SpecimenRecord, Option<(Built, SpecimenResult)>)> = new.into_iter().collect::<Result<_, _>>().map_err(|e| Failure { code: 1, message: e })?;
    let from_journal = done.len();
    // A picture's run taken from the journal is redone for its final state (the same bits).
    for rec in done {
        let picture = if rec.level == 0.0 {
            let run = runs.iter().find(|r| r.id == rec.id).ok_or_else(|| Failure { code: 1, message: format!("{}: {} is not in the plan", jpath.display(), rec.id) })?;
            let (_, b, r) = pool.install(|| one(run, true)).map_err(|e| Failure { code: 1, message: e })?;
            Some((b, r))
        } else {
            None
        };
        all.push((rec, picture));
    }
    write_study(&dir, &name, &st, &def, &axes, &all, p, quick, started, from_journal)
}

/// The study's journal at `jpath` (removed first with `fresh`), opened for appending, and the
/// records in it of these settings and this plan.
fn open_journal(jpath: &std::path::Path, fresh: bool, hash: &str, runs: &[brittle_ensemble::specimen_file::SpecimenRunKey]) -> Result<(Vec<brittle_ensemble::specimen_file::SpecimenRecord>, brittle_ensemble::journal::Journal), Failure> {
    use brittle_ensemble::journal::Journal;
    let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    if fresh {
        let _ = std::fs::remove_file(jpath);
    }
    let (done, report) = Journal::read_records_at::<brittle_ensemble::specimen_file::SpecimenRecord>(jpath, hash).map_err(input)?;
    let (journal, repaired) = Journal::open_at(jpath).map_err(input)?;
    if repaired || report.truncated_tail {
        eprintln!("warning: {}: the last line was cut off (stopped while writing); dropped it, that run is redone", jpath.display());
    }
    let planned: std::collections::HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    Ok((done.into_iter().filter(|r| planned.contains(r.id.as_str())).collect(), journal))
}

#[allow(clippy::too_many_arguments)]
fn write_study(dir: &std::path::Path, name: &str, st: &brittle_ensemble::specimen_file::SpecimenStudy, def: &brittle_core::specimen::SpecimenDef, axes: &[String], all: &[(brittle_ensemble::specimen_file::SpecimenRecord, Option<(Built, SpecimenResult)>)], p: &str, quick: bool, started: f64, from_journal: usize) -> Result<u8, Failure> {
    use brittle_report::specimen::{quantity_vs_axis_svg, runs_frame, summarise, summary_frame};
    use brittle_report::tables::write_frame;
    let fail = |e: String| Failure { code: 1, message: e };
    let rows: Vec<&brittle_ensemble::specimen_file::SpecimenRecord> = all.iter().map(|(rec, _)| rec).collect();
    let mut df = runs_frame(&rows, axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "runs", &mut df).map_err(|e| fail(e.to_string()))?;
    let cells = summarise(&rows);
    let mut sf = summary_frame(&cells, axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "summary", &mut sf).map_err(|e| fail(e.to_string()))?;
    if let (Some(axis), Some(first)) = (axes.first(), cells.first()) {
        for (q, ..) in first.quantities.iter().filter(|q| q.0.ends_with("mean_velocity_m_s") || q.0.ends_with("peak_force_n") || q.0.ends_with(".max")) {
            if let Ok(svg) = quantity_vs_axis_svg(&cells, axis, q, &format!("{name}: {q} against {axis}")) {
                write_atomic(&dir.join(format!("{q}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
            }
        }
    }
    for (rec, picture) in all {
        if let Some((b, r)) = picture {
            if let Some(state) = &r.final_state {
                let title = format!("{name}: {} — {}, {} broken", if rec.sweep.is_empty() { "regular grid".to_string() } else { rec.sweep.join(", ") }, r.status, r.broken_bonds);
                let pic = crack_svg(&thinned(state), &title, 900.0, &marks(b));
                write_atomic(&dir.join(format!("crack-P{}.svg", rec.sweep_index)), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
            }
        }
    }
    let mut manifest = crate::study_cmd::manifest_of(st, p, quick, started);
    // The specimen as the study ran it (the file's values, `[quick.set]` applied).
    manifest["specimen_as_run"] = serde_json::json!(def);
    manifest["summary"] = serde_json::json!(cells);
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    println!("{name}: {} runs ({from_journal} from the journal) → {}", all.len(), dir.display());
    for c in &cells {
        let shown: Vec<String> = c.quantities.iter().filter(|q| q.0.ends_with("mean_velocity_m_s") || q.0.ends_with("peak_force_n")).filter_map(|q| Some(format!("{} {:.4e}", q.0, q.2?))).collect();
        println!("  {} r̃Δ/l0 = {}: {} of {} propagated; {}", if c.sweep.is_empty() { String::new() } else { c.sweep.join(", ") }, c.level, c.propagated, c.runs, shown.join(", "));
    }
    let bad = all.iter().filter(|(rec, _)| rec.result.status.is_failure()).count();
    Ok(if bad > 0 { 1 } else { 0 })
}
