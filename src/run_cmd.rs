//! `brittle run SCENE --out DIR` and `brittle replay OUT RUN-ID`: one run with its pictures
//! (`run.json`, `crack.svg`, `front.svg`, `energy.svg`) and, when asked, VTK frames
//! (`frames/frame-NNNNN.vtp`, `run.pvd`).
//!
//! `--frames N` spaces N frames evenly over the run, so the run goes twice: once to learn how
//! long it is, once with frames (runs are deterministic, so both give the same result; the
//! second is checked against the first). A run without frames copies no state.

use crate::Failure;
use brittle_core::{run_strip_in, RunResult, Scene};
use brittle_report::vtk::VtpSink;
use brittle_report::write_atomic;
use std::path::Path;

/// How many frames, or how often.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FramePlan {
    /// No frames.
    None,
    /// N frames evenly over the run (first at release, last at the end).
    Count(usize),
    /// One frame every S seconds of simulated time, from release.
    Every(f64),
}

impl FramePlan {
    /// The frame times of a run of `steps` steps of `dt_s`: N on whole steps, as the time loop
    /// computes them (t = step·Δt), so the last falls exactly on the last step; or one every S
    /// seconds up to the end.
    pub fn times_s(&self, steps: u64, dt_s: f64) -> Vec<f64> {
        match *self {
            FramePlan::None => Vec::new(),
            FramePlan::Count(n) => {
                let last = steps.saturating_sub(1);
                let step_of = |k: usize| if n == 1 { last } else { (k as u64 * last) / (n as u64 - 1) };
                let mut at: Vec<u64> = (0..n).map(step_of).collect();
                at.dedup();
                at.into_iter().map(|s| s as f64 * dt_s).collect()
            }
            FramePlan::Every(s) => (0..).map(|k| k as f64 * s).take_while(|&t| t <= steps as f64 * dt_s).collect(),
        }
    }
}

/// Run `scene` (keeping history and final state) and write its pictures and frames into `dir`;
/// `identity` names the run in every caption.
pub fn run_with_outputs(scene: &Scene, dir: &Path, identity: &str, frames: FramePlan) -> Result<RunResult, Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("{}: cannot create the output folder: {e}", dir.display())))?;
    let mut sc = scene.clone();
    sc.keep_final_state = true;
    sc.keep_history = true;
    let pool = brittle_ensemble::pool::for_bonds(crate::scene_bonds(&sc));
    let first = run_strip_in(&sc, None, pool).map_err(|e| Failure::input(format!("{identity}: {e}")))?;
    let times = frames.times_s(first.steps, first.dt_s);
    let r = if times.is_empty() {
        first
    } else {
        let lat = brittle_core::strip::build_lattice(&sc, &sc.grid).map_err(|e| fail(e.to_string()))?;
        let mut sink = VtpSink::new(dir, &lat, sc.material, times).map_err(|e| fail(e.to_string()))?;
        let second = run_strip_in(&sc, Some(&mut sink), pool).map_err(|e| fail(e.to_string()))?;
        if let Some(e) = &second.frames_error {
            return Err(fail(format!("{}: frames: {e}", dir.display())));
        }
        if second.tip_x_m != first.tip_x_m || second.steps != first.steps || second.v_m_s.map(f64::to_bits) != first.v_m_s.map(f64::to_bits) {
            return Err(fail(format!("{identity}: the run with frames differs from the run without: the solver is not deterministic")));
        }
        sink.finish().map_err(|e| fail(e.to_string()))?;
        second
    };
    write_pictures(&r, dir, identity)?;
    Ok(r)
}

