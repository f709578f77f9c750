//! The run journal: one JSON line per finished run, appended and flushed as each run ends, so a
//! study killed at any moment loses at most the runs in flight.

use crate::EnsembleError;
use brittle_core::{RunResult, Status};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// One finished run as recorded.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Study name.
    pub study: String,
    /// Fingerprint of the study settings.
    pub settings_hash: String,
    /// Run identity within the study.
    pub id: String,
    /// Lattice family.
    pub lattice: String,
    /// Nominal level r̃Δ/l0.
    pub level: f64,
    /// Realised mean |Δ|/l0.
    pub level_realised: f64,
    /// Rejected perturbation draws.
    pub rejected_draws: u32,
    /// Realisation index.
    pub realisation: u32,
    /// The realisation's stream seed.
    pub seed: u64,
    /// Crack length in spacings or cells.
    pub crack: f64,
    /// Sweep point (0 without a sweep).
    #[serde(default)]
    pub sweep_index: u32,
    /// The sweep point's value on each axis, as shown in tables (empty without a sweep).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sweep: Vec<String>,
    /// How the run ended.
    pub status: Status,
    /// Why a run failed before it ran.
    pub error: Option<String>,
    /// The run's result (absent for failed runs).
    pub result: Option<RunResult>,
    /// Code version.
    pub code_version: String,
}

/// A journal line: its study settings' fingerprint and its run's id (the strip's
/// [`RunRecord`], a specimen study's record).
pub trait Record {
    /// Fingerprint of the settings that made it.
    fn settings_hash(&self) -> &str;
    /// Run identity within the study.
    fn id(&self) -> &str;
}

impl Record for RunRecord {
    fn settings_hash(&self) -> &str {
        &self.settings_hash
    }
    fn id(&self) -> &str {
        &self.id
    }
}

/// Appends records to a journal file (`journal.jsonl`, or a shard's own).
pub struct Journal {
    path: PathBuf,
    file: std::fs::File,
}

/// The journal file of `dir`: `journal.jsonl`, or `journal-shard-K-of-N.jsonl` for shard K of N.
pub fn journal_path(dir: &Path, shard: Option<(usize, usize)>) -> PathBuf {
    match shard {
        None => dir.join("journal.jsonl"),
        Some((k, n)) => dir.join(format!("journal-shard-{k}-of-{n}.jsonl")),
    }
}

/// What reading a journal found besides its records.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    /// The last line was cut off (the process was stopped while writing it) and was dropped.
    pub truncated_tail: bool,
    /// Lines written by other settings or another code version, skipped.
    pub other_settings: usize,
}

impl Journal {
    /// Open (create) the journal at `path` for appending. A last line cut off mid-write is
    /// removed first, so the next record starts on a line of its own; the caller is told.
    pub fn open_at(path: &Path) -> Result<(Journal, bool), EnsembleError> {
        let p = path.display().to_string();
        let repaired = match std::fs::read(path) {
            Ok(bytes) if !bytes.is_empty() && *bytes.last().unwrap() != b'\n' => {
                let keep = bytes.iter().rposition(|&b| b == b'\n').map(|k| k + 1).unwrap_or(0);
                let f = std::fs::OpenOptions::new().write(true).open(path).map_err(|e| EnsembleError::io(&p, e))?;
                f.set_len(keep as u64).map_err(|e| EnsembleError::io(&p, e))?;
                true
            }
            _ => false,
        };
        let file = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|e| EnsembleError::io(&p, e))?;
        Ok((Journal { path: path.to_path_buf(), file }, repaired))
    }

    /// Open (create) `dir/journal.jsonl` for appending.
    pub fn open(dir: &Path) -> Result<Journal, EnsembleError> {
        Ok(Self::open_at(&journal_path(dir, None))?.0)
    }

    /// Append one record and flush it to the file: one `write` of the whole line.
    pub fn append<R: Serialize>(&mut self, r: &R) -> Result<(), EnsembleError> {
        let mut line = serde_json::to_string(r).map_err(|e| EnsembleError::io(&self.path.display().to_string(), e))?;
        line.push('\n');
        // On disk before the next run starts: a run once in the journal survives a crash or a
        // file system that turns read-only (one sync a run; a run is 0.1 s and more).
        self.file.write_all(line.as_bytes()).and_then(|_| self.file.flush()).and_then(|_| self.file.sync_data()).map_err(|e| EnsembleError::io(&self.path.display().to_string(), e))
    }

    /// Records in the journal at `path` with this settings hash, first of each id. A last line
    /// cut off mid-write is dropped and reported; any other line that is not a record is an
    /// error naming its line number.
    pub fn read_at(path: &Path, settings_hash: &str) -> Result<(Vec<RunRecord>, ReadReport), EnsembleError> {
        Self::read_records_at(path, settings_hash)
    }

    /// [`Journal::read_at`] for any kind of record.
    pub fn read_records_at<R: serde::de::DeserializeOwned + Record>(path: &Path, settings_hash: &str) -> Result<(Vec<R>, ReadReport), EnsembleError> {
        let Ok(text) = std::fs::read_to_string(path) else {
            return Ok((Vec::new(), ReadReport::default()));
        };
        let p = path.display().to_string();
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::new();
        let mut report = ReadReport::default();
        let complete = text.ends_with('\n');
        let lines: Vec<&str> = text.lines().collect();
        for (k, l) in lines.iter().enumerate() {
            if l.trim().is_empty() {
                continue;
            }
            match serde_json::from_str::<R>(l) {
                Ok(r) if r.settings_hash() != settings_hash => report.other_settings += 1,
                Ok(r) => {
                    if seen.insert(r.id().to_string()) {
                        out.push(r);
                    }
                }
                Err(_) if k + 1 == lines.len() && !complete => report.truncated_tail = true,
                Err(e) => return Err(EnsembleError::bad(&p, &format!("line {}", k + 1), format!("not a run record ({e}); move the file aside to start over"))),
            }
        }
        Ok((out, report))
    }

    /// Records already in the journal of `dir` with this settings hash (a cut-off last line and
    /// unreadable lines are skipped: for tools that only look).
    pub fn read(dir: &Path, settings_hash: &str) -> Vec<RunRecord> {
        Self::read_at(&journal_path(dir, None), settings_hash).map(|r| r.0).unwrap_or_default()
    }
}
