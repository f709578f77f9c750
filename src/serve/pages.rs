//! The HTML pages, rendered on the server (maud): the queue and the study folders, a study, a
//! run, a job, and two studies or levels side by side. The only script is the few lines that
//! follow `/events` and write the queue's progress into the page; everything else works
//! without it.

use super::actions::{self, Refusal};
use super::auth::Session;
use super::store::{now, Job, JobState};
use super::web::RunQuery;
use super::App;
use axum::extract::{Path as UrlPath, Query, State};
use axum::http::HeaderMap;
use maud::{html, Markup, PreEscaped, DOCTYPE};
use std::path::Path;
use std::sync::Arc;

type St = State<Arc<App>>;

/// Runs per page of a study's run table.
const RUNS_PER_PAGE: i64 = 50;

const STYLE: &str = "body{font:14px/1.45 system-ui,sans-serif;margin:1.5em auto;max-width:1200px;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}th{background:#f3f3f3}\
td.l,th.l{text-align:left}.scroll{overflow-x:auto;max-height:32em}img.plot{max-width:100%;max-height:40em;border:1px solid #ddd;margin:.4em 0}\
form.inline{display:inline}pre{background:#f7f7f7;padding:.6em;overflow-x:auto;max-height:24em}progress{width:9em}\
.state-error,.state-done-with-failures{color:#a00}.state-done{color:#070}.muted{color:#777}nav a{margin-right:1em}";

/// The follower of `/events`: each job row's cells by id.
const SCRIPT: &str = "const es=new EventSource('/events');es.addEventListener('jobs',e=>{for(const j of JSON.parse(e.data)){\
const r=document.getElementById('job-'+j.id);if(!r)continue;const set=(k,v)=>{const c=r.querySelector('.'+k);if(c)c.textContent=v};\
set('state',j.state);set('done',j.total?j.done+'/'+j.total:j.done);set('rate',j.rate_per_min==null?'—':j.rate_per_min.toFixed(1));\
set('eta',j.eta_s==null?'—':Math.round(j.eta_s)+' s');set('failed',j.failed);set('message',j.message);\
if(j.state!=='queued'&&j.state!=='running'){const f=r.querySelector('form[action$=\"/cancel\"]');if(f)f.remove()}const p=r.querySelector('progress');if(p&&j.total){p.max=j.total;p.value=j.done}r.querySelector('.state').className='state l state-'+j.state}});";

fn internal(e: impl std::fmt::Display) -> Refusal {
    Refusal::new(500, e.to_string())
}

fn session(app: &App, headers: &HeaderMap) -> Option<Session> {
    let id = super::auth::cookie_of(headers.get(axum::http::header::COOKIE).and_then(|v| v.to_str().ok()))?;
    app.auth.session(&id)
}

fn layout(title: &str, app: &App, s: &Option<Session>, body: Markup) -> Markup {
    html! {
        (DOCTYPE)
        html lang="en" {
            head { meta charset="utf-8"; title { (title) " — brittle" } style { (PreEscaped(STYLE)) } }
            body {
                nav {
                    a href="/" { "brittle serve" }
                    @if app.auth.writable() {
                        @match s {
                            Some(s) => form.inline method="post" action="/logout" { input type="hidden" name="csrf" value=(s.csrf); button { "log out" } }
                            None => form.inline method="post" action="/login" { input type="password" name="token" placeholder="token" autocomplete="off"; " " button { "log in" } }
                        }
                    } @else {
                        span.muted { "read-only (started without --token-file)" }
                    }
                }
                h1 { (title) }
                (body)
            }
        }
    }
}

/// A hidden CSRF field and a button, posting to `action`.
fn button(s: &Session, action: &str, label: &str) -> Markup {
    html! { form.inline method="post" action=(action) { input type="hidden" name="csrf" value=(s.csrf); button { (label) } } }
}

