//! The service's SQLite database: the queue (jobs) and an index of the study folders and their
//! runs. The journals stay the source of truth: the index is rebuilt from them on every start
//! and followed as they grow (each journal is read from where the last read stopped), so the
//! database can be deleted at any time and loses only the queue's history.
//!
//! WAL mode with a busy timeout and short write transactions: the pages read while the
//! executor writes, and neither waits on the other for long. Every call opens its own
//! connection (SQLite opens in microseconds), so no lock is held across threads.

use rusqlite::{params, Connection, OptionalExtension};
use std::path::{Path, PathBuf};

/// How long a connection waits for another's write before it gives up.
const BUSY_TIMEOUT_MS: u64 = 5_000;

/// Where a job stands.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JobState {
    /// Waiting for the executor.
    Queued,
    /// Its study is running.
    Running,
    /// Every run finished and the tables are written.
    Done,
    /// Finished, with failed or unstable runs (the CLI's exit status 1).
    Failures,
    /// Refused or ended by an error (bad input, a crash, Slurm jobs that left no tables).
    Error,
    /// Cancelled before or while it ran (its journal keeps what finished).
    Cancelled,
}

impl JobState {
    pub fn as_str(self) -> &'static str {
        match self {
            JobState::Queued => "queued",
            JobState::Running => "running",
            JobState::Done => "done",
            JobState::Failures => "done-with-failures",
            JobState::Error => "error",
            JobState::Cancelled => "cancelled",
        }
    }

    fn parse(s: &str) -> JobState {
        match s {
            "queued" => JobState::Queued,
            "running" => JobState::Running,
            "done" => JobState::Done,
            "done-with-failures" => JobState::Failures,
            "cancelled" => JobState::Cancelled,
            _ => JobState::Error,
        }
    }

    /// Still to run or running.
    pub fn live(self) -> bool {
        matches!(self, JobState::Queued | JobState::Running)
    }
}

/// What the executor runs a job on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ExecutorKind {
    /// `brittle study` as a child of the server, one at a time.
    Local,
    /// `brittle slurm --submit`, then the shard journals followed.
    Slurm,
}

impl ExecutorKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ExecutorKind::Local => "local",
            ExecutorKind::Slurm => "slurm",
        }
    }
}

/// One queued study.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Job {
    pub id: i64,
    /// The study file as the CLI takes it (relative to the root).
    pub source: String,
    /// The output folder's name under `results/`.
    pub out: String,
    pub quick: bool,
    pub threads: Option<i64>,
    pub tasks: Option<i64>,
    pub executor: String,
    /// SHA-256 of the study file when it was queued.
    pub text_hash: String,
    #[serde(serialize_with = "state_name")]
    pub state: JobState,
    pub message: String,
    /// Planned runs (none when the plan is decided as it runs).
    pub total: Option<i64>,
    /// Runs in the folder's journals when it started (a resume starts part way).
    pub done_at_start: i64,
    pub cancel: bool,
    pub created: f64,
    pub started: Option<f64>,
    pub finished: Option<f64>,
    pub exit_code: Option<i64>,
    /// The Slurm jobs' names (`--name` of `squeue`), once submitted: a restarted server
    /// follows them again instead of submitting anew.
    pub slurm_names: Option<String>,
}

fn state_name<S: serde::Serializer>(s: &JobState, ser: S) -> Result<S::Ok, S::Error> {
    ser.serialize_str(s.as_str())
}

/// A new job's settings.
pub struct NewJob<'a> {
    pub source: &'a str,
    pub out: &'a str,
    pub quick: bool,
    pub threads: Option<i64>,
    pub tasks: Option<i64>,
    pub executor: ExecutorKind,
    pub text_hash: &'a str,
    pub total: Option<i64>,
}

/// A study folder as indexed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyRow {
    pub out: String,
    /// It holds a manifest: its tables are written.
    pub finished: bool,
    pub runs: i64,
    pub failed: i64,
}

