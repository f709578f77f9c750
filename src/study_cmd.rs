//! `brittle study`: plan, resume from the journal, run on the pool with a progress bar, then
//! write tables, plots, the crack picture and the manifest.

use crate::{read, Failure};
use brittle_core::Status;
use brittle_ensemble::aggregate::summarise;
use brittle_ensemble::journal::{journal_path, Journal, RunRecord};
use brittle_ensemble::schedule::{run_one, CODE_VERSION};
use brittle_ensemble::study::{Plan, PlannedRun, Study};
use brittle_report::tables::{runs_frame, summary_frame, write_frame};
use brittle_report::write_atomic;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::{Path, PathBuf};

/// The machine a study ran on, for manifests.
pub fn machine() -> serde_json::Value {
    serde_json::json!({
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
        "cores": std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1),
        "hostname": std::fs::read_to_string("/etc/hostname").unwrap_or_default().trim(),
    })
}

/// The manifest fields every hammer and Kalthoff–Winkler study writes.
pub fn manifest_of(study: &impl serde::Serialize, p: &str, quick: bool, started: f64) -> serde_json::Value {
    serde_json::json!({
        "study": study,
        "study_file": p,
        "quick": quick,
        "code_version": CODE_VERSION,
        "machine": machine(),
        "start_unix_s": started,
        "end_unix_s": unix_now(),
    })
}

pub fn unix_now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

fn resolve(name: &str) -> PathBuf {
    let p = PathBuf::from(name);
    if name.ends_with(".toml") || p.is_file() {
        p
    } else {
        PathBuf::from("studies").join(format!("{name}.toml"))
    }
}

/// The shipped study whose name is nearest `name` (Jaro-Winkler similarity above 0.8, as
/// clap's own suggestions), if any.
fn nearest_study(name: &str) -> Option<String> {
    let stem = Path::new(name).file_stem()?.to_string_lossy().into_owned();
    let names: Vec<String> = std::fs::read_dir("studies").ok()?.filter_map(|e| {
        let p = e.ok()?.path();
        (p.extension()? == "toml").then(|| p.file_stem().map(|s| s.to_string_lossy().into_owned()))?
    }).collect();
    names.into_iter().map(|n| (strsim::jaro_winkler(&stem, &n), n)).filter(|(score, _)| *score > 0.8).max_by(|a, b| a.0.total_cmp(&b.0)).map(|(_, n)| n)
}

/// What `brittle study` was asked for.
pub struct StudyArgs {
    /// Study name or path.
    pub name: String,
    /// Output folder.
    pub out: Option<PathBuf>,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Ignore and replace the journal.
    pub fresh: bool,
    /// The reduced variant.
    pub quick: bool,
    /// Run only shard K of N (1-based).
    pub shard: Option<(usize, usize)>,
}

/// The study file behind a name or path, checked to be a study file.
pub fn study_file(name: &str) -> Result<(PathBuf, String), Failure> {
    let path = resolve(name);
    let p = path.display().to_string();
    if !path.is_file() {
        let hint = nearest_study(name).map(|n| format!("; did you mean {n}?")).unwrap_or_default();
        return Err(Failure::input(format!("{p}: no such study file (shipped studies are in studies/){hint}")));
    }
    let text = read(&path)?;
    crate::file_kind::expect(&text, &p, crate::file_kind::FileKind::is_study, "a study file")?;
    Ok((path, text))
}