/// A job's live numbers: runs done (in its folder's journals), planned, failed, the rate since
/// it started and the time left at that rate.
pub fn progress(app: &App, j: &Job) -> serde_json::Value {
    let row = app.store.study(&j.out).ok().flatten();
    let done = row.as_ref().map(|r| r.runs).unwrap_or(0);
    let failed = row.as_ref().map(|r| r.failed).unwrap_or(0);
    let rate = match (j.state, j.started) {
        (JobState::Running, Some(t)) if now() > t + 1.0 => Some((done - j.done_at_start).max(0) as f64 / (now() - t) * 60.0),
        _ => None,
    };
    let eta = match (rate, j.total) {
        (Some(r), Some(total)) if r > 0.0 => Some((total - done).max(0) as f64 / r * 60.0),
        _ => None,
    };
    serde_json::json!({ "id": j.id, "out": j.out, "state": j.state.as_str(), "done": done, "total": j.total, "failed": failed, "rate_per_min": rate, "eta_s": eta, "message": j.message })
}

/// A job with its progress, for the API.
pub fn job_json(app: &App, id: i64) -> Result<serde_json::Value, Refusal> {
    let j = app.store.job(id).map_err(internal)?.ok_or_else(|| Refusal::new(404, format!("job {id}: no such job")))?;
    let mut v = serde_json::to_value(&j).unwrap_or_default();
    v["progress"] = progress(app, &j);
    Ok(v)
}

fn shipped_studies() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir("studies")
        .map(|it| it.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "toml")).filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned())).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn jobs_table(app: &App, s: &Option<Session>, jobs: &[Job]) -> Markup {
    html! {
        table {
            tr { th { "job" } th.l { "study" } th.l { "state" } th { "progress" } th { "runs" } th { "runs/min" } th { "ETA" } th { "failed" } th.l { "message" } @if s.is_some() { th.l { "" } } }
            @for j in jobs {
                @let p = progress(app, j);
                tr id=(format!("job-{}", j.id)) {
                    td { a href=(format!("/jobs/{}", j.id)) { (j.id) } }
                    td.l { a href=(format!("/studies/{}", j.out)) { (j.out) } @if j.quick { " (quick)" } }
                    td class=(format!("state l state-{}", j.state.as_str())) { (j.state.as_str()) }
                    td { @if let Some(t) = j.total { progress max=(t) value=(p["done"].as_i64().unwrap_or(0)) {} } }
                    td.done { (p["done"]) @if let Some(t) = j.total { "/" (t) } }
                    td.rate { (p["rate_per_min"].as_f64().map(|r| format!("{r:.1}")).unwrap_or("—".into())) }
                    td.eta { (p["eta_s"].as_f64().map(|r| format!("{r:.0} s")).unwrap_or("—".into())) }
                    td.failed { (p["failed"]) }
                    td.l.message { (j.message) }
                    @if let Some(s) = s {
                        td.l {
                            @if j.state.live() { (button(s, &format!("/jobs/{}/cancel", j.id), "cancel")) }
                            @else {
                                (button(s, &format!("/jobs/{}/resubmit", j.id), "resubmit"))
                                @if j.state == JobState::Failures { " " (button(s, &format!("/jobs/{}/retry", j.id), "retry failed runs")) }
                            }
                        }
                    }
                }
            }
        }
    }
}

fn submit_form(app: &App, s: &Session) -> Markup {
    html! {
        h2 { "Submit a study" }
        form method="post" action="/submit" id="submit" {
            input type="hidden" name="csrf" value=(s.csrf);
            label { "shipped study " select name="study" { @for n in shipped_studies() { option value=(n) { (n) } } } }
            " " label { input type="checkbox" name="quick" checked; " --quick" }
            " " label { "threads " input type="number" name="threads" min="1" style="width:4em"; }
            @if app.executor == super::ExecutorKind::Slurm { " " label { "array tasks " input type="number" name="tasks" min="1" value="2" style="width:4em"; } }
            details { summary { "…or your own study file" }
                p { label { "name " input type="text" name="name" pattern="[A-Za-z0-9_][A-Za-z0-9_-]*" maxlength="64"; } }
                textarea name="text" rows="10" cols="80" placeholder="seed = 1\nlevels = [0.0]\n…" {}
            }
            p { button type="submit" { "submit" } }
        }
    }
}