/// One run as indexed.
#[derive(Debug, Clone, serde::Serialize)]
pub struct RunRow {
    pub id: String,
    pub status: String,
    pub level: Option<f64>,
    pub crack: Option<f64>,
    pub v_over_c2: Option<f64>,
    pub error: Option<String>,
    /// The settings fingerprint it was made with (a journal keeps the runs of earlier code
    /// versions too; only the newest settings' count).
    #[serde(skip)]
    pub hash: String,
}

/// The database file.
#[derive(Clone)]
pub struct Store {
    path: PathBuf,
}

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS jobs(
    id INTEGER PRIMARY KEY, source TEXT NOT NULL, out TEXT NOT NULL, quick INTEGER NOT NULL,
    threads INTEGER, tasks INTEGER, executor TEXT NOT NULL, text_hash TEXT NOT NULL,
    state TEXT NOT NULL, message TEXT NOT NULL DEFAULT '', total INTEGER,
    done_at_start INTEGER NOT NULL DEFAULT 0, cancel INTEGER NOT NULL DEFAULT 0,
    created REAL NOT NULL, started REAL, finished REAL, exit_code INTEGER, slurm_names TEXT);
CREATE TABLE IF NOT EXISTS studies(out TEXT PRIMARY KEY, finished INTEGER NOT NULL, runs INTEGER NOT NULL, failed INTEGER NOT NULL, hash TEXT NOT NULL DEFAULT '');
CREATE TABLE IF NOT EXISTS runs(out TEXT NOT NULL, id TEXT NOT NULL, status TEXT NOT NULL, level REAL, crack REAL, v REAL, error TEXT, hash TEXT NOT NULL DEFAULT '', PRIMARY KEY(out, id));
CREATE INDEX IF NOT EXISTS runs_hash_id ON runs(out, hash, id);
CREATE INDEX IF NOT EXISTS runs_hash_status ON runs(out, hash, status, id);
CREATE TABLE IF NOT EXISTS ingested(path TEXT PRIMARY KEY, offset INTEGER NOT NULL, stamp TEXT NOT NULL);
";

/// Statuses that count as failures (the CLI's exit status 1).
pub const FAILED_STATUSES: [&str; 2] = ["failed", "unstable"];

fn job_of(r: &rusqlite::Row) -> rusqlite::Result<Job> {
    Ok(Job {
        id: r.get(0)?,
        source: r.get(1)?,
        out: r.get(2)?,
        quick: r.get::<_, i64>(3)? != 0,
        threads: r.get(4)?,
        tasks: r.get(5)?,
        executor: r.get(6)?,
        text_hash: r.get(7)?,
        state: JobState::parse(&r.get::<_, String>(8)?),
        message: r.get(9)?,
        total: r.get(10)?,
        done_at_start: r.get(11)?,
        cancel: r.get::<_, i64>(12)? != 0,
        created: r.get(13)?,
        started: r.get(14)?,
        finished: r.get(15)?,
        exit_code: r.get(16)?,
        slurm_names: r.get(17)?,
    })
}

fn study_of(r: &rusqlite::Row) -> rusqlite::Result<StudyRow> {
    Ok(StudyRow { out: r.get(0)?, finished: r.get::<_, i64>(1)? != 0, runs: r.get(2)?, failed: r.get(3)? })
}

/// A run from `SELECT id, status, level, crack, v, error`.
fn run_of(r: &rusqlite::Row) -> rusqlite::Result<RunRow> {
    Ok(RunRow { id: r.get(0)?, status: r.get(1)?, level: r.get(2)?, crack: r.get(3)?, v_over_c2: r.get(4)?, error: r.get(5)?, hash: String::new() })
}

const JOB_COLUMNS: &str = "id, source, out, quick, threads, tasks, executor, text_hash, state, message, total, done_at_start, cancel, created, started, finished, exit_code, slurm_names";

pub fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

