//! The routes: the JSON API (`/api/…`), the pages and their forms, file downloads, the live
//! progress stream (`/events`), and the request log every one of them passes through.
//!
//! Reading is open to anyone who can reach the server; changing anything needs a token (see
//! [`super::auth`]): a POST is refused 401 without one, 403 from another site, 413 when its body
//! is larger than [`super::MAX_BODY_BYTES`].

use super::actions::{self, Refusal, Submission};
use super::{pages, App};
use axum::extract::{DefaultBodyLimit, Form, Path as UrlPath, Query, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::middleware::Next;
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use axum::{Json, Router};
use std::sync::Arc;

type St = State<Arc<App>>;

impl IntoResponse for Refusal {
    fn into_response(self) -> Response {
        let code = StatusCode::from_u16(self.status).unwrap_or(StatusCode::INTERNAL_SERVER_ERROR);
        (code, [(header::CONTENT_TYPE, "text/plain; charset=utf-8")], format!("{}\n", self.message)).into_response()
    }
}

pub fn router(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(pages::home))
        .route("/studies/{out}", get(pages::study))
        .route("/studies/{out}/runs/{id}", get(pages::run))
        .route("/jobs/{id}", get(pages::job))
        .route("/compare", get(pages::compare))
        .route("/files/{out}/{*path}", get(file))
        .route("/events", get(events))
        .route("/login", post(login))
        .route("/logout", post(logout))
        .route("/submit", post(form_submit))
        .route("/jobs/{id}/{action}", post(form_job))
        .route("/studies/{out}/report", post(form_report))
        .route("/studies/{out}/runs/{id}/replay", post(form_replay))
        .route("/api/jobs", get(api_jobs).post(api_submit))
        .route("/api/jobs/{id}", get(api_job))
        .route("/api/jobs/{id}/{action}", post(api_job_action))
        .route("/api/studies", get(api_studies))
        .route("/api/studies/{out}/runs", get(api_runs))
        .route("/api/studies/{out}/report", post(api_report))
        .route("/api/studies/{out}/runs/{id}/replay", post(api_replay))
        .layer(DefaultBodyLimit::max(super::MAX_BODY_BYTES))
        .layer(axum::middleware::from_fn_with_state(app.clone(), micro_cache))
        .layer(axum::middleware::from_fn_with_state(app.clone(), log_request))
        .with_state(app)
}

/// Every request, one line in `.brittle-serve/access.log`: time, method, path, status, ms.
async fn log_request(State(app): St, req: Request, next: Next) -> Response {
    let (method, path) = (req.method().clone(), req.uri().path().to_string());
    let t = std::time::Instant::now();
    let mut resp = next.run(req).await;
    resp.headers_mut().insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    let line = format!("{:.3} {method} {path} {} {:.1}ms\n", super::store::now(), resp.status().as_u16(), t.elapsed().as_secs_f64() * 1e3);
    if let Ok(mut f) = app.access_log.lock() {
        use std::io::Write;
        let _ = f.write_all(line.as_bytes());
    }
    resp
}

/// How long a page or API answer serves other readers without a session: fifty open pages
/// polling cost one render a second, not fifty, and a reader sees at most a second's lag
/// (live progress comes from `/events` anyway).
const PAGE_FRESH: std::time::Duration = std::time::Duration::from_secs(1);
/// Answers kept at most (the oldest go first).
const PAGE_CACHE_ENTRIES: usize = 256;

/// A cached answer: when it was made, its content type and body.
#[derive(Clone)]
pub struct Cached {
    at: std::time::Instant,
    content_type: HeaderValue,
    body: axum::body::Bytes,
}