pub async fn home(State(app): St, headers: HeaderMap) -> Result<Markup, Refusal> {
    tokio::task::spawn_blocking(move || {
        let s = session(&app, &headers);
        let jobs = app.store.jobs(100).map_err(internal)?;
        let studies = app.store.studies().map_err(internal)?;
        let body = html! {
            @if let Some(s) = &s { (submit_form(&app, s)) }
            h2 { "Queue" }
            @if jobs.is_empty() { p.muted { "nothing submitted yet" } } @else { (jobs_table(&app, &s, &jobs)) }
            h2 { "Study folders" }
            table {
                tr { th.l { "folder" } th.l { "tables" } th { "runs" } th { "failed" } }
                @for st in &studies {
                    tr { td.l { a href=(format!("/studies/{}", st.out)) { (st.out) } } td.l { @if st.finished { "written" } @else { span.muted { "not yet" } } } td { (st.runs) } td { (st.failed) } }
                }
            }
            h2 { "Compare" }
            form method="get" action="/compare" {
                select name="a" { @for st in &studies { option { (st.out) } } } " against "
                select name="b" { @for st in &studies { option { (st.out) } } }
                " " label { "levels (optional) " input type="text" name="la" placeholder="e.g. 0" style="width:4em"; " and " input type="text" name="lb" placeholder="e.g. 0.16" style="width:4em"; }
                " " button { "compare" }
            }
            script { (PreEscaped(SCRIPT)) }
        };
        Ok(layout("Studies", &app, &s, body))
    })
    .await
    .map_err(internal)?
}

/// The files of a folder (not its sub-folders), sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir).map(|it| it.filter_map(|e| e.ok()).filter(|e| e.path().is_file()).map(|e| e.file_name().to_string_lossy().into_owned()).filter(|n| !n.starts_with('.')).collect()).unwrap_or_default();
    v.sort();
    v
}

fn runs_table(out: &str, q: &RunQuery, total: i64, rows: &[super::store::RunRow]) -> Markup {
    let pages = (total + RUNS_PER_PAGE - 1) / RUNS_PER_PAGE;
    let page = q.page.unwrap_or(0).clamp(0, (pages - 1).max(0));
    let link = |p: i64| format!("/studies/{out}?status={}&q={}&page={p}#runs", q.status.clone().unwrap_or_default(), q.q.clone().unwrap_or_default());
    html! {
        h2 id="runs" { "Runs" }
        form method="get" action=(format!("/studies/{out}#runs")) {
            label { "status " select name="status" {
                option value="" { "any" }
                @for st in ["propagated", "arrested", "timeout", "unstable", "failed", "no-initiation"] { option value=(st) selected[q.status.as_deref() == Some(st)] { (st) } }
            } }
            " " label { "id contains " input type="text" name="q" value=(q.q.clone().unwrap_or_default()); }
            " " button { "filter" }
        }
        p { (total) " runs" @if pages > 1 { ", page " (page + 1) " of " (pages) " " @if page > 0 { a href=(link(page - 1)) { "← previous" } " " } @if page + 1 < pages { a href=(link(page + 1)) { "next →" } } } }
        div.scroll { table {
            tr { th.l { "run" } th.l { "status" } th { "level" } th { "crack" } th { "v/c2" } th.l { "error" } }
            @for r in rows {
                tr {
                    td.l { a href=(format!("/studies/{out}/runs/{}", r.id)) { (r.id) } }
                    td.l { (r.status) }
                    td { (r.level.map(|x| format!("{x}")).unwrap_or_default()) }
                    td { (r.crack.map(|x| format!("{x}")).unwrap_or_default()) }
                    td { (r.v_over_c2.map(|x| format!("{x:.4}")).unwrap_or_default()) }
                    td.l { (r.error.clone().unwrap_or_default()) }
                }
            }
        } }
    }
}

/// Runs of folder `out` in the index.
fn st_runs(app: &App, out: &str) -> i64 {
    app.store.study(out).ok().flatten().map(|s| s.runs).unwrap_or(0)
}