impl Store {
    /// Open (creating) the database at `path`.
    pub fn open(path: &Path) -> rusqlite::Result<Store> {
        let s = Store { path: path.to_path_buf() };
        let c = s.conn()?;
        c.pragma_update(None, "journal_mode", "WAL")?;
        c.execute_batch(SCHEMA)?;
        // A database written before jobs kept their Slurm names gains the column (NULL: no
        // Slurm jobs to follow).
        let has_names: i64 = c.query_row("SELECT COUNT(*) FROM pragma_table_info('jobs') WHERE name = 'slurm_names'", [], |r| r.get(0))?;
        if has_names == 0 {
            c.execute_batch("ALTER TABLE jobs ADD COLUMN slurm_names TEXT")?;
        }
        Ok(s)
    }

    pub fn conn(&self) -> rusqlite::Result<Connection> {
        let c = Connection::open(&self.path)?;
        c.busy_timeout(std::time::Duration::from_millis(BUSY_TIMEOUT_MS))?;
        c.pragma_update(None, "synchronous", "NORMAL")?;
        Ok(c)
    }

    pub fn insert_job(&self, j: &NewJob) -> rusqlite::Result<i64> {
        let c = self.conn()?;
        c.execute(
            "INSERT INTO jobs(source, out, quick, threads, tasks, executor, text_hash, state, total, created) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, 'queued', ?8, ?9)",
            params![j.source, j.out, j.quick as i64, j.threads, j.tasks, j.executor.as_str(), j.text_hash, j.total, now()],
        )?;
        Ok(c.last_insert_rowid())
    }

    pub fn job(&self, id: i64) -> rusqlite::Result<Option<Job>> {
        self.conn()?.query_row(&format!("SELECT {JOB_COLUMNS} FROM jobs WHERE id = ?1"), [id], job_of).optional()
    }

    /// The newest `limit` jobs, newest first.
    pub fn jobs(&self, limit: i64) -> rusqlite::Result<Vec<Job>> {
        let c = self.conn()?;
        let mut st = c.prepare(&format!("SELECT {JOB_COLUMNS} FROM jobs ORDER BY id DESC LIMIT ?1"))?;
        let rows = st.query_map([limit], job_of)?.collect();
        rows
    }

    /// The oldest queued job.
    pub fn next_queued(&self) -> rusqlite::Result<Option<Job>> {
        self.conn()?.query_row(&format!("SELECT {JOB_COLUMNS} FROM jobs WHERE state = 'queued' ORDER BY id LIMIT 1"), [], job_of).optional()
    }

    /// A job whose folder another live job writes (one study per folder at a time).
    pub fn live_job_on(&self, out: &str) -> rusqlite::Result<Option<i64>> {
        self.conn()?.query_row("SELECT id FROM jobs WHERE out = ?1 AND state IN ('queued', 'running') LIMIT 1", [out], |r| r.get(0)).optional()
    }

    /// Record the names a job's Slurm jobs go by.
    pub fn set_slurm_names(&self, id: i64, names: &str) -> rusqlite::Result<()> {
        self.conn()?.execute("UPDATE jobs SET slurm_names = ?2 WHERE id = ?1", params![id, names])?;
        Ok(())
    }

    /// The newest job into folder `out`.
    pub fn latest_job_on(&self, out: &str) -> rusqlite::Result<Option<Job>> {
        self.conn()?.query_row(&format!("SELECT {JOB_COLUMNS} FROM jobs WHERE out = ?1 ORDER BY id DESC LIMIT 1"), [out], job_of).optional()
    }

    pub fn start(&self, id: i64, done_at_start: i64) -> rusqlite::Result<()> {
        self.conn()?.execute("UPDATE jobs SET state = 'running', started = ?2, done_at_start = ?3, message = '' WHERE id = ?1", params![id, now(), done_at_start])?;
        Ok(())
    }

    /// End a job (or put it back in the queue) with a message and the study's exit status.
    pub fn finish(&self, id: i64, state: JobState, message: &str, exit_code: Option<i64>) -> rusqlite::Result<()> {
        let finished = (!state.live()).then(now);
        self.conn()?.execute("UPDATE jobs SET state = ?2, message = ?3, exit_code = ?4, finished = ?5 WHERE id = ?1", params![id, state.as_str(), message, exit_code, finished])?;
        Ok(())
    }