/// Serve a GET of a page or of the API's reads from the cache when a reader without a session
/// asked for the same URL less than [`PAGE_FRESH`] ago. A logged-in page (it carries its
/// session's CSRF value), a file, the event stream and every write pass through.
async fn micro_cache(State(app): St, req: Request, next: Next) -> Response {
    let path = req.uri().path();
    let cacheable = req.method() == axum::http::Method::GET && !path.starts_with("/files/") && path != "/events" && !req.headers().contains_key(header::COOKIE) && !req.headers().contains_key(header::AUTHORIZATION);
    if !cacheable {
        return next.run(req).await;
    }
    let key = req.uri().to_string();
    if let Some(c) = app.page_cache.lock().unwrap_or_else(|e| e.into_inner()).get(&key).filter(|c| c.at.elapsed() < PAGE_FRESH).cloned() {
        return ([(header::CONTENT_TYPE, c.content_type)], c.body).into_response();
    }
    let resp = next.run(req).await;
    if resp.status() != StatusCode::OK {
        return resp;
    }
    let (parts, body) = resp.into_parts();
    let Ok(bytes) = axum::body::to_bytes(body, usize::MAX).await else { return StatusCode::INTERNAL_SERVER_ERROR.into_response() };
    let content_type = parts.headers.get(header::CONTENT_TYPE).cloned().unwrap_or(HeaderValue::from_static("application/octet-stream"));
    {
        let mut cache = app.page_cache.lock().unwrap_or_else(|e| e.into_inner());
        if cache.len() >= PAGE_CACHE_ENTRIES {
            cache.retain(|_, c| c.at.elapsed() < PAGE_FRESH);
        }
        if cache.len() < PAGE_CACHE_ENTRIES {
            cache.insert(key, Cached { at: std::time::Instant::now(), content_type, body: bytes.clone() });
        }
    }
    Response::from_parts(parts, axum::body::Body::from(bytes))
}

/// The API's writer: a bearer token.
fn api_writer(app: &App, headers: &HeaderMap) -> Result<(), Refusal> {
    if !app.auth.writable() {
        return Err(Refusal::new(403, "read-only: this server was started without --token-file"));
    }
    let token = headers.get(header::AUTHORIZATION).and_then(|v| v.to_str().ok()).and_then(|v| v.strip_prefix("Bearer ")).map(str::trim);
    match token {
        None => Err(Refusal::new(401, "a change needs a token: send Authorization: Bearer TOKEN")),
        Some(t) if app.auth.check_token(t) => Ok(()),
        Some(_) => Err(Refusal::new(401, "the token is not one of this server's")),
    }
}

/// A page form's writer: a logged-in session, its CSRF value in the form, and, when the
/// browser says where the form came from, this server.
fn form_writer(app: &App, headers: &HeaderMap, csrf: &str) -> Result<(), Refusal> {
    if !app.auth.writable() {
        return Err(Refusal::new(403, "read-only: this server was started without --token-file"));
    }
    if let Some(origin) = headers.get(header::ORIGIN).and_then(|v| v.to_str().ok()) {
        let host = headers.get(header::HOST).and_then(|v| v.to_str().ok()).unwrap_or_default();
        let bare = origin.strip_prefix("http://").or_else(|| origin.strip_prefix("https://")).unwrap_or(origin);
        if bare != host {
            return Err(Refusal::new(403, format!("cross-site request refused (from {origin})")));
        }
    }
    let session = super::auth::cookie_of(headers.get(header::COOKIE).and_then(|v| v.to_str().ok())).and_then(|id| app.auth.session(&id));
    match session {
        None => Err(Refusal::new(401, "log in with a token first")),
        Some(s) if super::auth::same_secret(&s.csrf, csrf) => Ok(()),
        Some(_) => Err(Refusal::new(403, "cross-site request refused (the form's CSRF value is missing or stale; reload the page)")),
    }
}

/// Run blocking work (the database, the file system, a child) off the event loop.
async fn blocking<T: Send + 'static>(f: impl FnOnce() -> Result<T, Refusal> + Send + 'static) -> Result<T, Refusal> {
    tokio::task::spawn_blocking(f).await.map_err(|e| Refusal::new(500, e.to_string()))?
}

async fn api_jobs(State(app): St) -> Result<Json<Vec<super::store::Job>>, Refusal> {
    blocking(move || app.store.jobs(200).map_err(|e| Refusal::new(500, e.to_string()))).await.map(Json)
}