pub fn study(a: StudyArgs) -> Result<u8, Failure> {
    let (path, text) = study_file(&a.name)?;
    let p = path.display().to_string();
    let threads = a.threads.unwrap_or(0);
    if is_accuracy(&text) {
        return accuracy(&text, &p, a.out, threads, a.quick);
    }
    if kind_is(&text, "hammer") {
        return crate::hammer_cmd::hammer(&text, &p, a.out, threads, a.quick);
    }
    if kind_is(&text, "kalthoff-winkler") {
        return crate::kalthoff_cmd::study(&text, &p, a.out, threads, a.quick);
    }
    if kind_is(&text, "specimen") {
        return crate::specimen_study_cmd::study(&text, &p, a.out, threads, a.quick, a.fresh, a.shard);
    }
    let mut study = Study::parse(&text, &p).map_err(|e| Failure::input(e.to_string()))?;
    if a.quick {
        study = study.quick();
    }
    let plan = study.plan(&p).map_err(|e| Failure::input(e.to_string()))?;
    let dir = output_dir(a.out, &study.name)?;
    let _lock = crate::guard::lock_folder(&dir, a.shard)?;
    let jpath = journal_path(&dir, a.shard);
    if a.fresh {
        let _ = std::fs::remove_file(&jpath);
    }
    let started = unix_now();
    if let (Some(_), Some(shard)) = (plan.adaptive, a.shard) {
        return adaptive_shard(&plan, &p, a.quick, threads, &dir, shard, &study.name);
    }
    let mine: Vec<PlannedRun> = match a.shard {
        Some((k, n)) => brittle_ensemble::shard::shard_runs(&plan, k, n),
        None => plan.runs.clone(),
    };
    let (done, report) = Journal::read_at(&jpath, &plan.settings_hash).map_err(|e| Failure::input(e.to_string()))?;
    let (journal, repaired) = Journal::open_at(&jpath).map_err(|e| Failure::input(e.to_string()))?;
    if repaired || report.truncated_tail {
        eprintln!("warning: {}: the last line was cut off (stopped while writing); dropped it, that run is redone", jpath.display());
    }
    let mine_ids: std::collections::HashSet<&str> = mine.iter().map(|r| r.id.as_str()).collect();
    // An adaptive study's journal also holds the later rounds' runs (same settings, same code).
    let done: Vec<RunRecord> = done.into_iter().filter(|r| plan.adaptive.is_some() || mine_ids.contains(r.id.as_str())).collect();
    let done_ids: std::collections::HashSet<&str> = done.iter().map(|r| r.id.as_str()).collect();
    let todo: Vec<PlannedRun> = mine.iter().filter(|r| !done_ids.contains(r.id.as_str())).cloned().collect();
    if let Some((k, n)) = a.shard {
        write_shard_manifest(&dir, &plan, &p, a.quick, (k, n), &mine, false)?;
    }
    let label = match a.shard {
        Some((k, n)) => format!("{} shard {k}/{n}", study.name),
        None => study.name.clone(),
    };
    let from_journal = done.len();
    let mut records = done;
    if plan.adaptive.is_some() {
        let mut journal = Some(journal);
        adaptive_rounds(&plan, &p, threads, &mut journal, &label, &dir, &mut records)?;
        return finish(&dir, &plan, &records, &p, started, from_journal);
    }
    let new = crate::guard::run_guarded(&plan, &todo, &p, threads, journal, &label, mine.len(), records.len(), &dir)?;
    records.extend(new);
    crate::guard::stopped(records.len(), mine.len())?;
    if let Some((k, n)) = a.shard {
        write_shard_manifest(&dir, &plan, &p, a.quick, (k, n), &mine, true)?;
        println!("{label}: {} runs in {} → {} (merge with `brittle merge {}` once every shard is done)", records.len(), jpath.display(), dir.display(), dir.display());
        return Ok(if records.iter().any(|r| r.status.is_failure()) { 1 } else { 0 });
    }
    finish(&dir, &plan, &records, &p, started, records.len() - todo.len())
}

/// An adaptive study's rounds: ask the rule which runs its decisions need, run them, until
/// none. Each round is decided from complete batches only, so whatever was interrupted, the
/// rounds resume where the journal stands and end with the same runs.
fn adaptive_rounds(plan: &Plan, p: &str, threads: usize, journal: &mut Option<Journal>, label: &str, dir: &Path, records: &mut Vec<RunRecord>) -> Result<(), Failure> {
    for round in 1.. {
        let next = brittle_ensemble::adaptive::next_runs(plan, records).map_err(|e| Failure::input(e.to_string()))?;
        let cells = brittle_ensemble::adaptive::cells(plan, records);
        let open = cells.iter().filter(|c| c.open()).count();
        if next.is_empty() {
            break;
        }
        let label = format!("{label} round {round} ({open} of {} cells open)", cells.len());
        let j = match journal.take() {
            Some(j) => j,
            None => Journal::open_at(&journal_path(dir, None)).map_err(|e| Failure::input(e.to_string()))?.0,
        };
        let new = crate::guard::run_guarded(plan, &next, p, threads, j, &label, records.len() + next.len(), records.len(), dir)?;
        let asked = records.len() + next.len();
        records.extend(new);
        crate::guard::stopped(records.len(), asked)?;
    }
    Ok(())
}

/// The round an adaptive study's merged journal (`journal.jsonl`) asks for next, and shard
/// `k` of `n`'s cost-balanced slice of it: the merge decides each round, and every machine
/// computes the same slices from the same merged journal.
fn adaptive_round_slice(plan: &Plan, dir: &Path, (k, n): (usize, usize)) -> Result<(Vec<PlannedRun>, Vec<PlannedRun>), Failure> {
    let (merged, _) = Journal::read_at(&journal_path(dir, None), &plan.settings_hash).map_err(|e| Failure::input(e.to_string()))?;
    let next = brittle_ensemble::adaptive::next_runs(plan, &merged).map_err(|e| Failure::input(e.to_string()))?;
    let mine = brittle_ensemble::shard::slice(&next, k, n);
    Ok((next, mine))
}

