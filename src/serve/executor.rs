//! The executor: one thread that takes the oldest queued job and runs its study with the CLI's
//! own machinery — `brittle study` as a child process (local), or `brittle slurm --submit`
//! and then the shard journals followed (Slurm) — one study at a time.
//!
//! A child, not a call: the study keeps its own process (its signal handling, its folder lock,
//! its exit status), a study that fails cannot take the server with it, and the pages read
//! the journals while the study writes them without sharing a lock. The child dies with the
//! server (`PR_SET_PDEATHSIG`, set from this long-lived thread), so a `kill -9` of the server
//! leaves no study running on its own; on the next start the job is queued again and its
//! study resumes from its journal. On SIGTERM the server asks the child to let its runs in
//! flight finish (see `guard::FINISH_IN_FLIGHT_ENV`) and puts the job back in the queue.

use super::index;
use super::store::{ExecutorKind, Job, JobState, Store};
use std::os::unix::process::CommandExt;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How often the executor looks at the queue, its child and the cancel flag.
const POLL: Duration = Duration::from_millis(200);
/// How often a running study's journals are read into the index (its live progress).
const INDEX_EVERY: Duration = Duration::from_secs(1);
/// How often Slurm is asked whether a study's jobs are still queued or running.
const SQUEUE_EVERY: Duration = Duration::from_secs(2);

pub struct Executor {
    pub store: Store,
    pub kind: ExecutorKind,
    pub shutdown: Arc<AtomicBool>,
    /// Where each job's output goes (`job-ID.log`).
    pub logs: PathBuf,
    pub exe: PathBuf,
}

/// Why a study was asked to stop.
#[derive(Clone, Copy, PartialEq)]
enum Stop {
    Cancel,
    Shutdown,
}

/// SHA-256 of a study file's text, hex.
pub fn text_hash(text: &str) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

impl Executor {
    /// Run jobs until shutdown.
    pub fn run(self) {
        while !self.shutdown.load(Ordering::SeqCst) {
            match self.store.next_queued() {
                Ok(Some(job)) => self.one(job),
                Ok(None) => std::thread::sleep(POLL),
                Err(e) => {
                    eprintln!("brittle serve: the queue cannot be read: {e}");
                    std::thread::sleep(Duration::from_secs(1));
                }
            }
        }
    }

    fn end(&self, job: &Job, state: JobState, message: &str, code: Option<i64>) {
        if let Err(e) = self.store.finish(job.id, state, message, code) {
            eprintln!("brittle serve: job {}: cannot record its end ({e})", job.id);
        }
    }

    fn one(&self, job: Job) {
        // The file as queued, or the reason it is not run.
        match std::fs::read_to_string(&job.source) {
            Ok(text) if text_hash(&text) == job.text_hash => {}
            Ok(text) => {
                let msg = format!(
                    "refused: {} changed since it was queued (sha256 {} then, {} now); resubmit it to run the file as it is",
                    job.source,
                    &job.text_hash[..12],
                    &text_hash(&text)[..12]
                );
                return self.end(&job, JobState::Error, &msg, None);
            }
            Err(e) => return self.end(&job, JobState::Error, &format!("refused: {}: cannot read it now ({e})", job.source), None),
        }
        let _ = index::refresh(&self.store, &job.out);
        let before = self.store.study(&job.out).ok().flatten().map(|s| s.runs).unwrap_or(0);
        if let Err(e) = self.store.start(job.id, before) {
            return eprintln!("brittle serve: job {}: cannot start it ({e})", job.id);
        }
        match self.kind {
            ExecutorKind::Local => self.local(&job),
            ExecutorKind::Slurm => self.slurm(&job),
        }
        let _ = index::refresh(&self.store, &job.out);
    }

    fn log_file(&self, job: &Job) -> Result<std::fs::File, String> {
        let p = self.logs.join(format!("job-{}.log", job.id));
        std::fs::OpenOptions::new().create(true).append(true).open(&p).map_err(|e| format!("{}: {e}", p.display()))
    }

