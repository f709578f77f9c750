//! `brittle serve`: a study service for a group on one workstation or a Slurm login node — a
//! queue, live progress and every result in a browser — as one process with no broker.
//!
//! A fourth floor beside the CLI: it validates a submission with the CLI's own checks (so a
//! refusal is the line `brittle study` would print), runs studies with the CLI's own commands
//! (see [`executor`]), and shows what the journals, tables and plots of `results/` hold (see
//! [`index`]); it computes no result of its own. The journals are the source of truth; the
//! SQLite database holds the queue and an index rebuilt from them on every start.
//!
//! Shape: [`store`] (the database), [`index`] (journals into it), [`executor`] (the one
//! thread that runs studies), [`auth`] (tokens, sessions, CSRF), [`actions`] (what a request
//! may change, shared by the API and the pages), [`web`] (routes, the API, files, events) and
//! [`pages`] (the HTML).

pub mod actions;
pub mod auth;
pub mod executor;
pub mod index;
pub mod pages;
pub mod store;
pub mod web;

use crate::Failure;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
pub use store::ExecutorKind;

/// The address served when none is given.
pub const DEFAULT_LISTEN: &str = "127.0.0.1:8321";
/// The service's own files under the root: the database, the job logs, the uploads, the
/// request log.
pub const STATE_DIR: &str = ".brittle-serve";
/// The nice value of the threads that answer requests: above the studies' own (0), so that a
/// crowd of readers takes CPU from the server's answers before it takes any from a study.
pub const SERVER_NICE: i32 = 10;

/// Lower this thread's priority to [`SERVER_NICE`] (Linux: a nice value is per thread).
fn lower_priority() {
    // SAFETY: setpriority on this thread's own id changes only its scheduling weight.
    unsafe {
        libc::setpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t, SERVER_NICE);
    }
}

/// The largest request body taken (a study file is a few kB).
pub const MAX_BODY_BYTES: usize = 256 * 1024;

pub struct ServeArgs {
    pub root: PathBuf,
    pub listen: String,
    pub token_file: Option<PathBuf>,
    pub executor: ExecutorKind,
}

/// What every request handler shares.
pub struct App {
    pub root: PathBuf,
    pub store: store::Store,
    pub auth: auth::Auth,
    pub executor: ExecutorKind,
    pub shutdown: Arc<AtomicBool>,
    pub access_log: Mutex<std::fs::File>,
    /// The live-progress snapshot, shared by every event stream for a moment.
    pub progress_cache: Mutex<Option<(std::time::Instant, String)>>,
    /// The queue's progress, made once a second for every open event stream together.
    pub progress: tokio::sync::watch::Receiver<String>,
    /// Pages and API answers to readers without a session, by URL, for a moment (see
    /// `web::micro_cache`).
    pub page_cache: Mutex<std::collections::HashMap<String, web::Cached>>,
}

fn state_dirs(root: &Path) -> Result<PathBuf, Failure> {
    let dir = root.join(STATE_DIR);
    for d in [dir.clone(), dir.join("logs"), dir.join("uploads")] {
        std::fs::create_dir_all(&d).map_err(|e| Failure::input(format!("{}: cannot create it: {e}", d.display())))?;
    }
    Ok(dir)
}

/// The checks made before anything starts: the root, the address, the tokens, the executor.
fn checked(a: &ServeArgs) -> Result<(PathBuf, SocketAddr, Vec<String>), Failure> {
    let root = std::fs::canonicalize(&a.root).map_err(|e| Failure::input(format!("--root {}: {e}", a.root.display())))?;
    if !root.is_dir() {
        return Err(Failure::input(format!("--root {}: not a folder", a.root.display())));
    }
    let addr: SocketAddr = a.listen.parse().map_err(|_| Failure::input(format!("--listen {}: not an address and port (e.g. {DEFAULT_LISTEN})", a.listen)))?;
    let hashes = match &a.token_file {
        Some(f) => auth::read_token_file(f).map_err(Failure::input)?,
        None => Vec::new(),
    };
    if !addr.ip().is_loopback() && hashes.is_empty() {
        return Err(Failure::input(format!(
            "--listen {addr}: not a loopback address; serving beyond this machine needs --token-file F (make a token with `brittle token F`)"
        )));
    }
    if a.executor == ExecutorKind::Slurm && std::process::Command::new("sbatch").arg("--version").output().map(|o| !o.status.success()).unwrap_or(true) {
        return Err(Failure::input("--executor slurm: sbatch cannot be run here; is Slurm installed and SLURM_CONF set?"));
    }
    Ok((root, addr, hashes))
}

