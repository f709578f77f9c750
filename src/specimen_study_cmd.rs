//! `brittle study` of a specimen study file (`kind = "specimen"`), whole or one shard of it,
//! and `brittle merge` of its shards: every run on the pool, each appended to the journal as
//! it ends (a rerun resumes; `--fresh` starts over), then the run and summary tables, each
//! quantity against the first sweep axis, a crack picture per sweep point (its regular grid)
//! and the manifest. A shard writes only its journal and `shard-K-of-N.json`; the merge checks
//! that every shard ran the same study file, specimen and code, and writes what one machine
//! would have written.

use crate::specimen_cmd::marks;
use crate::Failure;
use brittle_core::specimen::{run_specimen, Built, SpecimenDef, SpecimenResult};
use brittle_ensemble::journal::{journal_path, Journal};
use brittle_ensemble::specimen_file::{SpecimenRecord, SpecimenRunKey, SpecimenStudy};
use brittle_report::crack_svg::crack_svg;
use brittle_report::kalthoff::thinned;
use brittle_report::write_atomic;
use std::path::{Path, PathBuf};

/// Seconds between progress lines in `progress.log` (and on stderr off a terminal).
const PROGRESS_EVERY_S: f64 = 10.0;

/// A study file read and planned: the specimen read once, so every run, the fingerprint and
/// the manifest use the same values.
struct Prepared {
    st: SpecimenStudy,
    def: SpecimenDef,
    sp: String,
    runs: Vec<SpecimenRunKey>,
    axes: Vec<String>,
    hash: String,
    name: String,
    p: String,
    quick: bool,
}

impl Prepared {
    fn new(text: &str, p: &str, quick: bool) -> Result<Self, Failure> {
        let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
        let base = SpecimenStudy::parse(text, p).map_err(input)?;
        if quick {
            base.plan(p, false).map_err(input)?;
        }
        let st = if quick { base.quick() } else { base };
        let (def, sp) = st.base(p, quick).map_err(input)?;
        let runs = st.plan_of(&def, &sp, p).map_err(input)?;
        let axes = st.axes(p).map_err(input)?.names();
        let hash = st.settings_hash(&def, quick);
        let stem = Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "specimen".into());
        let name = if quick { format!("{stem}-quick") } else { stem };
        Ok(Prepared { st, def, sp, runs, axes, hash, name, p: p.to_string(), quick })
    }

    /// Run `run`, keeping its final state for a picture.
    fn one(&self, run: &SpecimenRunKey, picture: bool, pool: &dyn brittle_core::pool::Pool) -> Result<(SpecimenRecord, Built, SpecimenResult), String> {
        let p = &self.p;
        let b = self.st.build_run(&self.def, &self.sp, p, run).map_err(|e| e.to_string())?;
        let r = run_specimen(&b.built, picture, pool, &brittle_core::stability::NoMemo).map_err(|e| format!("{p}: {}: {e}", run.id))?;
        let mut lean = r.clone();
        lean.final_state = None;
        let rec = SpecimenRecord {
            settings_hash: self.hash.clone(),
            id: run.id.clone(),
            sweep_index: run.sweep_index,
            sweep: run.sweep.clone(),
            level: run.key.level,
            level_realised: b.level_realised,
            realisation: run.key.index,
            seed: run.key.seed(),
            code_version: brittle_ensemble::schedule::CODE_VERSION.to_string(),
            result: lean,
        };
        Ok((rec, b.built, r))
    }

    /// The runs of shard `k` of `n` (every run equally dear: a study's specimen is one size
    /// but where a sweep changes its grid), or all.
    fn mine(&self, shard: Option<(usize, usize)>) -> Vec<SpecimenRunKey> {
        match shard {
            Some((k, n)) => brittle_ensemble::shard::balanced(&vec![1.0; self.runs.len()], k, n).into_iter().map(|i| self.runs[i].clone()).collect(),
            None => self.runs.clone(),
        }
    }
}

/// A record with the picture of its run, when it has one.
type Done = (SpecimenRecord, Option<(Built, SpecimenResult)>);