async fn api_job(State(app): St, UrlPath(id): UrlPath<i64>) -> Result<Json<serde_json::Value>, Refusal> {
    blocking(move || pages::job_json(&app, id)).await.map(Json)
}

async fn api_submit(State(app): St, headers: HeaderMap, Json(s): Json<Submission>) -> Result<(StatusCode, Json<super::store::Job>), Refusal> {
    api_writer(&app, &headers)?;
    blocking(move || actions::submit(&app, &s)).await.map(|j| (StatusCode::CREATED, Json(j)))
}

fn job_action(app: &App, id: i64, action: &str) -> Result<super::store::Job, Refusal> {
    match action {
        "cancel" => actions::cancel(app, id),
        "retry" => actions::retry(app, id),
        "resubmit" => actions::resubmit(app, id),
        _ => Err(Refusal::new(404, format!("{action}: not an action (cancel, retry, resubmit)"))),
    }
}

async fn api_job_action(State(app): St, headers: HeaderMap, UrlPath((id, action)): UrlPath<(i64, String)>) -> Result<Json<super::store::Job>, Refusal> {
    api_writer(&app, &headers)?;
    blocking(move || job_action(&app, id, &action)).await.map(Json)
}

async fn api_studies(State(app): St) -> Result<Json<Vec<super::store::StudyRow>>, Refusal> {
    blocking(move || app.store.studies().map_err(|e| Refusal::new(500, e.to_string()))).await.map(Json)
}

/// `?status=&q=&page=&per_page=`: one page of a study's runs.
#[derive(serde::Deserialize, Default)]
pub struct RunQuery {
    pub status: Option<String>,
    pub q: Option<String>,
    pub page: Option<i64>,
    pub per_page: Option<i64>,
}

/// Runs per page, at most.
pub const MAX_PER_PAGE: i64 = 500;

async fn api_runs(State(app): St, UrlPath(out): UrlPath<String>, Query(q): Query<RunQuery>) -> Result<Json<serde_json::Value>, Refusal> {
    blocking(move || {
        actions::folder(&app, &out)?;
        let per = q.per_page.unwrap_or(100).clamp(1, MAX_PER_PAGE);
        let (total, rows) = app.store.runs(&out, q.status.as_deref().filter(|s| !s.is_empty()), q.q.as_deref().filter(|s| !s.is_empty()), q.page.unwrap_or(0), per).map_err(|e| Refusal::new(500, e.to_string()))?;
        Ok(serde_json::json!({ "total": total, "page": q.page.unwrap_or(0), "per_page": per, "runs": rows }))
    })
    .await
    .map(Json)
}

async fn api_report(State(app): St, headers: HeaderMap, UrlPath(out): UrlPath<String>) -> Result<Json<serde_json::Value>, Refusal> {
    api_writer(&app, &headers)?;
    blocking(move || actions::report(&app, &out)).await.map(|p| Json(serde_json::json!({ "report": p })))
}

#[derive(serde::Deserialize, Default)]
pub struct ReplayQuery {
    pub frames: Option<u32>,
}

async fn api_replay(State(app): St, headers: HeaderMap, UrlPath((out, id)): UrlPath<(String, String)>, Query(q): Query<ReplayQuery>) -> Result<Json<serde_json::Value>, Refusal> {
    api_writer(&app, &headers)?;
    blocking(move || actions::replay(&app, &out, &id, q.frames)).await.map(|p| Json(serde_json::json!({ "folder": p })))
}

#[derive(serde::Deserialize)]
pub struct LoginForm {
    pub token: String,
}

async fn login(State(app): St, Form(f): Form<LoginForm>) -> Response {
    let t = f.token.trim().to_string();
    let app2 = app.clone();
    let session = tokio::task::spawn_blocking(move || app2.auth.login(&t)).await.ok().flatten();
    match session {
        Some((id, _)) => {
            let cookie = format!("{}={id}; HttpOnly; SameSite=Strict; Path=/", super::auth::COOKIE);
            ([(header::SET_COOKIE, cookie)], Redirect::to("/")).into_response()
        }
        None => Refusal::new(401, "the token is not one of this server's").into_response(),
    }
}

