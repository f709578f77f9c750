//! `brittle run` and `brittle check` of a specimen file (`scene = "specimen"`): the result by
//! measurement name (`--json`: all of it), and with `--out DIR` the crack picture with the
//! domain, its cut-outs, pre-cracks and boundary regions drawn, and `run.json`.

use crate::Failure;
use brittle_core::specimen::run::{Measured, SpecimenRun};
use crate::run_cmd::FramePlan;
use brittle_core::specimen::{run_specimen, run_specimen_pictured, Built, SpecimenResult};
use brittle_report::crack_svg::{crack_svg, Mark};
use brittle_report::kalthoff::thinned;
use brittle_report::write_atomic;
use std::path::PathBuf;

fn load(text: &str, p: &str) -> Result<Built, Failure> {
    brittle_ensemble::specimen_file::load(text, p).map_err(|e| Failure::input(e.to_string()))
}

/// What the picture points out: the outline and cut-outs, the pre-cracks, and where each
/// support, load and striker acts (at its region's centroid).
pub(crate) fn marks(b: &Built) -> Vec<Mark> {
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

/// A speed with its ratio to the bulk's c2 and, where the lattice has one, to the lattice's own.
fn speed(v_m_s: f64, c2_m_s: f64, c2_lattice_m_s: Option<f64>) -> String {
    let lattice = c2_lattice_m_s.filter(|c| c.is_finite() && *c > 0.0).map(|c| format!(", {:.4} of the lattice's c2", v_m_s / c)).unwrap_or_default();
    format!("{v_m_s:.0} m/s (v/c2 = {:.4}{lattice})", v_m_s / c2_m_s)
}

fn measurement_line(m: &Measured, c2_m_s: f64, c2_lattice_m_s: Option<f64>) -> String {
    match m {
        Measured::Crack { name, crack } => {
            let a = crack.path.angle_deg.map(|v| format!("{v:.1}°")).unwrap_or_else(|| "—".into());
            let v = crack.mean_velocity_m_s.map(|v| speed(v, c2_m_s, c2_lattice_m_s)).unwrap_or_else(|| "—".into());
            let t = crack.path.initiation_s.map(|t| format!("{:.2} µs", t * 1e6)).unwrap_or_else(|| "—".into());
            let window = crack.window.as_ref().map(|w| match w.velocity_m_s {
                Some(v) => format!("; over its window {:.3}–{:.3} m: {}", w.from_m, w.to_m, speed(v, c2_m_s, c2_lattice_m_s)),
                None => format!("; its window {:.3}–{:.3} m {}", w.from_m, w.to_m, if w.crossed { "crossed too fast to fit" } else { "not crossed" }),
            }).unwrap_or_default();
            format!("crack {name}: {} bonds, initiation {t}, front {:.2} mm past the tip, length {:.2} mm, angle {a}, mean front speed {v}{window}", crack.path.bonds, crack.front_past_tip_m * 1e3, crack.path.length_m * 1e3)
        }
        Measured::BeamStrain { name, strain } => format!("beam strain {name}: {} beams, max {:.4e} at ({:.4e}, {:.4e}) m, mean {:.4e}", strain.beams, strain.max, strain.max_at_m[0], strain.max_at_m[1], strain.mean),
        Measured::Striker { name, series } => format!("striker {name}: impulse {:.4e} N·s, final velocity {:.4} m/s, {} samples", series.impulse_n_s, series.final_velocity_m_s, series.t_s.len()),
        Measured::Reaction { name, series } => format!("reaction {name}: peak {:.4e} at {:.2} µs, {} samples", series.peak_force_n, series.peak_t_s * 1e6, series.t_s.len()),
    }
}

/// `brittle run` of a specimen file; with `out`, its picture, `run.json` and the frames asked for.
pub fn run(text: &str, p: &str, json: bool, out: Option<PathBuf>, frames: FramePlan) -> Result<u8, Failure> {
    let b = load(text, p)?;
    let r = match &out {
        Some(dir) => run_with_outputs(&b, dir, p, frames)?,
        None => run_specimen(&b, false, brittle_ensemble::pool::for_bonds(b.lattice.bonds()), &brittle_core::stability::NoMemo).map_err(|e| Failure::input(format!("{p}: {e}")))?,
    };
    let mut r = r;
    r.final_state = None;
    if json {
        println!("{}", serde_json::to_string_pretty(&r).unwrap_or_default());
    } else {
        println!(
            "{p}: specimen {} on a {} grid ({} particles, {} bonds, {} grid nodes cut away)\n  status {}, stopped by {}, Ψ0 = {:.4e} J/m³, dt = {:.3e} s (dt_crit {:.3e} s), {} steps, {} broken ({} off-crack), ledger closure {:.1e}, {:.2} s",
            r.name, r.lattice.name(), r.particles, r.bonds, r.removed_nodes, r.status, serde_json::to_value(r.stopped_by).ok().and_then(|v| v.as_str().map(str::to_string)).unwrap_or_default(), r.psi0, r.dt_s, r.dt_crit_s, r.steps, r.broken_bonds, r.off_crack_broken, r.max_ledger_closure, r.wall_s
        );
        for m in &r.measurements {
            println!("  {}", measurement_line(m, r.c2_m_s, Some(r.c2_lattice_m_s)));
        }
        // A reaction's load-line compliance before the first break, fitted over a stated window.
        let first_break = r.measurements.iter().filter_map(|m| match m {
            Measured::Crack { crack, .. } => crack.path.initiation_s,
            _ => None,
        }).fold(r.breaks.as_ref().and_then(|v| v.first()).map_or(f64::INFINITY, |b| b.t_s), f64::min);
        for m in &r.measurements {
            if let Measured::Reaction { name, series } = m {
                if let Some(f) = series.stiffness_before(first_break) {
                    println!(
                        "  reaction {name}: load-line secant stiffness {:.4e} N/m, E·B·u/F = {:.2} (F = k·u by least squares over its {} samples from {:.1} to {:.1} µs, the second half of the time before the first break)",
                        f.n_per_m, b.material.e_pa * b.def.material.thickness_m / f.n_per_m, f.samples, f.from_s * 1e6, f.to_s * 1e6
                    );
                }
            }
        }
    }
    Ok(if r.status.is_failure() { 1 } else { 0 })
}

/// Run `b` keeping its final state and write its picture, `run.json` and, when asked, VTK
/// frames into `dir` (`frames/*.vtp`, `run.pvd`); `identity` names it in the picture. With
/// `--frames N` the run goes twice, once to learn its length and once with the frames, and the
/// second must equal the first (runs are deterministic).
pub(crate) fn run_with_outputs(b: &Built, dir: &std::path::Path, identity: &str, frames: FramePlan) -> Result<SpecimenResult, Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    let pool = brittle_ensemble::pool::for_bonds(b.lattice.bonds());
    let memo = brittle_core::stability::NoMemo;
    let first = run_specimen_pictured(b, None, pool, &memo).map_err(|e| Failure::input(format!("{identity}: {e}")))?;
    let times = frames.times_s(first.steps, first.dt_s);
    let r = if times.is_empty() {
        first
    } else {
        let mut sink = brittle_report::vtk::VtpSink::new(dir, &b.lattice, b.material, times).map_err(|e| fail(e.to_string()))?;
        let second = run_specimen_pictured(b, Some(&mut sink), pool, &memo).map_err(|e| fail(e.to_string()))?;
        if let Some(e) = &second.frames_error {
            return Err(fail(format!("{}: frames: {e}", dir.display())));
        }
        if (second.steps, second.broken_bonds, second.status, second.ledger) != (first.steps, first.broken_bonds, first.status, first.ledger) {
            return Err(fail(format!("{identity}: the run with frames differs from the run without: the solver is not deterministic")));
        }
        sink.finish().map_err(|e| fail(e.to_string()))?;
        second
    };
    write_outputs(b, &r, identity, dir)?;
    Ok(r)
}