/// The study file a manifest names, when it is inside the root.
fn study_file_text(manifest: &serde_json::Value) -> Option<(String, String)> {
    let p = manifest.get("study_file")?.as_str()?;
    let path = Path::new(p);
    let root = std::env::current_dir().ok()?;
    let full = std::fs::canonicalize(path).ok()?;
    full.starts_with(&root).then(|| (p.to_string(), std::fs::read_to_string(&full).unwrap_or_default()))
}

pub async fn study(State(app): St, headers: HeaderMap, UrlPath(out): UrlPath<String>, Query(q): Query<RunQuery>) -> Result<Markup, Refusal> {
    tokio::task::spawn_blocking(move || {
        let dir = actions::folder(&app, &out)?;
        super::index::refresh(&app.store, &out).map_err(|e| Refusal::new(500, e))?;
        let s = session(&app, &headers);
        let (status, like) = (q.status.as_deref().filter(|x| !x.is_empty()), q.q.as_deref().filter(|x| !x.is_empty()));
        let page = q.page.unwrap_or(0).max(0);
        let (total, mut rows) = app.store.runs(&out, status, like, page, RUNS_PER_PAGE).map_err(internal)?;
        // A page past the last shows the last (as the table's numbering does).
        let last = ((total - 1) / RUNS_PER_PAGE).max(0);
        if page > last {
            rows = app.store.runs(&out, status, like, last, RUNS_PER_PAGE).map_err(internal)?.1;
        }
        let (_, failed) = app.store.runs(&out, Some("failed"), None, 0, 20).map_err(internal)?;
        let names = files(&dir);
        let manifest_text = std::fs::read_to_string(dir.join("manifest.json")).ok();
        let manifest: serde_json::Value = manifest_text.as_deref().and_then(|t| serde_json::from_str(t).ok()).unwrap_or_default();
        let latest = app.store.latest_job_on(&out).map_err(internal)?;
        let small: Vec<&String> = names.iter().filter(|n| n.ends_with(".csv") && !brittle_report::html::LARGE_TABLES.contains(&n.as_str())).collect();
        let body = html! {
            p {
                @if names.iter().any(|n| n == "report.html") { a href=(format!("/files/{out}/report.html")) { "report.html" } " " }
                @if let Some(s) = &s { @if manifest_text.is_some() { (button(s, &format!("/studies/{out}/report"), "write report.html")) } }
            }
            @if let Some(j) = &latest {
                p {
                    "Plan: " (j.total.map(|t| format!("{t} runs")).unwrap_or_else(|| "decided as it runs (adaptive)".into()))
                    " from " code { (j.source) } @if j.quick { " (--quick)" }
                    ", " (st_runs(&app, &out)) " in the journal; last job " a href=(format!("/jobs/{}", j.id)) { (j.id) } " " span class=(format!("state-{}", j.state.as_str())) { (j.state.as_str()) }
                }
            }
            p { "On this page: " a href="#tables" { "tables" } " · " a href="#plots" { "plots" } " · " a href="#runs" { "runs" } " · " a href="#downloads" { "downloads" } " · " a href="#study-file" { "study file" } }
            @if manifest_text.is_none() { p.muted { "No manifest yet: the study has not written its tables (running, stopped, or sharded and not merged)." } }
            h2 id="tables" { "Tables" }
            @for n in &small {
                h3 { (n) }
                (PreEscaped(brittle_report::html::csv_table(&std::fs::read_to_string(dir.join(n.as_str())).unwrap_or_default())))
            }
            h2 id="plots" { "Plots" }
            @for n in names.iter().filter(|n| n.ends_with(".svg")) {
                figure { img.plot src=(format!("/files/{out}/{n}")) alt=(n) loading="lazy"; figcaption { (n) } }
            }
            @if !failed.is_empty() {
                h2 { "Failed runs" }
                table { tr { th.l { "run" } th.l { "error" } } @for r in &failed { tr { td.l { a href=(format!("/studies/{out}/runs/{}", r.id)) { (r.id) } } td.l { (r.error.clone().unwrap_or_default()) } } } }
            }
            (runs_table(&out, &q, total, &rows))
            h2 id="downloads" { "Downloads" }
            ul { @for n in names.iter().filter(|n| !n.ends_with(".svg")) { li { a href=(format!("/files/{out}/{n}")) { (n) } } } }
            @if let Some((p, text)) = study_file_text(&manifest) { h2 id="study-file" { "Study file " code { (p) } } pre { (text) } }
            @if let Some(t) = &manifest_text { details { summary { "manifest.json" } pre { (t) } } }
        };
        Ok(layout(&out, &app, &s, body))
    })
    .await
    .map_err(internal)?
}