/// `brittle study` of a specimen study file, or with `shard` one shard of it.
pub fn study(text: &str, p: &str, out: Option<PathBuf>, threads: usize, quick: bool, fresh: bool, shard: Option<(usize, usize)>) -> Result<u8, Failure> {
    let pr = Prepared::new(text, p, quick)?;
    let dir = crate::study_cmd::output_dir(out, &pr.name)?;
    let _lock = crate::guard::lock_folder(&dir, shard)?;
    let jpath = journal_path(&dir, shard);
    let mine = pr.mine(shard);
    let (done, journal) = open_journal(&jpath, fresh, &pr.hash, &mine)?;
    let started = crate::study_cmd::unix_now();
    if let Some(kn) = shard {
        write_shard_manifest(&dir, &pr, kn, &mine, started, false)?;
    }
    let label = match shard {
        Some((k, n)) => format!("{} shard {k}/{n}", pr.name),
        None => pr.name.clone(),
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let new = run_all(&pr, &mine, &done, journal, &pool, &dir, &label, shard.is_none())?;
    crate::guard::stopped(done.len() + new.len(), mine.len())?;
    let from_journal = done.len();
    if let Some((k, n)) = shard {
        write_shard_manifest(&dir, &pr, (k, n), &mine, started, true)?;
        let bad = new.iter().map(|(r, _)| r).chain(&done).filter(|r| r.result.status.is_failure()).count();
        println!("{label}: {} runs ({from_journal} from the journal) in {} → {} (merge with `brittle merge {}` once every shard is done)", mine.len(), jpath.display(), dir.display(), dir.display());
        return Ok(if bad > 0 { 1 } else { 0 });
    }
    let mut all = new;
    all.extend(with_pictures(&pr, done, &pool)?);
    write_study(&dir, &pr, &all, started, from_journal)
}

/// Run what `mine` holds and `done` does not, each appended to `journal` as it ends, with
/// progress on a terminal and in `progress.log`; `pictures`: keep the regular grids' states.
#[allow(clippy::too_many_arguments)]
fn run_all(pr: &Prepared, mine: &[SpecimenRunKey], done: &[SpecimenRecord], journal: Journal, pool: &rayon::ThreadPool, dir: &Path, label: &str, pictures: bool) -> Result<Vec<Done>, Failure> {
    use rayon::prelude::*;
    crate::guard::journaled();
    let done_ids: std::collections::HashSet<&str> = done.iter().map(|r| r.id.as_str()).collect();
    let todo: Vec<&SpecimenRunKey> = mine.iter().filter(|r| !done_ids.contains(r.id.as_str())).collect();
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::with_draw_target(Some(mine.len() as u64), if tty { indicatif::ProgressDrawTarget::stderr() } else { indicatif::ProgressDrawTarget::hidden() });
    bar.set_message(format!("{label}: {} runs", mine.len()));
    bar.set_position(done.len() as u64);
    let log = crate::study_cmd::ProgressLog::open(dir, tty);
    let say = |line: String| log.say(line);
    let clock = std::time::Instant::now();
    let last = std::sync::Mutex::new(0.0f64);
    let count = std::sync::atomic::AtomicUsize::new(done.len());
    if !done.is_empty() {
        say(format!("{label}: {} of {} runs from the journal", done.len(), mine.len()));
    }
    let journal = std::sync::Mutex::new(journal);
    let inner: &dyn brittle_core::pool::Pool = if todo.len() < pool.current_num_threads() { &brittle_ensemble::pool::RayonPool } else { &brittle_core::pool::Serial };
    let new: Vec<Result<Done, String>> = pool.install(|| {
        todo.par_iter()
            .with_max_len(1)
            .filter_map(|run| {
                if brittle_ensemble::schedule::stop_requested() {
                    return None;
                }
                Some((|| {
                // Pictures of each sweep point's regular grid.
                let picture = pictures && pr.st.pictured(run.key.level, run.key.index);
                let (rec, b, r) = pr.one(run, picture, inner)?;
                journal.lock().map_err(|e| e.to_string())?.append(&rec).map_err(|e| e.to_string())?;
                let n = count.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
                bar.inc(1);
                let secs = clock.elapsed().as_secs_f64();
                let mut l = last.lock().unwrap_or_else(|e| e.into_inner());
                if secs - *l >= PROGRESS_EVERY_S || n == mine.len() {
                    *l = secs;
                    say(format!("{label}: {n}/{} runs, {secs:.0} s elapsed; {} {}, {} broken", mine.len(), run.id, r.status, r.broken_bonds));
                }
                Ok((rec, picture.then_some((b, r))))
                })())
            })
            .collect()
    });
    bar.finish_and_clear();
    new.into_iter().collect::<Result<_, _>>().map_err(|e| Failure { code: 1, message: e })
}

/// `done` with the pictures of its regular grids: a picture's run taken from a journal is
/// redone for its final state (the same bits).
fn with_pictures(pr: &Prepared, done: Vec<SpecimenRecord>, pool: &rayon::ThreadPool) -> Result<Vec<Done>, Failure> {
    let mut out = Vec::new();
    for rec in done {
        let picture = if pr.st.pictured(rec.level, rec.realisation) {
            let run = pr.runs.iter().find(|r| r.id == rec.id).ok_or_else(|| Failure { code: 1, message: format!("{}: {} is not in the plan", pr.p, rec.id) })?;
            let (_, b, r) = pool.install(|| pr.one(run, true, &brittle_ensemble::pool::RayonPool)).map_err(|e| Failure { code: 1, message: e })?;
            Some((b, r))
        } else {
            None
        };
        out.push((rec, picture));
    }
    Ok(out)
}

/// The study's journal at `jpath` (removed first with `fresh`), opened for appending, and the
/// records in it of these settings and of `runs`.
fn open_journal(jpath: &Path, fresh: bool, hash: &str, runs: &[SpecimenRunKey]) -> Result<(Vec<SpecimenRecord>, Journal), Failure> {
    let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    if fresh {
        let _ = std::fs::remove_file(jpath);
    }
    let (done, report) = Journal::read_records_at::<SpecimenRecord>(jpath, hash).map_err(input)?;
    let (journal, repaired) = Journal::open_at(jpath).map_err(input)?;
    if repaired || report.truncated_tail {
        eprintln!("warning: {}: the last line was cut off (stopped while writing); dropped it, that run is redone", jpath.display());
    }
    let planned: std::collections::HashSet<&str> = runs.iter().map(|r| r.id.as_str()).collect();
    Ok((done.into_iter().filter(|r| planned.contains(r.id.as_str())).collect(), journal))
}

/// `shard-K-of-N.json`: what `brittle merge` needs to plan the study again and check it.
fn write_shard_manifest(dir: &Path, pr: &Prepared, (k, n): (usize, usize), mine: &[SpecimenRunKey], started: f64, finished: bool) -> Result<(), Failure> {
    let m = serde_json::json!({
        "kind": "specimen",
        "study_file": std::fs::canonicalize(&pr.p).map(|x| x.display().to_string()).unwrap_or_else(|_| pr.p.clone()),
        "quick": pr.quick,
        "settings_hash": pr.hash,
        "code_version": brittle_ensemble::schedule::CODE_VERSION,
        "shard": [k, n],
        "runs": mine.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
        "finished": finished,
        "start_unix_s": started,
        "machine": crate::study_cmd::machine(),
    });
    write_atomic(&dir.join(format!("shard-{k}-of-{n}.json")), serde_json::to_string_pretty(&m).unwrap_or_default().as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })
}

