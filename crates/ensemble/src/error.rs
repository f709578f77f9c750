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

/// `text` with its control characters (a newline inside a quoted value a parser echoes back)
/// written as escapes, so an error stays one line.
pub fn one_line(text: &str) -> String {
    if !text.chars().any(char::is_control) {
        return text.to_string();
    }
    text.chars().map(|c| if c.is_control() { c.escape_default().to_string() } else { c.to_string() }).collect()
}

impl EnsembleError {
    /// A bad value.
    pub fn bad(path: &str, key: &str, reason: impl Into<String>) -> Self {
        EnsembleError::Bad { path: one_line(path), key: one_line(key), reason: one_line(&reason.into()) }
    }

    /// A core refusal in file `path`: its own key when it names one (so the key is not said
    /// twice, "lattice: lattice: …"), else `fallback`.
    pub fn of_core(path: &str, fallback: &str, e: brittle_core::CoreError) -> Self {
        match e {
            brittle_core::CoreError::Bad { key, reason } => EnsembleError::bad(path, &key, reason),
            other => EnsembleError::bad(path, fallback, other.to_string()),
        }
    }

    /// An I/O failure.
    pub fn io(path: &str, e: impl std::fmt::Display) -> Self {
        EnsembleError::Io { path: one_line(path), reason: one_line(&e.to_string()) }
    }
}