#[derive(serde::Deserialize)]
pub struct CsrfForm {
    #[serde(default)]
    pub csrf: String,
    #[serde(default)]
    pub frames: Option<String>,
}

async fn logout(State(app): St, headers: HeaderMap, Form(f): Form<CsrfForm>) -> Result<Response, Refusal> {
    form_writer(&app, &headers, &f.csrf)?;
    if let Some(id) = super::auth::cookie_of(headers.get(header::COOKIE).and_then(|v| v.to_str().ok())) {
        app.auth.logout(&id);
    }
    let gone = format!("{}=; HttpOnly; SameSite=Strict; Path=/; Max-Age=0", super::auth::COOKIE);
    Ok(([(header::SET_COOKIE, gone)], Redirect::to("/")).into_response())
}

/// The page's submit form (a checkbox sends "on" or nothing; empty fields are absent).
#[derive(serde::Deserialize)]
pub struct SubmitForm {
    #[serde(default)]
    pub csrf: String,
    #[serde(default)]
    pub study: String,
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub text: String,
    #[serde(default)]
    pub quick: Option<String>,
    #[serde(default)]
    pub threads: String,
    #[serde(default)]
    pub tasks: String,
}

fn number(field: &str, s: &str) -> Result<Option<i64>, Refusal> {
    let s = s.trim();
    if s.is_empty() {
        return Ok(None);
    }
    s.parse().map(Some).map_err(|_| Refusal::new(400, format!("{field}: {s:?} is not a whole number")))
}

async fn form_submit(State(app): St, headers: HeaderMap, Form(f): Form<SubmitForm>) -> Result<Redirect, Refusal> {
    form_writer(&app, &headers, &f.csrf)?;
    let text = (!f.text.trim().is_empty()).then(|| f.text.clone());
    let s = Submission {
        study: if text.is_some() { None } else { Some(f.study.clone()) },
        name: (!f.name.trim().is_empty()).then(|| f.name.clone()),
        text,
        quick: f.quick.is_some(),
        threads: number("threads", &f.threads)?,
        tasks: number("tasks", &f.tasks)?,
    };
    let j = blocking(move || actions::submit(&app, &s)).await?;
    Ok(Redirect::to(&format!("/#job-{}", j.id)))
}

async fn form_job(State(app): St, headers: HeaderMap, UrlPath((id, action)): UrlPath<(i64, String)>, Form(f): Form<CsrfForm>) -> Result<Redirect, Refusal> {
    form_writer(&app, &headers, &f.csrf)?;
    blocking(move || job_action(&app, id, &action)).await?;
    Ok(Redirect::to("/"))
}

async fn form_report(State(app): St, headers: HeaderMap, UrlPath(out): UrlPath<String>, Form(f): Form<CsrfForm>) -> Result<Redirect, Refusal> {
    form_writer(&app, &headers, &f.csrf)?;
    let o = out.clone();
    blocking(move || actions::report(&app, &o)).await?;
    Ok(Redirect::to(&format!("/files/{out}/report.html")))
}

async fn form_replay(State(app): St, headers: HeaderMap, UrlPath((out, id)): UrlPath<(String, String)>, Form(f): Form<CsrfForm>) -> Result<Redirect, Refusal> {
    form_writer(&app, &headers, &f.csrf)?;
    let frames = match f.frames.as_deref().map(str::trim).filter(|s| !s.is_empty()) {
        Some(s) => Some(s.parse::<u32>().map_err(|_| Refusal::new(400, format!("frames: {s:?} is not a whole number")))?),
        None => None,
    };
    let (o, i) = (out.clone(), id.clone());
    blocking(move || actions::replay(&app, &o, &i, frames)).await?;
    Ok(Redirect::to(&format!("/studies/{out}/runs/{id}")))
}

/// The content type of a file we serve, by its extension.
fn content_type(path: &std::path::Path) -> &'static str {
    match path.extension().and_then(|e| e.to_str()).unwrap_or_default() {
        "svg" => "image/svg+xml",
        "html" => "text/html; charset=utf-8",
        "csv" => "text/csv; charset=utf-8",
        "json" | "jsonl" => "application/json",
        "toml" | "log" | "txt" | "out" | "sbatch" => "text/plain; charset=utf-8",
        "png" => "image/png",
        "vtp" | "pvd" => "application/xml",
        _ => "application/octet-stream",
    }
}