/// `brittle merge OUT` of a specimen study's `n` shards (their manifests already checked to
/// agree): the study file planned again, and refused if it, its specimen or this brittle's
/// code is not what the shards ran; every planned run exactly once; then the merged journal and
/// everything one machine writes.
pub fn merge(out: &Path, p: &str, quick: bool, hash: &str, n: usize, started: f64) -> Result<u8, Failure> {
    let o = out.display().to_string();
    let text = std::fs::read_to_string(p).map_err(|e| Failure::input(format!("{p}: cannot read the study file the shards ran: {e}")))?;
    let pr = Prepared::new(&text, p, quick)?;
    if pr.hash != hash {
        return Err(Failure::input(format!(
            "{o}: the shards' settings fingerprint {hash} is not this study's now ({}): the study file {p} or its specimen has changed since they ran, or this brittle is another code version ({}); merge with the files and the brittle that ran them",
            pr.hash,
            brittle_ensemble::schedule::CODE_VERSION
        )));
    }
    let _lock = crate::guard::lock_folder(out, None)?;
    let mut parts = Vec::new();
    for k in 1..=n {
        let jp = journal_path(out, Some((k, n)));
        let (recs, rep) = Journal::read_records_at::<SpecimenRecord>(&jp, hash).map_err(|e| Failure::input(e.to_string()))?;
        if rep.other_settings > 0 {
            return Err(Failure::input(crate::study_cmd::foreign_line(&jp, hash)));
        }
        parts.push((jp.file_name().unwrap_or_default().to_string_lossy().into_owned(), recs));
    }
    let planned: Vec<&str> = pr.runs.iter().map(|r| r.id.as_str()).collect();
    let records = brittle_ensemble::shard::merge_by_id(&planned, &parts, |r| r.id.as_str()).map_err(|e| Failure::input(format!("{o}: {e}")))?;
    crate::study_cmd::write_merged_journal(out, &records)?;
    let pool = rayon::ThreadPoolBuilder::new().build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let from_journal = records.len();
    let all = with_pictures(&pr, records, &pool)?;
    write_study(out, &pr, &all, started, from_journal)
}

