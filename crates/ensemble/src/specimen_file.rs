//! Specimen files (`scene = "specimen"`): the TOML is read straight into
//! [`brittle_core::specimen::SpecimenDef`] (every table refuses unknown keys) and built by the
//! core, whose errors already name the key; this layer only adds the file's path and line.

use crate::scene_file::toml_error;
use crate::EnsembleError;
use brittle_core::specimen::{build, Built, SpecimenDef};
use brittle_core::CoreError;

/// Parse a specimen file's text; `path` names it in errors.
pub fn parse(text: &str, path: &str) -> Result<SpecimenDef, EnsembleError> {
    toml::from_str(text).map_err(|e| toml_error(path, text, e))
}

/// A core refusal as the file's error.
pub fn core_error(path: &str, e: CoreError) -> EnsembleError {
    match e {
        CoreError::Bad { key, reason } => EnsembleError::bad(path, &key, reason),
        other => EnsembleError::bad(path, "specimen", other.to_string()),
    }
}

/// Parse and build.
pub fn load(text: &str, path: &str) -> Result<Built, EnsembleError> {
    let def = parse(text, path)?;
    build(&def).map_err(|e| core_error(path, e))
}