/// Shard `k` of `n` of an adaptive study: run its slice of the round the merged journal asks
/// for (none when every cell is closed), then leave the next decision to `brittle merge`.
fn adaptive_shard(plan: &Plan, p: &str, quick: bool, threads: usize, dir: &Path, (k, n): (usize, usize), name: &str) -> Result<u8, Failure> {
    let (next, mine) = adaptive_round_slice(plan, dir, (k, n))?;
    let jpath = journal_path(dir, Some((k, n)));
    let (own, report) = Journal::read_at(&jpath, &plan.settings_hash).map_err(|e| Failure::input(e.to_string()))?;
    let (journal, repaired) = Journal::open_at(&jpath).map_err(|e| Failure::input(e.to_string()))?;
    if repaired || report.truncated_tail {
        eprintln!("warning: {}: the last line was cut off (stopped while writing); dropped it, that run is redone", jpath.display());
    }
    let own_ids: std::collections::HashSet<&str> = own.iter().map(|r| r.id.as_str()).collect();
    let todo: Vec<PlannedRun> = mine.iter().filter(|r| !own_ids.contains(r.id.as_str())).cloned().collect();
    write_shard_manifest(dir, plan, p, quick, (k, n), &mine, false)?;
    let label = format!("{name} shard {k}/{n}");
    let new = crate::guard::run_guarded(plan, &todo, p, threads, journal, &label, mine.len(), mine.len() - todo.len(), dir)?;
    crate::guard::stopped(mine.len() - todo.len() + new.len(), mine.len())?;
    write_shard_manifest(dir, plan, p, quick, (k, n), &mine, true)?;
    if next.is_empty() {
        println!("{label}: every cell is closed; nothing to run (merge with `brittle merge {}`)", dir.display());
    } else {
        println!("{label}: {} of this round's {} runs in {} → merge with `brittle merge {}` once every shard is done; it decides the next round", mine.len(), next.len(), jpath.display(), dir.display());
    }
    Ok(if new.iter().any(|r| r.status.is_failure()) { 1 } else { 0 })
}

/// `brittle merge` of an adaptive study's shards: this round's slices must all be done; their
/// runs join the merged journal, the tables are written for every run so far, and
/// `adaptive.json` says how many cells are open and how many runs the next round has (a Slurm
/// merge job resubmits the array while it is not zero).
fn adaptive_merge(out: &Path, plan: &Plan, p: &str, n: usize, manifests: &[(usize, usize, serde_json::Value)], started: f64) -> Result<u8, Failure> {
    let o = out.display().to_string();
    let (merged, _) = Journal::read_at(&journal_path(out, None), &plan.settings_hash).map_err(|e| Failure::input(e.to_string()))?;
    let closed = brittle_ensemble::adaptive::next_runs(plan, &merged).map_err(|e| Failure::input(e.to_string()))?.is_empty();
    let mut by_id: std::collections::BTreeMap<String, RunRecord> = merged.into_iter().map(|r| (r.id.clone(), r)).collect();
    // Once the merged journal closes every cell there is no round left to check: merge again
    // just rewrites the tables.
    for k in (1..=n).filter(|_| !closed) {
        let (_, mine) = adaptive_round_slice(plan, out, (k, n))?;
        let listed: Vec<String> = manifests.iter().find(|m| m.0 == k).and_then(|m| serde_json::from_value(m.2["runs"].clone()).ok()).unwrap_or_default();
        let ids: Vec<String> = mine.iter().map(|r| r.id.clone()).collect();
        if listed != ids {
            return Err(Failure::input(format!("{o}: shard {k} of {n} has not run this round ({} runs of it are due; its manifest lists {}): run it, then merge", ids.len(), listed.len())));
        }
        let jp = journal_path(out, Some((k, n)));
        let (recs, rep) = Journal::read_at(&jp, &plan.settings_hash).map_err(|e| Failure::input(e.to_string()))?;
        if rep.other_settings > 0 {
            return Err(Failure::input(foreign_line(&jp, &plan.settings_hash)));
        }
        let have: std::collections::HashSet<&str> = recs.iter().map(|r| r.id.as_str()).collect();
        if let Some(missing) = ids.iter().find(|i| !have.contains(i.as_str())) {
            return Err(Failure::input(format!("{o}: shard {k} of {n} has not finished this round (run {missing} is not in {}): run it again, then merge", jp.display())));
        }
        for r in recs {
            by_id.entry(r.id.clone()).or_insert(r);
        }
    }
    let records: Vec<RunRecord> = by_id.into_values().collect();
    write_merged_journal(out, &records)?;
    let next = brittle_ensemble::adaptive::next_runs(plan, &records).map_err(|e| Failure::input(e.to_string()))?;
    let cells = brittle_ensemble::adaptive::cells(plan, &records);
    let open = cells.iter().filter(|c| c.open()).count();
    let state = serde_json::json!({ "open_cells": open, "cells": cells.len(), "next_round_runs": next.len(), "runs": records.len() });
    write_atomic(&out.join("adaptive.json"), serde_json::to_string_pretty(&state).unwrap_or_default().as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let code = finish(out, plan, &records, p, started, records.len())?;
    if !next.is_empty() {
        println!("{}: adaptive: {open} of {} cells still open; the next round has {} runs: run every shard again (`brittle study {p} --shard K/{n} --out {o}`), then merge again", plan.study.name, cells.len(), next.len());
    }
    Ok(code)
}

/// Write tables, plots and manifest of a complete set of records and print the closing line.
pub fn finish(dir: &Path, plan: &Plan, records: &[RunRecord], p: &str, started: f64, from_journal: usize) -> Result<u8, Failure> {
    write_outputs(dir, plan, records, p, started)?;
    let count = |s: Status| records.iter().filter(|r| r.status == s).count();
    let bad = records.iter().filter(|r| r.status.is_failure()).count();
    let branched = records.iter().filter(|r| r.result.as_ref().is_some_and(|x| x.branched)).count();
    println!(
        "{}: {} runs ({} propagated, {} arrested, {} timeout, {} unstable, {} failed; {} branched; {} from the journal) → {}",
        plan.study.name,
        records.len(),
        count(Status::Propagated),
        count(Status::Arrested),
        count(Status::Timeout),
        count(Status::Unstable),
        count(Status::Failed),
        branched,
        from_journal,
        dir.display()
    );
    Ok(if bad > 0 { 1 } else { 0 })
}

/// `shard-K-of-N.json`: what `brittle merge` needs to rebuild the plan and check the shards.
fn write_shard_manifest(dir: &Path, plan: &Plan, p: &str, quick: bool, (k, n): (usize, usize), mine: &[PlannedRun], finished: bool) -> Result<(), Failure> {
    let m = serde_json::json!({
        "study": plan.study,
        "study_file": std::fs::canonicalize(p).map(|x| x.display().to_string()).unwrap_or_else(|_| p.to_string()),
        "quick": quick,
        "settings_hash": plan.settings_hash,
        "code_version": CODE_VERSION,
        "shard": [k, n],
        "runs": mine.iter().map(|r| r.id.clone()).collect::<Vec<_>>(),
        "finished": finished,
        "machine": machine(),
    });
    write_atomic(&dir.join(format!("shard-{k}-of-{n}.json")), serde_json::to_string_pretty(&m).unwrap_or_default().as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })
}

