//! `brittle-report`: what a study leaves on disk — Parquet and CSV tables (polars lives only
//! here), the velocity-versus-energy plot, a picture of a crack and the manifest. Every file is
//! written to a temporary name and renamed, so a reader never sees half a file.

pub mod accuracy;
pub mod atomic;
pub mod breaks;
pub mod crack_svg;
pub mod hammer;
pub mod html;
pub mod kalthoff;
pub mod plot;
pub mod release;
pub mod run_plots;
pub mod toughness;
pub mod specimen;
pub mod speed_curves;
pub mod tables;
pub mod vtk;

pub use atomic::write_atomic;

/// Errors writing outputs.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be written.
    #[error("{path}: {reason}")]
    Write {
        /// The file.
        path: String,
        /// Why.
        reason: String,
    },
}

impl ReportError {
    pub(crate) fn write(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        ReportError::Write { path: path.display().to_string(), reason: e.to_string() }
    }
}