    /// `brittle ARGS` with the job's output going to its log, dying with the server.
    fn command(&self, job: &Job, args: &[String]) -> Result<Command, String> {
        let log = self.log_file(job)?;
        let mut cmd = Command::new(&self.exe);
        cmd.args(args).env(crate::guard::FINISH_IN_FLIGHT_ENV, "1").stdin(Stdio::null()).stdout(log.try_clone().map_err(|e| e.to_string())?).stderr(log);
        // SAFETY: prctl only sets this process's parent-death signal; nothing is allocated
        // between fork and exec.
        unsafe {
            cmd.pre_exec(|| {
                libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
                Ok(())
            });
        }
        Ok(cmd)
    }

    fn study_args(job: &Job, verb: &str) -> Vec<String> {
        let mut a = vec![verb.to_string(), job.source.clone(), "--out".into(), format!("results/{}", job.out)];
        if job.quick {
            a.push("--quick".into());
        }
        a
    }

    /// A stop asked for: the job's cancel flag, or the server's shutdown.
    fn stop_asked(&self, job: &Job) -> Option<Stop> {
        if self.shutdown.load(Ordering::SeqCst) {
            return Some(Stop::Shutdown);
        }
        self.store.job(job.id).ok().flatten().filter(|j| j.cancel).map(|_| Stop::Cancel)
    }

    fn local(&self, job: &Job) {
        let mut args = Self::study_args(job, "study");
        if let Some(t) = job.threads {
            args.extend(["--threads".into(), t.to_string()]);
        }
        let mut child = match self.command(job, &args).and_then(|mut c| c.spawn().map_err(|e| e.to_string())) {
            Ok(c) => c,
            Err(e) => return self.end(job, JobState::Error, &format!("cannot start the study: {e}"), None),
        };
        let (mut asked, mut indexed) = (None, Instant::now());
        let status = loop {
            match child.try_wait() {
                Ok(Some(s)) => break Some(s),
                Ok(None) => {}
                Err(_) => break None,
            }
            if asked.is_none() {
                if let Some(why) = self.stop_asked(job) {
                    // SAFETY: a signal to our own child, which is still ours (not yet reaped).
                    unsafe {
                        libc::kill(child.id() as i32, libc::SIGTERM);
                    }
                    asked = Some(why);
                }
            }
            if indexed.elapsed() >= INDEX_EVERY {
                let _ = index::refresh(&self.store, &job.out);
                indexed = Instant::now();
            }
            std::thread::sleep(POLL);
        };
        let _ = index::refresh(&self.store, &job.out);
        let code = status.and_then(|s| s.code());
        let last = self.last_lines(job);
        let (state, message) = match (code, asked) {
            (Some(0), _) => (JobState::Done, last.summary),
            (Some(1), _) => (JobState::Failures, last.error.unwrap_or(last.summary)),
            (Some(130), Some(Stop::Shutdown)) => (JobState::Queued, "stopped with the server (its runs in flight finished); it resumes from its journal when the server starts again".to_string()),
            (Some(130), Some(Stop::Cancel)) => (JobState::Cancelled, "cancelled: the runs in flight finished and are in the journal; resubmit to go on".to_string()),
            (Some(c), _) => (JobState::Error, last.error.unwrap_or_else(|| format!("the study ended with exit status {c}"))),
            (None, _) => (JobState::Error, last.error.unwrap_or_else(|| "the study ended by a signal".to_string())),
        };
        self.end(job, state, &message, code.map(i64::from));
    }

    /// The log's last `error:` line and its last line.
    fn last_lines(&self, job: &Job) -> LastLines {
        let text = std::fs::read_to_string(self.logs.join(format!("job-{}.log", job.id))).unwrap_or_default();
        let error = text.lines().rev().find(|l| l.starts_with("error: ")).map(|l| l.trim_start_matches("error: ").to_string());
        let summary = text.lines().rev().find(|l| !l.trim().is_empty()).unwrap_or("").to_string();
        LastLines { error, summary }
    }

    /// Whether Slurm still has jobs of these names queued or running.
    fn in_slurm(names: &str) -> Result<bool, String> {
        let o = Command::new("squeue").args(["-h", "-o", "%i", &format!("--name={names}")]).output().map_err(|e| format!("squeue: cannot run it ({e})"))?;
        Ok(o.status.success() && !String::from_utf8_lossy(&o.stdout).trim().is_empty())
    }

