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

/// Appends records to `journal.jsonl`.
pub struct Journal {
    path: PathBuf,
    file: std::fs::File,
}

impl Journal {
    /// Open (create) the journal in `dir` for appending.
    pub fn open(dir: &Path) -> Result<Journal, EnsembleError> {
        let path = dir.join("journal.jsonl");
        let file = std::fs::OpenOptions::new().create(true).append(true).open(&path).map_err(|e| EnsembleError::io(&path.display().to_string(), e))?;
        Ok(Journal { path, file })
    }

    /// Append one record and flush it to the file.
    pub fn append(&mut self, r: &RunRecord) -> Result<(), EnsembleError> {
        let mut line = serde_json::to_string(r).map_err(|e| EnsembleError::io(&self.path.display().to_string(), e))?;
        line.push('\n');
        self.file.write_all(line.as_bytes()).and_then(|_| self.file.flush()).map_err(|e| EnsembleError::io(&self.path.display().to_string(), e))
    }

    /// Records already in the journal of `dir` with this settings hash. A torn last line (the
    /// process was killed while writing it) is ignored.
    pub fn read(dir: &Path, settings_hash: &str) -> Vec<RunRecord> {
        let Ok(text) = std::fs::read_to_string(dir.join("journal.jsonl")) else {
            return Vec::new();
        };
        let mut seen = std::collections::HashSet::new();
        text.lines()
            .filter_map(|l| serde_json::from_str::<RunRecord>(l).ok())
            .filter(|r| r.settings_hash == settings_hash && seen.insert(r.id.clone()))
            .collect()
    }
}