fn write_study(dir: &Path, pr: &Prepared, all: &[Done], started: f64, from_journal: usize) -> Result<u8, Failure> {
    use brittle_report::specimen::{quantity_vs_axis_svg, runs_frame, summarise, summary_frame};
    use brittle_report::tables::write_frame;
    let (name, axes) = (&pr.name, &pr.axes);
    let fail = |e: String| Failure { code: 1, message: e };
    brittle_report::atomic::remove_stale_temps(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
    let rows: Vec<&SpecimenRecord> = all.iter().map(|(rec, _)| rec).collect();
    let mut df = runs_frame(&rows, axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "runs", &mut df).map_err(|e| fail(e.to_string()))?;
    let cells = summarise(&rows);
    let mut sf = summary_frame(&cells, axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "summary", &mut sf).map_err(|e| fail(e.to_string()))?;
    if let Some(q) = cells.first().and_then(|c| c.quantities.iter().find(|q| q.0.ends_with(".delta"))) {
        // A crack-speed study: each level's speed against the first level's at every Δ.
        // v/c_R of the runs that broke first at the tip; v/c2 of the lattice on the square grid,
        // whose orthotropy has no isotropic c_R.
        let name = q.0.trim_end_matches(".delta");
        let c_r = format!("{name}.v_over_c_r_from_tip");
        let has_c_r = cells.iter().any(|c| c.quantities.iter().any(|x| x.0 == c_r && x.1 > 0));
        let speed = if has_c_r { c_r } else { format!("{name}.v_over_c2_lattice_from_tip") };
        let mut tf = brittle_report::specimen::level_tests_frame(&rows, axes, &speed, pr.st.levels.first().copied()).map_err(|e| fail(e.to_string()))?;
        write_frame(dir, "level-tests", &mut tf).map_err(|e| fail(e.to_string()))?;
    }
    if let (Some(axis), Some(first)) = (axes.first(), cells.first()) {
        // A crack-speed study (`delta_opening`) plots its speed against the lattice's own c2 too.
        let speed_study = first.quantities.iter().any(|q| q.0.ends_with(".delta"));
        for (q, ..) in first.quantities.iter().filter(|q| q.0.ends_with("mean_velocity_m_s") || q.0.ends_with("window_v_over_c2") || q.0.ends_with("peak_force_n") || q.0.ends_with(".max") || (speed_study && (q.0.ends_with("_from_tip") || q.0.ends_with("first_break_at_tip")))) {
            if let Ok(svg) = quantity_vs_axis_svg(&cells, axis, q, &pr.st.level_name(), &format!("{name}: {q} against {axis}")) {
                write_atomic(&dir.join(format!("{q}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
            }
        }
    }
    for (rec, picture) in all {
        if let Some((b, r)) = picture {
            if let Some(state) = &r.final_state {
                // Under `level_of` the picture is the first level's first realisation, not a
                // regular grid: say which.
                let what = match (pr.st.level_key(), rec.sweep.is_empty()) {
                    (None, true) => "regular grid".to_string(),
                    (None, false) => rec.sweep.join(", "),
                    (Some(k), true) => format!("{k} = {}, realisation {}", rec.level, rec.realisation),
                    (Some(k), false) => format!("{}, {k} = {}, realisation {}", rec.sweep.join(", "), rec.level, rec.realisation),
                };
                let title = format!("{name}: {what} — {}, {} broken", r.status, r.broken_bonds);
                let pic = crack_svg(&thinned(state), &title, 900.0, &marks(b));
                write_atomic(&dir.join(format!("crack-P{}.svg", rec.sweep_index)), pic.as_bytes()).map_err(|e| fail(e.to_string()))?;
            }
        }
    }
    let mut manifest = crate::study_cmd::manifest_of(&pr.st, &pr.p, pr.quick, started);
    // The specimen as the study ran it (the file's values, `[quick.set]` applied).
    manifest["specimen_as_run"] = serde_json::json!(pr.def);
    manifest["summary"] = serde_json::json!(cells);
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    println!("{name}: {} ({from_journal} from the journal) → {}", crate::plural(all.len(), "run"), dir.display());
    for c in &cells {
        let shown: Vec<String> = c.quantities.iter().filter(|q| q.0.ends_with("mean_velocity_m_s") || q.0.ends_with("window_v_over_c2") || q.0.ends_with("peak_force_n")).filter_map(|q| Some(format!("{} {:.4e}", q.0, q.2?))).collect();
        println!("  {} {} = {}: {} of {} propagated; {}", if c.sweep.is_empty() { String::new() } else { c.sweep.join(", ") }, pr.st.level_name(), c.level, c.propagated, c.runs, shown.join(", "));
    }
    let bad = all.iter().filter(|(rec, _)| rec.result.status.is_failure()).count();
    Ok(if bad > 0 { 1 } else { 0 })
}

/// `brittle replay OUT RUN-ID` of a specimen study: the study planned again from its file (as
/// the manifest names it), the run rebuilt and run with its picture, `run.json` and the frames
/// asked for into `OUT/runs/RUN-ID/`, and checked against its journal line bit for bit (every
/// field but the wall time).
pub fn replay(out: &Path, id: &str, frames: crate::run_cmd::FramePlan, manifest: &serde_json::Value) -> Result<u8, Failure> {
    let o = out.display().to_string();
    let p = manifest["study_file"].as_str().unwrap_or_default().to_string();
    let text = std::fs::read_to_string(&p).map_err(|e| Failure::input(format!("{o}/manifest.json: study_file: cannot read {p}: {e}")))?;
    let pr = Prepared::new(&text, &p, manifest["quick"].as_bool().unwrap_or(false))?;
    let run = pr.runs.iter().find(|r| r.id == id).ok_or_else(|| {
        let some: Vec<&str> = pr.runs.iter().take(3).map(|r| r.id.as_str()).collect();
        Failure::input(format!("{o}: {id}: no such run in this study (ids look like {})", some.join(", ")))
    })?;
    let (recs, _) = Journal::read_records_at::<SpecimenRecord>(&journal_path(out, None), &pr.hash).map_err(|e| Failure::input(e.to_string()))?;
    let want = recs.into_iter().find(|r| r.id == id).ok_or_else(|| Failure::input(format!("{o}/journal.jsonl: {id}: not in the journal of this study file, specimen and code version (rerun the study first)")))?;
    let b = pr.st.build_run(&pr.def, &pr.sp, &p, run).map_err(|e| Failure::input(e.to_string()))?.built;
    let identity = format!("{} {id} ({} = {}, realisation {}, seed {:#x}{})", pr.name, pr.st.level_name(), run.key.level, run.key.index, run.key.seed(), if run.sweep.is_empty() { String::new() } else { format!(", {}", run.sweep.join(", ")) });
    let dir = out.join("runs").join(id);
    let r = crate::specimen_cmd::run_with_outputs(&b, &dir, &identity, frames)?;
    let lean = |r: &SpecimenResult| SpecimenResult { wall_s: 0.0, final_state: None, frames_error: None, history: None, ..r.clone() };
    println!("{id}: replayed {}, {} steps, {} broken | journal {}, {} steps, {} broken → {}", r.status, r.steps, r.broken_bonds, want.result.status, want.result.steps, want.result.broken_bonds, dir.display());
    // Compared as written (JSON): a speed no periodic cell gives (a square grid's c_R, a
    // foam's c2) is NaN, which equals nothing, and null in the journal.
    let written = |r: &SpecimenResult| serde_json::to_value(lean(r)).ok();
    if written(&r) != written(&want.result) {
        return Err(Failure { code: 1, message: format!("{id}: the replay differs from the journal entry") });
    }
    println!("identical to the journal entry, bit for bit");
    Ok(0)
}