/// A file of a study folder: only from inside `results/` (no `..`, no absolute path, and a
/// symbolic link that leads outside is refused like a missing file).
async fn file(State(app): St, UrlPath((out, path)): UrlPath<(String, String)>) -> Result<Response, Refusal> {
    blocking(move || {
        let not_here = || Refusal::new(404, format!("results/{out}/{path}: no such file here"));
        let rel = std::path::Path::new(&path);
        if rel.components().any(|c| !matches!(c, std::path::Component::Normal(_))) || out.contains('/') || out.starts_with('.') || out.is_empty() {
            return Err(Refusal::new(400, format!("{out}/{path}: only plain paths inside a study folder are served")));
        }
        let base = std::fs::canonicalize(app.root.join("results")).map_err(|_| not_here())?;
        let full = std::fs::canonicalize(base.join(&out).join(rel)).map_err(|_| not_here())?;
        if !full.starts_with(&base) || !full.is_file() {
            return Err(not_here());
        }
        let bytes = std::fs::read(&full).map_err(|_| not_here())?;
        let mut resp = ([(header::CONTENT_TYPE, content_type(&full))], bytes).into_response();
        if matches!(full.extension().and_then(|e| e.to_str()), Some("parquet" | "csv" | "jsonl")) {
            let name = full.file_name().and_then(|n| n.to_str()).unwrap_or("file").replace('"', "");
            if let Ok(v) = HeaderValue::from_str(&format!("attachment; filename=\"{out}-{name}\"")) {
                resp.headers_mut().insert(header::CONTENT_DISPOSITION, v);
            }
        }
        Ok(resp)
    })
    .await
}

/// How long one snapshot of the queue's progress serves every stream.
const PROGRESS_FRESH: std::time::Duration = std::time::Duration::from_millis(900);

/// The live jobs' progress as JSON, computed at most once per [`PROGRESS_FRESH`] for all
/// readers together (50 open pages cost the database one read a second, not fifty).
pub fn progress_snapshot(app: &App) -> String {
    let mut cache = app.progress_cache.lock().unwrap_or_else(|e| e.into_inner());
    if let Some((at, s)) = cache.as_ref() {
        if at.elapsed() < PROGRESS_FRESH {
            return s.clone();
        }
    }
    let jobs: Vec<serde_json::Value> = app.store.jobs(50).unwrap_or_default().iter().map(|j| pages::progress(app, j)).collect();
    let s = serde_json::to_string(&jobs).unwrap_or_else(|_| "[]".into());
    *cache = Some((std::time::Instant::now(), s.clone()));
    s
}

/// Make the queue's progress once a second for every open stream; when the server stops, the
/// sender goes and every stream ends.
pub async fn publish_progress(app: Arc<App>, tx: tokio::sync::watch::Sender<String>) {
    let mut tick = tokio::time::interval(std::time::Duration::from_secs(1));
    while !app.shutdown.load(std::sync::atomic::Ordering::SeqCst) {
        tick.tick().await;
        let a = app.clone();
        if let Ok(s) = tokio::task::spawn_blocking(move || progress_snapshot(&a)).await {
            tx.send_replace(s);
        }
    }
}

/// Server-sent events: `jobs`, the queue's progress, each time it is made (once a second),
/// until the server stops.
async fn events(State(app): St) -> impl IntoResponse {
    use axum::response::sse::{Event, KeepAlive, Sse};
    use tokio_stream::StreamExt;
    let stop = app.shutdown.clone();
    let stream = tokio_stream::wrappers::WatchStream::new(app.progress.clone())
        .take_while(move |_| !stop.load(std::sync::atomic::Ordering::SeqCst))
        .map(|data| Ok::<Event, std::convert::Infallible>(Event::default().event("jobs").data(data)));
    Sse::new(stream).keep_alive(KeepAlive::default())
}