/// `brittle merge OUT`: assemble tables, plots and manifest from every shard journal.
pub fn merge(out: &Path) -> Result<u8, Failure> {
    let o = out.display().to_string();
    let mut manifests: Vec<(usize, usize, serde_json::Value)> = Vec::new();
    let entries = std::fs::read_dir(out).map_err(|e| Failure::input(format!("{o}: cannot read the folder: {e}")))?;
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if let Some(rest) = name.strip_prefix("shard-").and_then(|r| r.strip_suffix(".json")) {
            let text = read(&e.path())?;
            let v: serde_json::Value = serde_json::from_str(&text).map_err(|err| Failure::input(format!("{}: not a shard manifest: {err}", e.path().display())))?;
            let (k, n) = rest.split_once("-of-").and_then(|(a, b)| Some((a.parse().ok()?, b.parse().ok()?))).ok_or_else(|| Failure::input(format!("{}: not a shard manifest name", e.path().display())))?;
            manifests.push((k, n, v));
        }
    }
    manifests.sort_by_key(|m| m.0);
    let Some((_, n, first)) = manifests.first().cloned() else {
        return Err(Failure::input(format!("{o}: no shard manifests (shard-K-of-N.json): run `brittle study NAME --shard K/N --out {o}` first")));
    };
    if let Some(m) = manifests.iter().find(|m| m.1 != n) {
        return Err(Failure::input(format!("{o}: shard-{}-of-{}.json: shards of {} and of {n} in one folder", m.0, m.1, m.1)));
    }
    let hash = first["settings_hash"].as_str().unwrap_or_default().to_string();
    let shown = |v: &serde_json::Value| v.as_str().map(str::to_string).unwrap_or_else(|| v.to_string());
    if let Some(m) = manifests.iter().find(|m| m.2["code_version"] != first["code_version"]) {
        return Err(Failure::input(format!(
            "{o}: shard-{}-of-{n}.json: made by code version {}, shard {} by {}; merge shards of one code version",
            m.0,
            shown(&m.2["code_version"]),
            manifests[0].0,
            shown(&first["code_version"])
        )));
    }
    if let Some(m) = manifests.iter().find(|m| m.2["settings_hash"].as_str() != Some(&hash)) {
        return Err(Failure::input(format!(
            "{o}: shard-{}-of-{n}.json: made from other study settings than shard {} (study file {}, fingerprint {}, against {}, fingerprint {hash})",
            m.0,
            manifests[0].0,
            shown(&m.2["study_file"]),
            shown(&m.2["settings_hash"]),
            shown(&first["study_file"])
        )));
    }
    if let Some(k) = (1..=n).find(|k| !manifests.iter().any(|m| m.0 == *k)) {
        return Err(Failure::input(format!("{o}: shard {k} of {n} has not run (no shard-{k}-of-{n}.json)")));
    }
    let p = first["study_file"].as_str().unwrap_or(&o).to_string();
    let started = manifests.iter().filter_map(|m| m.2["start_unix_s"].as_f64()).fold(unix_now(), f64::min);
    if first["kind"].as_str() == Some("specimen") {
        return crate::specimen_study_cmd::merge(out, &p, first["quick"].as_bool().unwrap_or(false), &hash, n, started);
    }
    let study: Study = serde_json::from_value(first["study"].clone()).map_err(|e| Failure::input(format!("{o}: shard-1-of-{n}.json: study: {e}")))?;
    let plan = study.plan(&p).map_err(|e| Failure::input(e.to_string()))?;
    if plan.settings_hash != hash {
        return Err(Failure::input(format!("{o}: the shards were made by another code version than this brittle ({CODE_VERSION}); merge with the brittle that ran them")));
    }
    let _lock = crate::guard::lock_folder(out, None)?;
    if plan.adaptive.is_some() {
        return adaptive_merge(out, &plan, &p, n, &manifests, started);
    }
    let mut parts = Vec::new();
    for k in 1..=n {
        let jp = journal_path(out, Some((k, n)));
        let (recs, rep) = Journal::read_at(&jp, &hash).map_err(|e| Failure::input(e.to_string()))?;
        if rep.other_settings > 0 {
            return Err(Failure::input(foreign_line(&jp, &hash)));
        }
        parts.push((jp.file_name().unwrap_or_default().to_string_lossy().into_owned(), recs));
    }
    let records = brittle_ensemble::shard::merge(&plan, &parts).map_err(|e| Failure::input(format!("{o}: {e}")))?;
    write_merged_journal(out, &records)?;
    finish(out, &plan, &records, &p, started, records.len())
}