/// `brittle serve`.
pub fn serve(a: ServeArgs) -> Result<u8, Failure> {
    let (root, addr, hashes) = checked(&a)?;
    std::env::set_current_dir(&root).map_err(|e| Failure::input(format!("--root {}: {e}", root.display())))?;
    let state = state_dirs(&root)?;
    let _lock = lock_root(&state, &a.root)?;
    let db = state.join("queue.sqlite");
    let store = store::Store::open(&db).map_err(|e| Failure::input(format!("{}: {e}", db.display())))?;
    let resumed = store.requeue_running().map_err(|e| Failure::input(format!("{}: {e}", db.display())))?;
    let folders = index::clear(&store).map_err(Failure::input)?;
    let n_folders = folders.len();
    {
        let store = store.clone();
        let started = std::time::Instant::now();
        std::thread::Builder::new()
            .name("index".into())
            .spawn(move || match index::fill(&store, &folders) {
                Ok(()) => eprintln!("brittle serve: {} study folders indexed in {:.1} s", folders.len(), started.elapsed().as_secs_f64()),
                Err(e) => eprintln!("brittle serve: the index stopped: {e}"),
            })
            .map_err(|e| Failure { code: 1, message: e.to_string() })?;
    }
    let shutdown = Arc::new(AtomicBool::new(false));
    let exe = std::env::current_exe().map_err(|e| Failure { code: 1, message: format!("cannot find this program's path: {e}") })?;
    let ex = executor::Executor { store: store.clone(), kind: a.executor, shutdown: shutdown.clone(), logs: state.join("logs"), exe };
    let access = std::fs::OpenOptions::new().create(true).append(true).open(state.join("access.log")).map_err(|e| Failure::input(format!("{}: {e}", state.join("access.log").display())))?;
    let (progress_tx, progress_rx) = tokio::sync::watch::channel(String::from("[]"));
    let app = Arc::new(App {
        root: root.clone(),
        store,
        auth: auth::Auth::new(hashes),
        executor: a.executor,
        shutdown: shutdown.clone(),
        access_log: Mutex::new(access),
        progress_cache: Mutex::new(None),
        page_cache: Mutex::new(std::collections::HashMap::new()),
        progress: progress_rx,
    });
    let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(2).on_thread_start(lower_priority).enable_all().build().map_err(|e| Failure { code: 1, message: format!("cannot start the runtime: {e}") })?;
    let listener = rt.block_on(tokio::net::TcpListener::bind(addr)).map_err(|e| Failure::input(format!("--listen {addr}: cannot listen there: {e}")))?;
    let local = listener.local_addr().map_err(|e| Failure { code: 1, message: e.to_string() })?;
    // The executor's thread spawns the studies: a child's parent-death signal follows the
    // thread that spawned it, so that thread lives as long as the server.
    let worker = std::thread::Builder::new().name("executor".into()).spawn(move || ex.run()).map_err(|e| Failure { code: 1, message: e.to_string() })?;
    // After the executor's thread is made (it keeps the studies' priority): this thread accepts
    // the connections.
    lower_priority();
    println!(
        "brittle serve: http://{local}/ — root {}, {} executor, {}; indexing {n_folders} study folders{}",
        root.display(),
        a.executor.as_str(),
        if app.auth.writable() { "changes need a token" } else { "read-only (no --token-file)" },
        if resumed > 0 { format!(", {resumed} interrupted jobs queued again") } else { String::new() }
    );
    use std::io::Write;
    let _ = std::io::stdout().flush();
    rt.spawn(web::publish_progress(app.clone(), progress_tx));
    let router = web::router(app.clone());
    let stop = shutdown.clone();
    let watched = app.clone();
    let served = rt.block_on(async move {
        axum::serve(listener, router).with_graceful_shutdown(async move {
            wait_for_signal().await;
            let running = watched.store.jobs(1000).map(|j| j.iter().any(|j| j.state == store::JobState::Running)).unwrap_or(true);
            if running {
                eprintln!("brittle serve: stopping: the running study finishes its runs in flight and goes back to the queue");
            } else {
                eprintln!("brittle serve: stopping (no study was running)");
            }
            stop.store(true, Ordering::SeqCst);
        })
        .await
    });
    shutdown.store(true, Ordering::SeqCst);
    let _ = worker.join();
    served.map_err(|e| Failure { code: 1, message: format!("the server stopped: {e}") })?;
    eprintln!("brittle serve: stopped");
    Ok(0)
}

/// One server per root: two would run the same queued job twice. The lock is held for the
/// server's life and released by the kernel however it ends (a `kill -9` included).
fn lock_root(state: &Path, root: &Path) -> Result<std::fs::File, Failure> {
    use std::io::Write;
    let path = state.join("serve.lock");
    let mut f = std::fs::OpenOptions::new().create(true).truncate(false).read(true).write(true).open(&path).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    match f.try_lock() {
        Ok(()) => {
            let _ = f.set_len(0).and_then(|_| writeln!(f, "{}", std::process::id()));
            Ok(f)
        }
        Err(std::fs::TryLockError::WouldBlock) => {
            let pid = std::fs::read_to_string(&path).unwrap_or_default();
            Err(Failure::input(format!("--root {}: another brittle serve (pid {}) serves this folder", root.display(), pid.trim())))
        }
        Err(std::fs::TryLockError::Error(e)) => Err(Failure::input(format!("{}: cannot lock: {e}", path.display()))),
    }
}

async fn wait_for_signal() {
    use tokio::signal::unix::{signal, SignalKind};
    match (signal(SignalKind::terminate()), signal(SignalKind::interrupt())) {
        (Ok(mut t), Ok(mut i)) => {
            tokio::select! {
                _ = t.recv() => {}
                _ = i.recv() => {}
            }
        }
        _ => std::future::pending::<()>().await,
    }
}

/// `brittle token FILE`: a new token, printed once; its argon2 hash appended to FILE (created
/// readable by its owner only).
pub fn token(file: &Path) -> Result<u8, Failure> {
    use std::io::Write;
    use std::os::unix::fs::OpenOptionsExt;
    let (token, hash) = auth::new_token().map_err(|e| Failure { code: 1, message: e })?;
    let mut f = std::fs::OpenOptions::new().create(true).append(true).mode(0o600).open(file).map_err(|e| Failure::input(format!("{}: cannot open it: {e}", file.display())))?;
    writeln!(f, "{hash}").and_then(|_| f.sync_all()).map_err(|e| Failure::input(format!("{}: cannot write it: {e}", file.display())))?;
    println!("{token}");
    eprintln!("the token above is shown once; its argon2 hash was appended to {} (give it to `brittle serve --token-file {}`)", file.display(), file.display());
    Ok(0)
}