    /// Ask for a job's cancellation: a queued one ends at once; a running one is flagged for
    /// the executor, which stops its study (the runs in flight finish).
    pub fn cancel(&self, id: i64) -> rusqlite::Result<Option<JobState>> {
        let c = self.conn()?;
        let tx = c.unchecked_transaction()?;
        let state: Option<String> = tx.query_row("SELECT state FROM jobs WHERE id = ?1", [id], |r| r.get(0)).optional()?;
        let Some(state) = state.map(|s| JobState::parse(&s)) else { return Ok(None) };
        match state {
            JobState::Queued => {
                tx.execute("UPDATE jobs SET state = 'cancelled', message = 'cancelled before it started', finished = ?2 WHERE id = ?1", params![id, now()])?;
            }
            JobState::Running => {
                tx.execute("UPDATE jobs SET cancel = 1 WHERE id = ?1", [id])?;
            }
            _ => {}
        }
        tx.commit()?;
        Ok(Some(state))
    }

    /// On start: a job left running by a server that stopped goes back to the queue (its study
    /// resumes from its journal), so nothing is shown running that is not.
    pub fn requeue_running(&self) -> rusqlite::Result<usize> {
        self.conn()?.execute("UPDATE jobs SET state = 'queued', cancel = 0, message = 'resumed: the server stopped while it ran' WHERE state = 'running'", [])
    }

    /// Forget the index (before it is rebuilt from the folders).
    pub fn clear_index(&self) -> rusqlite::Result<()> {
        self.conn()?.execute_batch("DELETE FROM runs; DELETE FROM studies; DELETE FROM ingested;")
    }

    pub fn studies(&self) -> rusqlite::Result<Vec<StudyRow>> {
        let c = self.conn()?;
        let mut st = c.prepare("SELECT out, finished, runs, failed FROM studies ORDER BY out")?;
        let rows = st.query_map([], study_of)?.collect();
        rows
    }

    pub fn study(&self, out: &str) -> rusqlite::Result<Option<StudyRow>> {
        self.conn()?.query_row("SELECT out, finished, runs, failed FROM studies WHERE out = ?1", [out], study_of).optional()
    }

    /// One page of a study's runs (`status` exact, `id_like` a substring of the id), and how
    /// many match. The filter names only the terms given, so SQLite walks the index that
    /// answers them (out, settings, status, id) in id order and never reads a row it does not
    /// show: a page of 10⁵ runs costs a few milliseconds.
    pub fn runs(&self, out: &str, status: Option<&str>, id_like: Option<&str>, page: i64, per_page: i64) -> rusqlite::Result<(i64, Vec<RunRow>)> {
        let c = self.conn()?;
        let hash: String = c.query_row("SELECT hash FROM studies WHERE out = ?1", [out], |r| r.get(0)).optional()?.unwrap_or_default();
        let like = id_like.map(|s| format!("%{}%", s.replace('\\', "\\\\").replace('%', "\\%").replace('_', "\\_")));
        let mut filter = String::from("out = ?1 AND hash = ?2");
        let mut args: Vec<&dyn rusqlite::ToSql> = vec![&out, &hash];
        if let Some(st) = &status {
            filter.push_str(&format!(" AND status = ?{}", args.len() + 1));
            args.push(st);
        }
        if let Some(l) = &like {
            filter.push_str(&format!(" AND id LIKE ?{} ESCAPE '\\'", args.len() + 1));
            args.push(l);
        }
        // Unfiltered, the count is the folder's own (kept with its index).
        let total: i64 = if status.is_none() && like.is_none() {
            c.query_row("SELECT runs FROM studies WHERE out = ?1", [out], |r| r.get(0)).optional()?.unwrap_or(0)
        } else {
            c.query_row(&format!("SELECT COUNT(*) FROM runs WHERE {filter}"), args.as_slice(), |r| r.get(0))?
        };
        let (limit, offset) = (per_page, page.max(0) * per_page);
        let n = args.len();
        args.push(&limit);
        args.push(&offset);
        let mut st = c.prepare(&format!("SELECT id, status, level, crack, v, error FROM runs WHERE {filter} ORDER BY id LIMIT ?{} OFFSET ?{}", n + 1, n + 2))?;
        let rows = st
            .query_map(args.as_slice(), run_of)?
            .collect::<rusqlite::Result<Vec<_>>>()?;
        Ok((total, rows))
    }