    /// Submit the study's array and merge jobs (the CLI's `brittle slurm --submit`); the names
    /// they go by.
    fn submit_to_slurm(&self, job: &Job) -> Result<String, (String, Option<i64>)> {
        let mut args = Self::study_args(job, "slurm");
        args.extend(["--tasks".into(), job.tasks.unwrap_or(1).to_string(), "--submit".into()]);
        let out = self.command(job, &args).and_then(|mut c| c.stdout(Stdio::piped()).output().map_err(|e| e.to_string())).map_err(|e| (format!("cannot run brittle slurm: {e}"), None))?;
        let said = String::from_utf8_lossy(&out.stdout).to_string();
        if !out.status.success() {
            return Err((self.last_lines(job).error.unwrap_or(said), out.status.code().map(i64::from)));
        }
        // "NAME: array job A (N tasks), merge job M after it → OUT"
        let name = said.split(": array job").next().unwrap_or_default().trim().to_string();
        let names = format!("brittle-{name},brittle-{name}-merge");
        let _ = self.store.set_slurm_names(job.id, &names);
        let _ = self.store.finish(job.id, JobState::Running, said.trim(), None);
        Ok(names)
    }

    /// A job on Slurm: its jobs submitted — or, after a restart of the server, the ones it
    /// submitted before, when Slurm still has them — and followed until none is left.
    fn slurm(&self, job: &Job) {
        let following = match &job.slurm_names {
            Some(n) => match Self::in_slurm(n) {
                Ok(live) => live.then(|| n.clone()),
                Err(e) => return self.end(job, JobState::Error, &e, None),
            },
            None => None,
        };
        let followed_again = following.is_some();
        let names = match following {
            Some(n) => {
                let _ = self.store.finish(job.id, JobState::Running, "following its Slurm jobs again (submitted before the server restarted)", None);
                n
            }
            None => match self.submit_to_slurm(job) {
                Ok(n) => n,
                Err((msg, code)) => return self.end(job, JobState::Error, &msg, code),
            },
        };
        let (mut asked, mut polled) = (None, Instant::now() - SQUEUE_EVERY);
        loop {
            match self.stop_asked(job) {
                // The server stops: its Slurm jobs go on, and the next start follows them.
                Some(Stop::Shutdown) => {
                    return self.end(job, JobState::Queued, "the server stopped; its Slurm jobs go on and are followed again when it starts", None);
                }
                Some(Stop::Cancel) if asked.is_none() => {
                    let _ = Command::new("scancel").arg(format!("--name={names}")).status();
                    asked = Some(Stop::Cancel);
                }
                _ => {}
            }
            if polled.elapsed() >= SQUEUE_EVERY {
                polled = Instant::now();
                let _ = index::refresh(&self.store, &job.out);
                match Self::in_slurm(&names) {
                    Ok(false) => break,
                    Ok(true) => {}
                    Err(e) => return self.end(job, JobState::Error, &e, None),
                }
            }
            std::thread::sleep(POLL);
        }
        let started = self.store.job(job.id).ok().flatten().and_then(|j| j.started).unwrap_or(0.0);
        let manifest = std::path::Path::new("results").join(&job.out).join("manifest.json");
        let fresh = std::fs::metadata(&manifest).and_then(|m| m.modified()).ok().and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok()).is_some_and(|t| t.as_secs_f64() + 1.0 >= started);
        let row = self.store.study(&job.out).ok().flatten();
        let (runs, failed) = row.map(|s| (s.runs, s.failed)).unwrap_or((0, 0));
        match asked {
            Some(_) => self.end(job, JobState::Cancelled, "cancelled: its Slurm jobs were cancelled; the shard journals keep what finished", None),
            None if fresh && failed == 0 => {
                let again = if followed_again { " (its jobs followed again after a server restart)" } else { "" };
                self.end(job, JobState::Done, &format!("{runs} runs on Slurm, merged into results/{}{again}", job.out), Some(0))
            }
            None if fresh => self.end(job, JobState::Failures, &format!("merged, with {failed} failed or unstable runs"), Some(1)),
            None => self.end(job, JobState::Error, &format!("the Slurm jobs ended without the merged tables (see results/{}/slurm/*.out)", job.out), None),
        }
    }
}

struct LastLines {
    error: Option<String>,
    summary: String,
}
