//! What makes a study safe to share and to leave running: an exclusive lock on its output
//! folder, a journal line never torn by Ctrl-C or SIGTERM, and progress that reaches a log file
//! and a non-terminal stderr as well as a terminal.

use crate::Failure;
use brittle_ensemble::journal::{Journal, RunRecord};
use brittle_ensemble::schedule::run_all;
use brittle_ensemble::study::{Plan, PlannedRun};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};

/// Seconds between progress lines when stderr is not a terminal (and in `progress.log`).
pub const PROGRESS_EVERY_S: u64 = 10;

/// The held lock on an output folder: the file is removed when the holder is done, so a
/// finished folder holds only results.
pub struct FolderLock {
    path: std::path::PathBuf,
    _file: std::fs::File,
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        // Removed while still held: a second brittle that opened the old file before this
        // unlink finds, once it has the lock, that the path no longer names its file, and
        // starts over on a new one (see `lock_folder`).
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Hold an exclusive lock on `dir` (one per shard, so the shards of a study can share it).
/// A second study into the same folder is refused with the holder's pid.
pub fn lock_folder(dir: &Path, shard: Option<(usize, usize)>) -> Result<FolderLock, Failure> {
    let name = match shard {
        None => ".brittle.lock".to_string(),
        Some((k, n)) => format!(".brittle-shard-{k}-of-{n}.lock"),
    };
    let path = dir.join(name);
    let d = dir.display();
    for _ in 0..LOCK_ATTEMPTS {
        let mut f = std::fs::OpenOptions::new().create(true).truncate(false).read(true).write(true).open(&path).map_err(|e| Failure::input(format!("{d}: cannot create the lock file: {e}")))?;
        match f.try_lock() {
            Ok(()) => {
                if !same_file(&f, &path) {
                    // The previous holder removed it between our open and our lock.
                    continue;
                }
                f.set_len(0).and_then(|_| writeln!(f, "{}", std::process::id())).map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
                return Ok(FolderLock { path, _file: f });
            }
            Err(std::fs::TryLockError::WouldBlock) => {
                let pid = std::fs::read_to_string(&path).unwrap_or_default();
                return Err(Failure::input(format!("{d}: another brittle (pid {}) is writing this folder; wait for it to finish or use another --out", pid.trim())));
            }
            Err(std::fs::TryLockError::Error(e)) => return Err(Failure::input(format!("{}: cannot lock: {e}", path.display()))),
        }
    }
    Err(Failure::input(format!("{}: the lock file kept being replaced by another brittle", path.display())))
}

/// The test suite's stand-in for a kill or a slow merge at a known point of `brittle merge`:
/// `BRITTLE_TEST_HALT_IN_MERGE=POINT` ends the process abruptly there (exit 137, as SIGKILL
/// would), `BRITTLE_TEST_PAUSE_IN_MERGE=POINT` sleeps two seconds there (holding the folder's
/// lock, so a second merge meets it). Points: `before-journal`, `before-tables`.
pub fn merge_hook(point: &str) {
    if std::env::var("BRITTLE_TEST_HALT_IN_MERGE").is_ok_and(|v| v == point) {
        std::process::exit(137);
    }
    if std::env::var("BRITTLE_TEST_PAUSE_IN_MERGE").is_ok_and(|v| v == point) {
        std::thread::sleep(std::time::Duration::from_secs(2));
    }
}

/// Runs finished in this process, over every call of [`run_guarded`] (an adaptive study makes
/// one a round).
static FINISHED_IN_PROCESS: AtomicUsize = AtomicUsize::new(0);

/// The test suite's stand-in for a kill or a Ctrl-C at a known point, instead of racing the
/// study with a poll: `BRITTLE_TEST_HALT_AFTER_RUNS=N` ends the process abruptly (no cleanup,
/// exit 137, as SIGKILL would), `BRITTLE_TEST_SIGINT_AFTER_RUNS=N` sends it SIGINT and
/// `BRITTLE_TEST_PAUSE_AFTER_RUNS=N` pauses (three seconds, or until the file
/// `BRITTLE_TEST_PAUSE_UNTIL` names exists), each right after the N-th run of
/// this invocation is in the journal. Unset, it costs one lookup per run.
fn test_hook(_finished_in_call: usize) {
    let finished = FINISHED_IN_PROCESS.fetch_add(1, Ordering::SeqCst) + 1;
    let at = |var: &str| std::env::var(var).ok().and_then(|v| v.parse::<usize>().ok());
    if at("BRITTLE_TEST_HALT_AFTER_RUNS") == Some(finished) {
        std::process::exit(137);
    }
    if at("BRITTLE_TEST_PAUSE_AFTER_RUNS") == Some(finished) {
        // A known quiet moment for a test to act under the study (break its file system, stop
        // its server): until the file `BRITTLE_TEST_PAUSE_UNTIL` names exists (the test's
        // "done"; at most a minute), or three seconds without one.
        match std::env::var_os("BRITTLE_TEST_PAUSE_UNTIL") {
            Some(release) => {
                let t0 = std::time::Instant::now();
                while !std::path::Path::new(&release).exists() && t0.elapsed() < std::time::Duration::from_secs(60) {
                    std::thread::sleep(std::time::Duration::from_millis(10));
                }
            }
            None => std::thread::sleep(std::time::Duration::from_secs(3)),
        }
    }
    if at("BRITTLE_TEST_SIGINT_AFTER_RUNS") == Some(finished) {
        // SAFETY: raise only delivers a signal to this process; the handler runs on its own
        // thread (ctrlc) and takes the journal, which this callback no longer holds.
        unsafe {
            libc::raise(libc::SIGINT);
        }
    }
}

/// The environment variable `brittle serve` sets on the studies it runs: the first SIGTERM (or
/// SIGINT) then lets the runs in flight finish and reach the journal and starts no more (the
/// study ends resumable, exit 130); a second ends the process at once. Without it a signal ends
/// the study at once, its journal intact (see [`run_guarded`]).
pub const FINISH_IN_FLIGHT_ENV: &str = "BRITTLE_FINISH_IN_FLIGHT_ON_SIGNAL";

/// Set while a journaled runner is running, so a signal in the finish-in-flight mode knows
/// whether finishing the runs in flight keeps them (a study without a journal has nothing to
/// keep and stops at once).
static JOURNALED: AtomicBool = AtomicBool::new(false);

/// Mark this process as running journaled runs (see [`FINISH_IN_FLIGHT_ENV`]).
pub fn journaled() {
    JOURNALED.store(true, Ordering::SeqCst);
}

/// In the finish-in-flight mode, the handler for the whole process (installed before any
/// study's own, which then keeps it).
pub fn install_finish_in_flight() {
    if std::env::var_os(FINISH_IN_FLIGHT_ENV).is_none() {
        return;
    }
    let asked = AtomicBool::new(false);
    let _ = ctrlc::set_handler(move || {
        if JOURNALED.load(Ordering::SeqCst) && !asked.swap(true, Ordering::SeqCst) {
            eprintln!("stopping: the runs in flight finish and reach the journal, no more start (a second signal stops at once)");
            brittle_ensemble::schedule::request_stop();
        } else {
            eprintln!("interrupted: stopped at once; rerun the same command to resume");
            std::process::exit(130);
        }
    });
}

/// After a runner returned: a stop that was asked for ends the command here, resumable, before
/// any table is written from a part of the plan.
pub fn stopped(done: usize, total: usize) -> Result<(), Failure> {
    if brittle_ensemble::schedule::stop_requested() {
        return Err(Failure { code: 130, message: format!("stopped on request: {done} of {total} runs done and in the journal; rerun the same command to resume") });
    }
    Ok(())
}

/// Opens of the lock file tried before giving up (each retry follows a holder that finished).
const LOCK_ATTEMPTS: usize = 8;

/// True when `path` still names the open file `f` (same device and inode).
fn same_file(f: &std::fs::File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (f.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

/// Run `todo` with the journal guarded: each finished run is appended in one write; on SIGINT or
/// SIGTERM the handler takes the journal (so no line is half written), says how far the study
/// got and exits 130; progress goes to the bar (terminal), to stderr every 10 s otherwise, and
/// to `progress.log` in the output folder.
#[allow(clippy::too_many_arguments)]
pub fn run_guarded(plan: &Plan, todo: &[PlannedRun], p: &str, threads: usize, journal: Journal, label: &str, total: usize, already: usize, dir: &Path) -> Result<Vec<RunRecord>, Failure> {
    journaled();
    let journal = Arc::new(Mutex::new(journal));
    let done = Arc::new(AtomicUsize::new(already));
    {
        let (journal, done) = (journal.clone(), done.clone());
        // A handler can be set once per process; a second study in one process keeps the first.
        let _ = ctrlc::set_handler(move || {
            let _held = journal.lock();
            eprintln!("interrupted: {} of {total} runs done; rerun the same command to resume", done.load(Ordering::SeqCst));
            std::process::exit(130);
        });
    }
    let tty = std::io::stderr().is_terminal();
    let bar = ProgressBar::with_draw_target(Some(total as u64), if tty { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() });
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} runs, {msg} · {elapsed_precise} elapsed, ETA {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar.set_position(already as u64);
    let failures = AtomicUsize::new(0);
    bar.set_message("0 failed");
    let write_error = Mutex::new(None::<String>);
    let stop = AtomicBool::new(false);
    let log = Mutex::new(std::fs::OpenOptions::new().create(true).append(true).open(dir.join("progress.log")).ok());
    let started = std::time::Instant::now();
    let line = || {
        let n = done.load(Ordering::SeqCst);
        let secs = started.elapsed().as_secs_f64();
        let rate = (n - already) as f64 / secs.max(1e-9) * 60.0;
        let eta = if n > already { format!("{:.0} s", (total - n) as f64 / ((n - already) as f64 / secs)) } else { "—".into() };
        format!("{label}: {n}/{total} runs, {rate:.1} runs/min, {} failed, {secs:.0} s elapsed, ETA {eta}", failures.load(Ordering::SeqCst))
    };
    let say = |s: &str, to_stderr: bool| {
        if to_stderr {
            eprintln!("{s}");
        }
        if let Ok(mut g) = log.lock() {
            if let Some(f) = g.as_mut() {
                let _ = writeln!(f, "{s}");
            }
        }
    };
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            let mut last = std::time::Instant::now();
            while !stop.load(Ordering::SeqCst) {
                std::thread::sleep(std::time::Duration::from_millis(200));
                if last.elapsed().as_secs() >= PROGRESS_EVERY_S {
                    say(&line(), !tty);
                    last = std::time::Instant::now();
                }
            }
        });
        let r = run_all(plan, todo, p, threads, &|rec: &RunRecord| {
            match journal.lock() {
                Ok(mut j) => {
                    if let Err(e) = j.append(rec) {
                        *write_error.lock().unwrap() = Some(e.to_string());
                    }
                }
                Err(_) => *write_error.lock().unwrap() = Some("the journal lock was poisoned".into()),
            }
            let finished = done.fetch_add(1, Ordering::SeqCst) + 1 - already;
            test_hook(finished);
            if rec.status.is_failure() {
                failures.fetch_add(1, Ordering::SeqCst);
            }
            bar.set_message(format!("{} failed", failures.load(Ordering::SeqCst)));
            bar.inc(1);
        });
        stop.store(true, Ordering::SeqCst);
        r
    });
    bar.finish_and_clear();
    say(&line(), false);
    let new = result.map_err(|e| Failure { code: 1, message: format!("thread pool: {e}") })?;
    if let Some(e) = write_error.into_inner().unwrap() {
        return Err(Failure { code: 1, message: e });
    }
    Ok(new)
}