/// `run.json`, `crack.svg`, `front.svg`, `energy.svg` of a finished run.
pub fn write_pictures(r: &RunResult, dir: &Path, identity: &str) -> Result<(), Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    let mut slim = r.clone();
    let state = slim.final_state.take();
    let json = serde_json::to_string_pretty(&slim).map_err(|e| fail(e.to_string()))?;
    write_atomic(&dir.join("run.json"), json.as_bytes()).map_err(|e| fail(e.to_string()))?;
    let v = r.v_over_c2.map(|v| format!("v/c2 = {v:.4}")).unwrap_or_else(|| "no velocity".into());
    let caption = format!("{identity}: {}, {}, {v}", r.status, if r.branched { format!("{} paths at the window's end", r.branches) } else { "one path".into() });
    if let Some(state) = &state {
        let svg = brittle_report::crack_svg::crack_svg(state, &caption, 1200.0, &[]);
        write_atomic(&dir.join("crack.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    let svg = brittle_report::run_plots::front_svg(r, identity).map_err(fail)?;
    write_atomic(&dir.join("front.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    if let Some(h) = &r.history {
        let svg = brittle_report::run_plots::energy_svg(h, r, identity).map_err(fail)?;
        write_atomic(&dir.join("energy.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    }
    Ok(())
}

/// `brittle replay OUT RUN-ID`: re-run one run of a finished study from its journal entry,
/// check it bit for bit against the journal, and write its pictures into `OUT/runs/RUN-ID/`.
pub fn replay(out: &Path, id: &str, frames: FramePlan) -> Result<u8, Failure> {
    use brittle_ensemble::journal::Journal;
    let o = out.display().to_string();
    let manifest_path = out.join("manifest.json");
    let text = crate::read(&manifest_path)?;
    let m: serde_json::Value = serde_json::from_str(&text).map_err(|e| Failure::input(format!("{}: not a study manifest: {e}", manifest_path.display())))?;
    if m["study"]["kind"].as_str() == Some("specimen") {
        return crate::specimen_study_cmd::replay(out, id, frames, &m);
    }
    if let Some(kind) = m["study"]["kind"].as_str() {
        return Err(Failure::input(format!(
            "{}: study.kind: a {kind} study's manifest; replay re-runs the runs of a strip or specimen study's journal, and a {kind} study writes its own pictures (crack.svg) when it runs: `brittle study {}`",
            manifest_path.display(),
            m["study_file"].as_str().unwrap_or("FILE")
        )));
    }
    let study: brittle_ensemble::study::Study = serde_json::from_value(m["study"].clone())
        .map_err(|e| Failure::input(format!("{}: study: not a strip study's manifest: {e}", manifest_path.display())))?;
    let path = m["study_file"].as_str().unwrap_or(&o).to_string();
    let plan = study.plan(&path).map_err(|e| Failure::input(e.to_string()))?;
    let run = plan.runs.iter().find(|r| r.id == id).ok_or_else(|| {
        let some: Vec<&str> = plan.runs.iter().take(3).map(|r| r.id.as_str()).collect();
        Failure::input(format!("{o}: {id}: no such run in this study (ids look like {})", some.join(", ")))
    })?;
    let recorded = Journal::read(out, &plan.settings_hash)
        .into_iter()
        .find(|r| r.id == id)
        .ok_or_else(|| Failure::input(format!("{o}/journal.jsonl: {id}: not in the journal of this code version (rerun the study first)")))?;
    let keys = study.scene_at(&plan.sweep, run.sweep, run.level, run.crack, &path).map_err(|e| Failure::input(e.to_string()))?;
    let built = keys.build(&path, Some(run.key)).map_err(|e| Failure::input(e.to_string()))?;
    let dir = out.join("runs").join(id);
    let identity = format!("{} {id} (r̃Δ/l0 = {}, realisation {}, seed {:#x}, crack {})", study.name, run.level, run.realisation, run.key.seed(), run.crack);
    let r = run_with_outputs(&built.scene, &dir, &identity, frames)?;
    let want = recorded.result.ok_or_else(|| Failure::input(format!("{o}: {id}: the journal has no result for this run ({})", recorded.status)))?;
    let same = r.status == want.status
        && r.steps == want.steps
        && r.tip_t_s == want.tip_t_s
        && r.tip_x_m == want.tip_x_m
        && r.v_m_s.map(f64::to_bits) == want.v_m_s.map(f64::to_bits)
        && r.ledger_closure.to_bits() == want.ledger_closure.to_bits()
        && r.broken_bonds == want.broken_bonds;
    let v = |x: Option<f64>| x.map(|v| format!("{v:.17e}")).unwrap_or_else(|| "—".into());
    println!("{id}: replayed {} v/c2 = {} steps {} | journal {} v/c2 = {} steps {} → {}", r.status, v(r.v_over_c2), r.steps, want.status, v(want.v_over_c2), want.steps, dir.display());
    if !same {
        return Err(Failure { code: 1, message: format!("{id}: the replay differs from the journal entry") });
    }
    println!("identical to the journal entry, bit for bit");
    Ok(0)
}
