//! What a request may change — submit, cancel, retry, resubmit, write a report, replay a run —
//! once, for the API and the pages alike. Each answers a job or a one-line reason with its
//! HTTP status.

use super::executor::text_hash;
use super::store::{Job, NewJob};
use super::App;
use std::path::{Path, PathBuf};

/// A refusal: its HTTP status and the one line that says why.
#[derive(Debug)]
pub struct Refusal {
    pub status: u16,
    pub message: String,
}

impl Refusal {
    pub fn new(status: u16, message: impl Into<String>) -> Refusal {
        Refusal { status, message: message.into() }
    }
}

fn internal(e: impl std::fmt::Display) -> Refusal {
    Refusal::new(500, e.to_string())
}

/// A submission: a shipped study's name (or a study file's path under the root), or an
/// uploaded study file's text with the name it goes by.
#[derive(Debug, Default, serde::Deserialize)]
pub struct Submission {
    #[serde(default)]
    pub study: Option<String>,
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub text: Option<String>,
    #[serde(default)]
    pub quick: bool,
    #[serde(default)]
    pub threads: Option<i64>,
    /// Slurm array tasks (the Slurm executor only).
    #[serde(default)]
    pub tasks: Option<i64>,
}

/// A name for an uploaded study: it names its file and, for most kinds, its output folder.
fn upload_name(name: &str) -> Result<&str, Refusal> {
    let ok = !name.is_empty() && name.len() <= 64 && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') && !name.starts_with('-');
    if ok {
        Ok(name)
    } else {
        Err(Refusal::new(400, format!("name: {name:?} must be 1 to 64 letters, digits, '-' or '_'")))
    }
}

/// A shipped study's name or a path inside the root.
fn inside_root(app: &App, study: &str) -> Result<(), Refusal> {
    let p = Path::new(study);
    if p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
        return Err(Refusal::new(400, format!("study: {study}: give a shipped study's name or a path inside the served folder {}", app.root.display())));
    }
    Ok(())
}

/// Check a submission as `brittle study` would and queue it.
pub fn submit(app: &App, s: &Submission) -> Result<Job, Refusal> {
    let source = match (&s.study, &s.text) {
        (Some(study), None) if !study.trim().is_empty() => {
            inside_root(app, study.trim())?;
            study.trim().to_string()
        }
        (None, Some(text)) | (Some(_), Some(text)) if s.study.as_deref().is_none_or(|x| x.trim().is_empty()) => {
            let name = upload_name(s.name.as_deref().unwrap_or("").trim())?;
            let dir = PathBuf::from(super::STATE_DIR).join("uploads").join(super::auth::random_hex(6).map_err(internal)?);
            std::fs::create_dir_all(&dir).map_err(internal)?;
            let path = dir.join(format!("{name}.toml"));
            brittle_report::write_atomic(&path, text.as_bytes()).map_err(internal)?;
            path.display().to_string()
        }
        _ => return Err(Refusal::new(400, "study: give either a study's name (study) or a study file's text with a name (text, name)")),
    };
    if let Some(t) = s.threads {
        if t < 1 {
            return Err(Refusal::new(400, format!("threads: {t} must be at least 1")));
        }
    }
    let tasks = match (app.executor, s.tasks) {
        (super::ExecutorKind::Slurm, t) => Some(t.unwrap_or(1)),
        (super::ExecutorKind::Local, Some(_)) => return Err(Refusal::new(400, "tasks: Slurm array tasks need a server started with --executor slurm")),
        (super::ExecutorKind::Local, None) => None,
    };
    if tasks.is_some_and(|t| t < 1) {
        return Err(Refusal::new(400, "tasks: must be at least 1"));
    }
    let v = match crate::study_cmd::validate(&source, s.quick) {
        Ok(v) => v,
        Err(f) => {
            if source.starts_with(super::STATE_DIR) {
                let _ = std::fs::remove_dir_all(Path::new(&source).parent().unwrap_or(Path::new(&source)));
            }
            return Err(Refusal::new(400, brittle_ensemble::error::one_line(&f.message)));
        }
    };
    let out = v.out.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    if let Some(other) = app.store.live_job_on(&out).map_err(internal)? {
        return Err(Refusal::new(409, format!("results/{out}: job {other} is already queued or running into this folder; wait for it or cancel it")));
    }
    let source = v.path.display().to_string();
    let id = app
        .store
        .insert_job(&NewJob { source: &source, out: &out, quick: s.quick, threads: s.threads, tasks, executor: app.executor, text_hash: &text_hash(&v.text), total: v.runs.map(|n| n as i64) })
        .map_err(internal)?;
    app.store.job(id).map_err(internal)?.ok_or_else(|| internal("the job vanished"))
}

