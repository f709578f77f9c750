//! `brittle study` of a hammer study file (`kind = "hammer"`): one run with its series, plots
//! and manifest, or with a `[sweep]`, one run per sweep point on the pool and a conventions
//! table that sets each against the paper's numbers.

use crate::study_cmd::{manifest_of, output_dir, unix_now};
use crate::Failure;
use brittle_ensemble::hammer_file::HammerKeys;
use brittle_report::tables::write_frame;
use brittle_report::write_atomic;
use indicatif::{ProgressBar, ProgressDrawTarget};
use std::path::PathBuf;

/// The drop-hammer study: one run, its series, plots and manifest.
pub fn hammer(text: &str, p: &str, out: Option<PathBuf>, threads: usize, quick: bool) -> Result<u8, Failure> {
    let keys = HammerKeys::parse(text, p).map_err(|e| Failure::input(e.to_string()))?;
    if !keys.sweep.is_empty() {
        return hammer_sweep(&keys, p, out, threads, quick);
    }
    let stem = std::path::Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "hammer".into());
    let name = if quick { format!("{stem}-quick") } else { stem };
    let dir = output_dir(out, &name)?;
    let started = unix_now();
    let scene = keys.scene(quick);
    let spinner = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
    spinner.set_message(format!("{name}: hammer on a {}-particle span", scene.nx));
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    // One run: its step on every core when the beam is large enough to gain (the same bits as on
    // one); the beam's bonds are about two per particle.
    let rows = (scene.height_m / (scene.length_m / (scene.nx.max(2) - 1) as f64)).round() as usize + 1;
    let r = brittle_core::hammer::run_hammer_in(&scene, brittle_ensemble::pool::for_bonds(2 * scene.nx * rows)).map_err(|e| Failure::input(format!("{p}: {e}")))?;
    spinner.finish_and_clear();
    let fail = |e: String| Failure { code: 1, message: e };
    let mut crack = brittle_report::hammer::crack_frame(&r).map_err(|e| fail(e.to_string()))?;
    write_frame(&dir, "crack-length", &mut crack).map_err(|e| fail(e.to_string()))?;
    let mut series = brittle_report::hammer::hammer_frame(&r).map_err(|e| fail(e.to_string()))?;
    write_frame(&dir, "hammer", &mut series).map_err(|e| fail(e.to_string()))?;
    let mut bursts = brittle_report::hammer::bursts_frame(&r).map_err(|e| fail(e.to_string()))?;
    write_frame(&dir, "bursts", &mut bursts).map_err(|e| fail(e.to_string()))?;
    let title = format!("{name}: drop-hammer three-point bend, {} particles along the span", scene.nx);
    let svg = brittle_report::hammer::crack_growth_svg(&r, &title).map_err(fail)?;
    write_atomic(&dir.join("crack-growth.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    let pic = brittle_report::crack_svg::crack_svg(&r.final_state, &format!("{name}: {}", r.status), 1200.0, &hammer_marks(&r));
    write_atomic(&dir.join("crack.svg"), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
    let h = brittle_core::hammer::crack_history(&r.tip_t_s, &r.tip_len_m, r.spacing_m, r.c2_m_s);
    let mut result = r.clone();
    result.final_state = Default::default();
    let mut manifest = manifest_of(&keys, p, quick, started);
    manifest["history"] = serde_json::json!(h);
    manifest["result"] = serde_json::json!(result);
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    let c2 = r.c2_m_s;
    let f = |v: Option<f64>| v.map(|v| format!("{:.3}·c2", v / c2)).unwrap_or_else(|| "—".into());
    println!(
        "{name}: {} — initiation {}, average speed {}, bursts {} ({} bursts), first departure {} after initiation; {} broken ({} off the crack), ledger closure {:.1e} → {}",
        r.status,
        h.initiation_s.map(|t| format!("{:.1} µs", t * 1e6)).unwrap_or_else(|| "none".into()),
        f(h.average_speed_m_s),
        f(h.burst_speed_m_s),
        h.bursts,
        h.first_departure_after_initiation_s.map(|t| format!("{:.1} µs", t * 1e6)).unwrap_or_else(|| "—".into()),
        r.broken_bonds,
        r.off_crack_broken,
        r.max_ledger_closure,
        dir.display()
    );
    Ok(if r.status.is_failure() { 1 } else { 0 })
}

/// Marks of the hammer picture: the notch, the rollers, the hammer's contact.
fn hammer_marks(r: &brittle_core::hammer::HammerResult) -> Vec<brittle_report::crack_svg::Mark> {
    use brittle_report::crack_svg::Mark;
    let st = &r.final_state;
    let xmax = st.x_m.iter().cloned().fold(0.0, f64::max);
    let mut marks = vec![Mark::Segment { from_m: (0.5 * xmax, 0.0), to_m: (0.5 * xmax, r.a0_m), label: format!("notch a0 = {:.1} mm", r.a0_m * 1e3) }];
    for &p in &r.support_particles {
        marks.push(Mark::Point { x_m: st.x_m[p as usize], y_m: st.y_m[p as usize], label: "roller".into(), below: true });
    }
    if let (Some(&a), Some(&b)) = (r.contact_particles.first(), r.contact_particles.last()) {
        let x = 0.5 * (st.x_m[a as usize] + st.x_m[b as usize]);
        marks.push(Mark::Point { x_m: x, y_m: st.y_m[a as usize], label: format!("hammer ({} particles)", r.contact_particles.len()), below: false });
    }
    marks
}


/// A hammer study with a `[sweep]`: every point on the pool, a conventions table against the
/// paper, and a crack-growth plot and crack picture per point.
fn hammer_sweep(keys: &HammerKeys, p: &str, out: Option<PathBuf>, threads: usize, quick: bool) -> Result<u8, Failure> {
    use brittle_report::hammer::ConventionRow;
    use rayon::prelude::*;
    let sweep = brittle_ensemble::sweep::Sweep::from_table(&keys.sweep, p).map_err(|e| Failure::input(e.to_string()))?;
    let points: Vec<HammerKeys> = (0..sweep.len()).map(|k| keys.at(k, p)).collect::<Result<_, _>>().map_err(|e| Failure::input(e.to_string()))?;
    let stem = std::path::Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "hammer".into());
    let name = if quick { format!("{stem}-quick") } else { stem };
    let dir = output_dir(out, &name)?;
    let started = unix_now();
    let bar = ProgressBar::with_draw_target(Some(points.len() as u64), ProgressDrawTarget::stderr());
    bar.set_message(format!("{name}: {} hammer runs", points.len()));
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let results: Vec<_> = pool.install(|| {
        points
            .par_iter()
            .with_max_len(1)
            .map(|k| {
                let r = brittle_core::hammer::run_hammer(&k.scene(quick));
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let fail = |e: String| Failure { code: 1, message: e };
    let mut rows = Vec::new();
    let mut histories = Vec::new();
    for (k, r) in results.into_iter().enumerate() {
        let r = r.map_err(|e| Failure::input(format!("{p}: sweep ({}): {e}", sweep.label(k))))?;
        let h = brittle_core::hammer::crack_history(&r.tip_t_s, &r.tip_len_m, r.spacing_m, r.c2_m_s);
        let c2 = r.c2_m_s;
        rows.push(ConventionRow {
            sweep: sweep.shown(k),
            status: r.status,
            initiation_us: h.initiation_s.map(|t| t * 1e6),
            burst_over_c2: h.burst_speed_m_s.map(|v| v / c2),
            average_over_c2: h.average_speed_m_s.map(|v| v / c2),
            first_departure_us: h.first_departure_after_initiation_s.map(|t| t * 1e6),
            bursts: h.bursts as u32,
            broken: r.broken_bonds,
            off_crack: r.off_crack_broken,
            wall_s: r.wall_s,
        });
        let title = format!("{name}: {}", sweep.label(k));
        let svg = brittle_report::hammer::crack_growth_svg(&r, &title).map_err(fail)?;
        write_atomic(&dir.join(format!("crack-growth-S{k}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        let pic = brittle_report::crack_svg::crack_svg(&r.final_state, &format!("{title}: {}", r.status), 1200.0, &hammer_marks(&r));
        write_atomic(&dir.join(format!("crack-S{k}.svg")), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
        histories.push(serde_json::json!({ "sweep": sweep.label(k), "history": h, "status": r.status }));
    }
    let mut df = brittle_report::hammer::conventions_frame(&rows, &sweep.names()).map_err(|e| fail(e.to_string()))?;
    write_frame(&dir, "conventions", &mut df).map_err(|e| fail(e.to_string()))?;
    let mut manifest = manifest_of(keys, p, quick, started);
    manifest["points"] = serde_json::json!(histories);
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    let bad = rows.iter().filter(|r| r.status.is_failure()).count();
    println!("{name}: {} sweep points ({bad} unstable) → {}", rows.len(), dir.display());
    Ok(if bad > 0 { 1 } else { 0 })
}