pub async fn run(State(app): St, headers: HeaderMap, UrlPath((out, id)): UrlPath<(String, String)>) -> Result<Markup, Refusal> {
    tokio::task::spawn_blocking(move || {
        let dir = actions::folder(&app, &out)?;
        let r = app.store.run(&out, &id).map_err(internal)?.ok_or_else(|| Refusal::new(404, format!("results/{out}: no run {id}")))?;
        let s = session(&app, &headers);
        let rdir = dir.join("runs").join(&id);
        let names = files(&rdir);
        let body = html! {
            p { a href=(format!("/studies/{out}")) { "← " (out) } }
            table {
                tr { th.l { "status" } td.l { (r.status) } }
                tr { th.l { "level" } td.l { (r.level.map(|x| x.to_string()).unwrap_or_default()) } }
                tr { th.l { "crack" } td.l { (r.crack.map(|x| x.to_string()).unwrap_or_default()) } }
                tr { th.l { "v/c2" } td.l { (r.v_over_c2.map(|x| format!("{x:.5}")).unwrap_or_default()) } }
                @if let Some(e) = &r.error { tr { th.l { "error" } td.l { (e) } } }
            }
            @if names.is_empty() { p.muted { "No pictures yet: replay the run (bit for bit, from the journal) to draw them." } }
            @for n in names.iter().filter(|n| n.ends_with(".svg")) { figure { img.plot src=(format!("/files/{out}/runs/{id}/{n}")) alt=(n); figcaption { (n) } } }
            ul { @for n in names.iter().filter(|n| !n.ends_with(".svg")) { li { a href=(format!("/files/{out}/runs/{id}/{n}")) { (n) } } } }
            @if let Some(s) = &s {
                form method="post" action=(format!("/studies/{out}/runs/{id}/replay")) {
                    input type="hidden" name="csrf" value=(s.csrf);
                    label { "VTK frames (optional) " input type="number" name="frames" min="1" style="width:5em"; }
                    " " button { "replay" }
                }
            }
        };
        Ok(layout(&format!("{out} · {id}"), &app, &s, body))
    })
    .await
    .map_err(internal)?
}

pub async fn job(State(app): St, headers: HeaderMap, UrlPath(id): UrlPath<i64>) -> Result<Markup, Refusal> {
    tokio::task::spawn_blocking(move || {
        let j = app.store.job(id).map_err(internal)?.ok_or_else(|| Refusal::new(404, format!("job {id}: no such job")))?;
        let s = session(&app, &headers);
        let log = std::fs::read_to_string(Path::new(super::STATE_DIR).join("logs").join(format!("job-{id}.log"))).unwrap_or_default();
        let tail: Vec<&str> = log.lines().rev().take(80).collect::<Vec<_>>().into_iter().rev().collect();
        let body = html! {
            (jobs_table(&app, &s, std::slice::from_ref(&j)))
            p { "study file " code { (j.source) } ", into " a href=(format!("/studies/{}", j.out)) { "results/" (j.out) } ", " (j.executor) " executor" }
            h2 { "Log (last lines)" }
            pre { (tail.join("\n")) }
            script { (PreEscaped(SCRIPT)) }
        };
        Ok(layout(&format!("Job {id}"), &app, &s, body))
    })
    .await
    .map_err(internal)?
}