/// The merged records as the folder's `journal.jsonl`, written whole and atomically (the
/// shard journals stay as they are).
pub(crate) fn write_merged_journal<R: serde::Serialize>(out: &Path, records: &[R]) -> Result<(), Failure> {
    let mut lines = String::new();
    for r in records {
        lines.push_str(&serde_json::to_string(r).unwrap_or_default());
        lines.push('\n');
    }
    crate::guard::merge_hook("before-journal");
    write_atomic(&journal_path(out, None), lines.as_bytes()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    crate::guard::merge_hook("before-tables");
    Ok(())
}

/// Progress lines of a study: on stderr when it is not a terminal (a bar shows progress on
/// one), and appended to the folder's `progress.log` alike.
pub(crate) struct ProgressLog {
    tty: bool,
    file: std::sync::Mutex<Option<std::fs::File>>,
}

impl ProgressLog {
    /// The log of `dir`.
    pub(crate) fn open(dir: &Path, tty: bool) -> Self {
        ProgressLog { tty, file: std::sync::Mutex::new(std::fs::OpenOptions::new().create(true).append(true).open(dir.join("progress.log")).ok()) }
    }

    /// Say `line`.
    pub(crate) fn say(&self, line: String) {
        use std::io::Write;
        if !self.tty {
            eprintln!("{line}");
        }
        if let Ok(mut g) = self.file.lock() {
            if let Some(f) = g.as_mut() {
                let _ = writeln!(f, "{line}");
            }
        }
    }
}

/// Why a shard journal holds lines of another study: the first such line, its settings
/// fingerprint and code version against this study's.
pub(crate) fn foreign_line(jp: &Path, hash: &str) -> String {
    let text = std::fs::read_to_string(jp).unwrap_or_default();
    for (k, l) in text.lines().enumerate() {
        let v: serde_json::Value = serde_json::from_str(l).unwrap_or_default();
        if v["settings_hash"].as_str().is_some_and(|h| h != hash) {
            return format!(
                "{}: line {}: run {} was made with other study settings (fingerprint {}, code version {}), not this study's ({hash}); merge only shards of one study",
                jp.display(),
                k + 1,
                v["id"].as_str().unwrap_or("?"),
                v["settings_hash"].as_str().unwrap_or("?"),
                v["code_version"].as_str().unwrap_or("?")
            );
        }
    }
    format!("{}: holds runs of other study settings", jp.display())
}

fn write_outputs(dir: &Path, plan: &brittle_ensemble::study::Plan, records: &[RunRecord], path: &str, started: f64) -> Result<(), Failure> {
    let fail = |e: String| Failure { code: 1, message: e };
    // Temporary files of a writer killed mid-file (never under a final name) go first.
    brittle_report::atomic::remove_stale_temps(dir).map_err(|e| fail(format!("{}: {e}", dir.display())))?;
    let study = &plan.study;
    let axes = plan.sweep.names();
    let mut runs = runs_frame(records, &axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "runs", &mut runs).map_err(|e| fail(e.to_string()))?;
    let rows = summarise(records);
    let mut summary = match plan.adaptive {
        Some(_) => brittle_report::tables::adaptive_summary_frame(&rows, &axes, &brittle_ensemble::adaptive::cells(plan, records)),
        None => summary_frame(&rows, &axes),
    }
    .map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "summary", &mut summary).map_err(|e| fail(e.to_string()))?;
    let tests = brittle_ensemble::aggregate::level_tests(records);
    let mut tests = brittle_report::tables::level_tests_frame(&tests, &axes).map_err(|e| fail(e.to_string()))?;
    write_frame(dir, "level-tests", &mut tests).map_err(|e| fail(e.to_string()))?;
    if records.iter().any(|r| r.result.as_ref().is_some_and(|x| x.breaks.is_some())) {
        use brittle_report::breaks::{breaks_frame, burst_stats_frame, bursts_frame};
        write_frame(dir, "breaks", &mut breaks_frame(records).map_err(|e| fail(e.to_string()))?).map_err(|e| fail(e.to_string()))?;
        write_frame(dir, "bursts", &mut bursts_frame(records).map_err(|e| fail(e.to_string()))?).map_err(|e| fail(e.to_string()))?;
        let stats = brittle_ensemble::bursts::burst_stats(records);
        write_frame(dir, "break-statistics", &mut burst_stats_frame(&stats, &axes).map_err(|e| fail(e.to_string()))?).map_err(|e| fail(e.to_string()))?;
        let svg = brittle_report::breaks::burst_sizes_svg(records, &stats, level_name(study), &format!("{}: burst sizes per level", plan.study.name)).map_err(fail)?;
        write_atomic(&dir.join("burst-sizes.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        let release = brittle_ensemble::release::release_rows(records);
        write_frame(dir, "energy-release", &mut brittle_report::release::release_frame(&release).map_err(|e| fail(e.to_string()))?).map_err(|e| fail(e.to_string()))?;
        write_frame(dir, "g-running", &mut brittle_report::release::g_running_frame(records).map_err(|e| fail(e.to_string()))?).map_err(|e| fail(e.to_string()))?;
    }
    let title = if study.description.is_empty() { format!("{} ({} lattice)", study.name, study.scene.lattice) } else { study.description.clone() };
    let crack_label = if matches!(study.scene.lattice.as_str(), "honeycomb" | "voronoi") { "pre-crack length, cells" } else { "pre-crack length a0/l0" };
    // One pair of plots per sweep point (a facet each); without a sweep, one pair.
    for sp in 0..plan.sweep.len() {
        let keys = plan.sweep.apply(&study.scene, sp, path).map_err(|e| fail(e.to_string()))?;
        let m = &keys.material;
        let material = brittle_core::Material { e_pa: m.e_pa, nu: m.nu, rho_kg_m3: m.rho_kg_m3, kc_pa_sqrt_m: m.kc_pa_sqrt_m };
        let mine: Vec<_> = rows.iter().filter(|r| r.sweep_index as usize == sp).cloned().collect();
        let (suffix, t) = if plan.sweep.is_empty() { (String::new(), title.clone()) } else { (format!("-S{sp}"), format!("{title}: {}", plan.sweep.label(sp))) };
        let svg = brittle_report::plot::velocity_vs_energy_svg(&mine, &material, level_name(study), &t).map_err(fail)?;
        write_atomic(&dir.join(format!("velocity-vs-energy{suffix}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        let svg = brittle_report::plot::propagation_svg(&mine, crack_label, level_name(study), &t).map_err(fail)?;
        write_atomic(&dir.join(format!("propagation{suffix}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        let release: Vec<_> = brittle_ensemble::release::release_rows(records).into_iter().filter(|r| r.sweep_index as usize == sp && r.n > 0).collect();
        if !release.is_empty() {
            let svg = brittle_report::release::energy_release_svg(&release, &material, level_name(study), &format!("{}{}: G(v) from the ledger and γf/γ0", plan.study.name, if plan.sweep.is_empty() { String::new() } else { format!(", {}", plan.sweep.label(sp)) })).map_err(fail)?;
            write_atomic(&dir.join(format!("energy-release{suffix}.svg")), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        }
    }
    // The representative crack, by a stated rule: among the propagated runs of the most
    // perturbed level that has any, the one whose v/c2 is the (lower) median, lowest id on ties;
    // when no run propagated, the first planned run of the most perturbed level.
    let (pick, rule) = representative(plan, records);
    if let Some(run) = pick {
        let rec = run_one(plan, &run, path, true, &brittle_ensemble::pool::RayonPool);
        if let Some(state) = rec.result.as_ref().and_then(|r| r.final_state.as_ref()) {
            let v = rec.result.as_ref().and_then(|r| r.v_over_c2).map(|v| format!(", v/c2 = {v:.4}")).unwrap_or_default();
            let t = format!("{} {}: {} = {}, realisation {}, crack {}, {}{v} ({rule})", study.name, run.id, level_name(study), run.level, run.realisation, run.crack, rec.status);
            let svg = brittle_report::crack_svg::crack_svg(state, &t, 1200.0, &[]);
            write_atomic(&dir.join("crack.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
        }
    }
    let counts: serde_json::Map<String, serde_json::Value> = std::iter::once(("runs".to_string(), records.len().into()))
        .chain(Status::ALL.iter().map(|&s| (s.name().to_string(), records.iter().filter(|r| r.status == s).count().into())))
        .collect();
    let manifest = serde_json::json!({
        "study": study,
        "study_file": path,
        "code_version": CODE_VERSION,
        "settings_hash": plan.settings_hash,
        "seed": study.seed,
        "realisation_seeds": records.iter().map(|r| (r.id.clone(), r.seed)).collect::<std::collections::BTreeMap<_, _>>(),
        "machine": machine(),
        "start_unix_s": started,
        "end_unix_s": unix_now(),
        "counts": counts,
    });
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    Ok(())
}

/// The run `crack.svg` shows and the rule that picked it, in words.
fn representative(plan: &brittle_ensemble::study::Plan, records: &[RunRecord]) -> (Option<PlannedRun>, String) {
    let mut levels: Vec<f64> = plan.runs.iter().map(|r| r.level).collect();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    for &level in levels.iter().rev() {
        let mut v: Vec<(f64, &str)> = records
            .iter()
            .filter(|r| r.level == level && r.status == Status::Propagated)
            .filter_map(|r| r.result.as_ref().and_then(|x| x.v_over_c2).map(|v| (v, r.id.as_str())))
            .collect();
        if v.is_empty() {
            continue;
        }
        v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(b.1)));
        let id = v[(v.len() - 1) / 2].1;
        let rule = format!("the median v/c2 of the {} propagated runs at this level", v.len());
        // An adaptive study's later rounds are not in its first-round plan: rebuild the run.
        let planned = plan.runs.iter().find(|r| r.id == id).cloned().or_else(|| {
            let r = records.iter().find(|r| r.id == id)?;
            plan.study.planned_run(&plan.sweep, plan.kind, r.sweep_index as usize, r.level, r.realisation, r.crack, &plan.path).ok()
        });
        return (planned, rule);
    }
    let top = levels.last().copied().unwrap_or(0.0);
    let mut runs: Vec<&brittle_ensemble::study::PlannedRun> = plan.runs.iter().filter(|r| r.level == top).collect();
    runs.sort_by(|a, b| a.realisation.cmp(&b.realisation).then(a.crack.total_cmp(&b.crack)));
    (runs.first().map(|r| (*r).clone()), "no run propagated: the first run of the most perturbed level".into())
}

/// True for an accuracy-versus-cost study file (`kind = "accuracy"`).
pub fn is_accuracy(text: &str) -> bool {
    kind_is(text, "accuracy")
}

/// True when the file's top-level `kind` is `kind`.
pub fn kind_is(text: &str, kind: &str) -> bool {
    text.parse::<toml::Table>().ok().and_then(|t| t.get("kind").and_then(|k| k.as_str().map(|k| k == kind))).unwrap_or(false)
}

pub fn output_dir(out: Option<PathBuf>, name: &str) -> Result<PathBuf, Failure> {
    let dir = out.unwrap_or_else(|| PathBuf::from("results").join(name));
    let d = dir.display().to_string();
    std::fs::create_dir_all(&dir).map_err(|e| Failure::input(format!("{d}: cannot create the output folder: {e}")))?;
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"").map_err(|e| Failure::input(format!("{d}: the output folder is not writable: {e}")))?;
    let _ = std::fs::remove_file(&probe);
    Ok(dir)
}

/// The accuracy-versus-cost study: every run on the pool, then its table and plot.
fn accuracy(text: &str, p: &str, out: Option<PathBuf>, threads: usize, quick: bool) -> Result<u8, Failure> {
    use brittle_ensemble::accuracy::AccuracyStudy;
    let mut study = AccuracyStudy::parse(text, p).map_err(|e| Failure::input(e.to_string()))?;
    let stem = std::path::Path::new(p).file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "accuracy".into());
    let name = if quick { format!("{stem}-quick") } else { stem };
    if quick {
        study = study.quick();
    }
    let dir = output_dir(out, &name)?;
    let started = unix_now();
    let total = study.dt_cases.len() * study.dt_fractions.len()
        + study.grid_nx.len()
        + study.wall_segments.len()
        + study.ensemble_sizes.iter().copied().max().unwrap_or(0) as usize;
    let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs · {elapsed_precise} elapsed, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(name.clone());
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    let rows = pool.install(|| study.run(p, &|| bar.inc(1))).map_err(|e| Failure::input(e.to_string()))?;
    bar.finish_and_clear();
    let fail = |e: String| Failure { code: 1, message: e };
    let mut df = brittle_report::accuracy::accuracy_frame(&rows).map_err(|e| fail(e.to_string()))?;
    write_frame(&dir, "accuracy", &mut df).map_err(|e| fail(e.to_string()))?;
    let svg = brittle_report::accuracy::accuracy_vs_cost_svg(&rows).map_err(fail)?;
    write_atomic(&dir.join("accuracy-vs-cost.svg"), svg.as_bytes()).map_err(|e| fail(e.to_string()))?;
    let manifest = serde_json::json!({
        "study": study,
        "study_file": p,
        "code_version": CODE_VERSION,
        "machine": machine(),
        "start_unix_s": started,
        "end_unix_s": unix_now(),
        "rows": rows.len(),
    });
    write_atomic(&dir.join("manifest.json"), serde_json::to_string_pretty(&manifest).unwrap_or_default().as_bytes()).map_err(|e| fail(e.to_string()))?;
    let failed = rows.iter().filter(|r| r.status.is_some_and(Status::is_failure)).count();
    println!("{name}: {} rows, {failed} failed → {}", rows.len(), dir.display());
    Ok(if failed > 0 { 1 } else { 0 })
}

/// A study as `brittle study NAME [--quick]` would take it, checked without running anything:
/// the file it reads, its text, the output folder it writes and its planned runs (none for a
/// kind whose plan is not a list of runs known in advance). The checks and their messages are
/// the CLI's own, so `brittle serve` refuses a submission with exactly the line `brittle
/// study` would print.
pub struct Validated {
    pub path: PathBuf,
    pub text: String,
    pub out: PathBuf,
    pub runs: Option<usize>,
}

pub fn validate(name: &str, quick: bool) -> Result<Validated, Failure> {
    let (path, text) = study_file(name)?;
    let p = path.display().to_string();
    let input = |e: brittle_ensemble::EnsembleError| Failure::input(e.to_string());
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let stem_out = if quick { format!("{stem}-quick") } else { stem.clone() };
    let (folder, runs) = if is_accuracy(&text) {
        brittle_ensemble::accuracy::AccuracyStudy::parse(&text, &p).map_err(input)?;
        (stem_out, None)
    } else if kind_is(&text, "hammer") {
        let k = brittle_ensemble::hammer_file::HammerKeys::parse(&text, &p).map_err(input)?;
        let sweep = brittle_ensemble::sweep::Sweep::from_table(&k.sweep, &p).map_err(input)?;
        for i in 0..sweep.len() {
            k.at(i, &p).map_err(input)?;
        }
        (stem_out, Some(sweep.len().max(1)))
    } else if kind_is(&text, "kalthoff-winkler") {
        let s = brittle_ensemble::kalthoff_file::KalthoffStudy::parse(&text, &p).map_err(input)?;
        let full = s.plan(&p).map_err(input)?;
        let n = if quick { s.quick().plan(&p).map_err(input)?.len() } else { full.len() };
        (stem_out, Some(n))
    } else if kind_is(&text, "specimen") {
        let s = brittle_ensemble::specimen_file::SpecimenStudy::parse(&text, &p).map_err(input)?;
        let full = s.plan(&p, false).map_err(input)?;
        let n = if quick { s.quick().plan(&p, true).map_err(input)?.len() } else { full.len() };
        (stem_out, Some(n))
    } else {
        let study = Study::parse(&text, &p).map_err(input)?;
        let study = if quick { study.quick() } else { study };
        let plan = study.plan(&p).map_err(input)?;
        // An adaptive study's total is decided as it runs: its pilot round is what is known.
        (study.name.clone(), plan.adaptive.is_none().then_some(plan.runs.len()))
    };
    Ok(Validated { path, text, out: PathBuf::from("results").join(folder), runs })
}

/// What a strip study's level is: the node jitter r̃Δ/l0, or on a foam its irregularity 1 − δ.
fn level_name(study: &brittle_ensemble::study::Study) -> &'static str {
    if study.scene.lattice == "voronoi" {
        "1 − δ"
    } else {
        "r̃Δ/l0"
    }
}
