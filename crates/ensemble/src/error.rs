//! Errors of file handling and planning; every one names the file, the key and the reason.

/// What can go wrong reading, planning or running a study.
#[derive(Debug, thiserror::Error)]
pub enum EnsembleError {
    /// A file could not be read or written.
    #[error("{path}: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
    /// A file's content is malformed or out of range.
    #[error("{path}: {key}: {reason}")]
    Bad {
        /// The file.
        path: String,
        /// The key at fault.
        key: String,
        /// Why.
        reason: String,
    },
}

impl EnsembleError {
    /// A bad value.
    pub fn bad(path: &str, key: &str, reason: impl Into<String>) -> Self {
        EnsembleError::Bad { path: path.to_string(), key: key.to_string(), reason: reason.into() }
    }

    /// An I/O failure.
    pub fn io(path: &str, e: impl std::fmt::Display) -> Self {
        EnsembleError::Io { path: path.to_string(), reason: e.to_string() }
    }
}