#[derive(serde::Deserialize)]
pub struct CompareQuery {
    pub a: String,
    pub b: String,
    #[serde(default)]
    pub la: Option<String>,
    #[serde(default)]
    pub lb: Option<String>,
}

/// A summary's rows by (level, crack): runs, propagated fraction, mean v/c2.
type Cells = Vec<((f64, f64), (String, String, Option<f64>))>;

fn summary_cells(dir: &Path) -> Cells {
    let text = std::fs::read_to_string(dir.join("summary.csv")).unwrap_or_default();
    let mut lines = text.lines();
    let Some(head) = lines.next() else { return Vec::new() };
    let cols: Vec<&str> = head.split(',').collect();
    let at = |n: &str| cols.iter().position(|c| *c == n);
    let (Some(l), Some(c)) = (at("level"), at("crack")) else { return Vec::new() };
    let (n, pf, v) = (at("runs"), at("propagated_fraction"), at("mean_v_over_c2"));
    lines
        .filter_map(|line| {
            let f: Vec<&str> = line.split(',').collect();
            let g = |i: Option<usize>| i.and_then(|i| f.get(i)).copied().unwrap_or("").to_string();
            Some(((f.get(l)?.parse().ok()?, f.get(c)?.parse().ok()?), (g(n), g(pf), g(v).parse().ok())))
        })
        .collect()
}

fn level_arg(s: &Option<String>, key: &str) -> Result<Option<f64>, Refusal> {
    match s.as_deref().map(str::trim).filter(|x| !x.is_empty()) {
        None => Ok(None),
        Some(x) => x.parse().map(Some).map_err(|_| Refusal::new(400, format!("{key}: {x:?} is not a number"))),
    }
}

pub async fn compare(State(app): St, headers: HeaderMap, Query(q): Query<CompareQuery>) -> Result<Markup, Refusal> {
    tokio::task::spawn_blocking(move || {
        let (da, db) = (actions::folder(&app, &q.a)?, actions::folder(&app, &q.b)?);
        let (la, lb) = (level_arg(&q.la, "la")?, level_arg(&q.lb, "lb")?);
        // One level given stands for both; none: each level against the same level.
        let (la, lb) = (la.or(lb), lb.or(la));
        let (ca, cb) = (summary_cells(&da), summary_cells(&db));
        let mut pairs = Vec::new();
        for ((lva, cra), a) in ca.iter().filter(|((l, _), _)| la.is_none_or(|x| x == *l)) {
            for ((lvb, crb), b) in cb.iter().filter(|((l, _), _)| lb.map_or(*l == *lva, |x| x == *l)) {
                if cra == crb {
                    pairs.push((*lva, *lvb, *cra, a.clone(), b.clone()));
                }
            }
        }
        let s = session(&app, &headers);
        let body = html! {
            p { "Mean v/c2 at the same crack lengths (a0/l0 in the strip's cells), from each folder's " code { "summary.csv" } "." }
            @if pairs.is_empty() { p { "No common crack lengths" @if la.is_some() || lb.is_some() { " at these levels" } " (or a folder without a strip summary)." } }
            @else {
                table {
                    tr { th { "level " (q.a) } th { "level " (q.b) } th { "crack" } th { "runs " (q.a) } th { "propagated" } th { "mean v/c2" } th { "runs " (q.b) } th { "propagated" } th { "mean v/c2" } th { "difference" } }
                    @for (lva, lvb, c, a, b) in &pairs {
                        tr {
                            td { (lva) } td { (lvb) } td { (c) }
                            td { (a.0) } td { (a.1) } td { (a.2.map(|x| format!("{x:.4}")).unwrap_or("—".into())) }
                            td { (b.0) } td { (b.1) } td { (b.2.map(|x| format!("{x:.4}")).unwrap_or("—".into())) }
                            td { (match (a.2, b.2) { (Some(x), Some(y)) => format!("{:+.4}", y - x), _ => "—".into() }) }
                        }
                    }
                }
            }
        };
        Ok(layout(&format!("{} against {}", q.a, q.b), &app, &s, body))
    })
    .await
    .map_err(internal)?
}