fn job(app: &App, id: i64) -> Result<Job, Refusal> {
    app.store.job(id).map_err(internal)?.ok_or_else(|| Refusal::new(404, format!("job {id}: no such job")))
}

/// Cancel a queued job, or stop a running one (its runs in flight finish).
pub fn cancel(app: &App, id: i64) -> Result<Job, Refusal> {
    let j = job(app, id)?;
    if !j.state.live() {
        return Err(Refusal::new(409, format!("job {id}: already {}", j.state.as_str())));
    }
    app.store.cancel(id).map_err(internal)?;
    job(app, id)
}

/// Queue a job again with the same settings, the study file read as it is now.
pub fn resubmit(app: &App, id: i64) -> Result<Job, Refusal> {
    let j = job(app, id)?;
    if j.state.live() {
        return Err(Refusal::new(409, format!("job {id}: still {}; cancel it first", j.state.as_str())));
    }
    submit(app, &Submission { study: Some(j.source.clone()), quick: j.quick, threads: j.threads, tasks: j.tasks, ..Default::default() })
}

/// Retry a finished study's failed runs: their records leave the journals (each rewritten
/// whole, atomically), so the resubmitted study runs them again and keeps every other run.
pub fn retry(app: &App, id: i64) -> Result<Job, Refusal> {
    let j = job(app, id)?;
    if j.state.live() {
        return Err(Refusal::new(409, format!("job {id}: still {}; cancel it first", j.state.as_str())));
    }
    let dir = Path::new("results").join(&j.out);
    let mut dropped = 0;
    for e in std::fs::read_dir(&dir).map_err(|e| Refusal::new(409, format!("results/{}: {e}", j.out)))?.flatten() {
        let p = e.path();
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or_default().to_string();
        if !(name.starts_with("journal") && name.ends_with(".jsonl")) {
            continue;
        }
        let text = std::fs::read_to_string(&p).map_err(internal)?;
        let mut kept = String::with_capacity(text.len());
        for line in text.split_inclusive('\n') {
            let failed = serde_json::from_str::<serde_json::Value>(line).ok().and_then(|v| super::index::run_of_record(&v)).is_some_and(|r| super::store::FAILED_STATUSES.contains(&r.status.as_str()));
            if failed {
                dropped += 1;
            } else {
                kept.push_str(line);
            }
        }
        if kept.len() != text.len() {
            brittle_report::write_atomic(&p, kept.as_bytes()).map_err(internal)?;
        }
    }
    if dropped == 0 {
        return Err(Refusal::new(409, format!("results/{}: no failed or unstable run in its journals", j.out)));
    }
    super::index::refresh(&app.store, &j.out).map_err(internal)?;
    resubmit(app, id)
}

/// A folder name under `results/` that the index knows.
pub fn folder(app: &App, out: &str) -> Result<PathBuf, Refusal> {
    let plain = !out.is_empty() && !out.starts_with('.') && out.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c));
    if !plain || app.store.study(out).map_err(internal)?.is_none() {
        return Err(Refusal::new(404, format!("results/{out}: no such study folder")));
    }
    Ok(Path::new("results").join(out))
}

/// Write the folder's `report.html` (the CLI's `brittle report`).
pub fn report(app: &App, out: &str) -> Result<String, Refusal> {
    let dir = folder(app, out)?;
    let page = brittle_report::html::study_report(&dir).map_err(|e| Refusal::new(409, e.to_string()))?;
    brittle_report::write_atomic(&dir.join("report.html"), page.as_bytes()).map_err(internal)?;
    Ok(format!("results/{out}/report.html"))
}

/// Replay one run of a folder (the CLI's `brittle replay`, with `frames` VTK frames) into
/// `runs/ID/`.
pub fn replay(app: &App, out: &str, run: &str, frames: Option<u32>) -> Result<String, Refusal> {
    let dir = folder(app, out)?;
    if app.store.run(out, run).map_err(internal)?.is_none() {
        return Err(Refusal::new(404, format!("results/{out}: no run {run}")));
    }
    let exe = std::env::current_exe().map_err(internal)?;
    let mut cmd = std::process::Command::new(exe);
    cmd.arg("replay").arg(&dir).arg(run);
    if let Some(n) = frames {
        cmd.arg("--frames").arg(n.to_string());
    }
    let o = cmd.output().map_err(internal)?;
    if !o.status.success() {
        let err = String::from_utf8_lossy(&o.stderr);
        let line = err.lines().rev().find(|l| l.starts_with("error: ")).unwrap_or("the replay failed").trim_start_matches("error: ").to_string();
        return Err(Refusal::new(if o.status.code() == Some(2) { 400 } else { 500 }, line));
    }
    Ok(format!("results/{out}/runs/{run}"))
}