    pub fn run(&self, out: &str, id: &str) -> rusqlite::Result<Option<RunRow>> {
        self.conn()?.query_row("SELECT id, status, level, crack, v, error FROM runs WHERE out = ?1 AND id = ?2", params![out, id], run_of).optional()
    }

    /// Where the last read of `path` stopped, and the stamp (size and time of change of the
    /// file then) that says whether it was rewritten since.
    pub fn ingested(&self, path: &str) -> rusqlite::Result<Option<(i64, String)>> {
        self.conn()?.query_row("SELECT offset, stamp FROM ingested WHERE path = ?1", [path], |r| Ok((r.get(0)?, r.get(1)?))).optional()
    }

    /// Add runs read from `path` up to `offset` and refresh the folder's counts, in one
    /// transaction.
    pub fn ingest(&self, out: &str, path: &str, offset: i64, stamp: &str, rows: &[RunRow], finished: bool) -> rusqlite::Result<()> {
        let mut c = self.conn()?;
        let tx = c.transaction()?;
        {
            let mut ins = tx.prepare_cached("INSERT OR REPLACE INTO runs(out, id, status, level, crack, v, error, hash) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)")?;
            for r in rows {
                ins.execute(params![out, r.id, r.status, r.level, r.crack, r.v_over_c2, r.error, r.hash])?;
            }
        }
        tx.execute("INSERT OR REPLACE INTO ingested(path, offset, stamp) VALUES (?1, ?2, ?3)", params![path, offset, stamp])?;
        // The newest line's settings are the study's now (a rerun after a code change appends
        // under a new fingerprint).
        let hash = match rows.last() {
            Some(r) => r.hash.clone(),
            None => tx.query_row("SELECT hash FROM studies WHERE out = ?1", [out], |r| r.get(0)).optional()?.unwrap_or_default(),
        };
        refresh_counts(&tx, out, finished, &hash)?;
        tx.commit()
    }

    /// Drop a folder's runs read from `path` (it was rewritten: read again from its start).
    pub fn forget(&self, out: &str) -> rusqlite::Result<()> {
        let c = self.conn()?;
        c.execute("DELETE FROM runs WHERE out = ?1", [out])?;
        c.execute("DELETE FROM ingested WHERE path LIKE ?1", [format!("results/{out}/%")])?;
        Ok(())
    }

    /// Mark a folder as finished or not (its manifest appeared or went).
    pub fn set_finished(&self, out: &str, finished: bool) -> rusqlite::Result<()> {
        let c = self.conn()?;
        let hash: String = c.query_row("SELECT hash FROM studies WHERE out = ?1", [out], |r| r.get(0)).optional()?.unwrap_or_default();
        refresh_counts(&c, out, finished, &hash)
    }
}

fn refresh_counts(c: &Connection, out: &str, finished: bool, hash: &str) -> rusqlite::Result<()> {
    let (runs, failed): (i64, i64) = c.query_row(
        "SELECT COUNT(*), COALESCE(SUM(status IN ('failed', 'unstable')), 0) FROM runs WHERE out = ?1 AND hash = ?2",
        params![out, hash],
        |r| Ok((r.get(0)?, r.get(1)?)),
    )?;
    c.execute("INSERT OR REPLACE INTO studies(out, finished, runs, failed, hash) VALUES (?1, ?2, ?3, ?4, ?5)", params![out, finished as i64, runs, failed, hash])?;
    Ok(())
}