fn write_outputs(b: &Built, r: &SpecimenResult, p: &str, dir: &std::path::Path) -> Result<(), Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("{}: cannot create the folder: {e}", dir.display())))?;
    if let Some(state) = &r.final_state {
        let title = format!("{p}: {} — {} broken, {}", if r.name.is_empty() { "specimen" } else { &r.name }, r.broken_bonds, r.status);
        let pic = crack_svg(&thinned(state), &title, 900.0, &marks(b));
        write_atomic(&dir.join("crack.svg"), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    let cracks: Vec<(&str, &brittle_core::specimen::run::CrackMeasure)> = r.measurements.iter().filter_map(|m| match m {
        brittle_core::specimen::run::Measured::Crack { name, crack } => Some((name.as_str(), crack)),
        _ => None,
    }).collect();
    for (name, c) in &cracks {
        let Some(front) = &c.front else { continue };
        let end = front.along_m.last().copied();
        let f = brittle_report::run_plots::CrackFront {
            t_s: &front.t_s,
            along_m: &front.along_m,
            // The start, from the front's last position and how far it ran past it.
            start_m: end.map_or(0.0, |e| e - c.front_past_tip_m),
            t_end_s: r.steps as f64 * r.dt_s,
            window_m: c.window.as_ref().map(|w| (w.from_m, w.to_m)),
            window_velocity_m_s: c.window.as_ref().and_then(|w| w.velocity_m_s),
        };
        let heading = format!("{}: {} bonds", r.status, c.path.bonds);
        let svg = brittle_report::run_plots::crack_front_svg(&f, &heading, &format!("{p}: crack {name}")).map_err(fail)?;
        let file = if cracks.len() == 1 { "front.svg".to_string() } else { format!("front-{name}.svg") };
        write_atomic(&dir.join(file), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    if let Some(h) = &r.history {
        let svg = brittle_report::run_plots::ledger_svg(h, r.ledger.initial_j, r.max_ledger_closure, &format!("{p}: energy ledger")).map_err(fail)?;
        write_atomic(&dir.join("energy.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    let mut lean = r.clone();
    lean.final_state = None;
    lean.history = None;
    write_atomic(&dir.join("run.json"), serde_json::to_string_pretty(&lean).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))
}

/// `brittle check` of a specimen file: what it builds, and the step it will take.
pub fn check(text: &str, p: &str) -> Result<u8, Failure> {
    let b = load(text, p)?;
    let (dt_crit, dt) = time_step(&b, p)?;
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
    let secs = run_seconds(&b, dt);
    println!("  estimated at most {} on one core (its steps at {:.0e} bond-steps/s; a crack or arrest that stops it sooner takes less)", crate::human_seconds(secs), brittle_ensemble::estimate::BOND_STEPS_PER_S);
    Ok(0)
}

/// A rough wall time of one run of the specimen file `text` on one core, to its time limit, s:
/// its bonds times its steps at the step's measured rate.
pub fn estimated_seconds(text: &str, p: &str) -> Result<f64, Failure> {
    let b = load(text, p)?;
    let (_, dt) = time_step(&b, p)?;
    Ok(run_seconds(&b, dt))
}

/// The specimen's Δt_crit and the run's Δt, s.
fn time_step(b: &Built, p: &str) -> Result<(f64, f64), Failure> {
    let exp = SpecimenRun::new(b, false).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    let dt_crit = brittle_core::pipeline::critical_time_step(&exp);
    let dt = brittle_core::pipeline::choose_time_step(b.time_step, dt_crit).map_err(|e| Failure::input(format!("{p}: numerics.dt_fraction: {e}")))?;
    Ok((dt_crit, dt))
}

/// One run's bonds times its steps to the time limit at the step's measured rate, s.
fn run_seconds(b: &Built, dt: f64) -> f64 {
    b.lattice.bonds() as f64 * (b.def.stop.time_s / dt).ceil() / brittle_ensemble::estimate::BOND_STEPS_PER_S
}
