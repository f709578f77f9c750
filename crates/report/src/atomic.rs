//! Atomic file replacement: write a temporary file beside the target (tempfile), flush it to
//! disk, and rename it over the target, so a reader never sees half a file.

use crate::ReportError;
use std::io::Write;
use std::path::Path;

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ReportError> {
    with_temp(path, |f| f.write_all(bytes).map_err(|e| e.to_string()))
}

/// Create a temporary file beside `path`, let `fill` write it, then rename it over `path`. On
/// any error the temporary file is removed and `path` is left as it was.
pub fn with_temp(path: &Path, fill: impl FnOnce(&mut std::fs::File) -> Result<(), String>) -> Result<(), ReportError> {
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let result = (|| {
        let mut tmp = tempfile::Builder::new().prefix(&format!(".{name}.")).suffix(".tmp").tempfile_in(dir).map_err(|e| e.to_string())?;
        fill(tmp.as_file_mut())?;
        tmp.as_file().sync_all().map_err(|e| e.to_string())?;
        tmp.persist(path).map(|_| ()).map_err(|e| e.error.to_string())
    })();
    result.map_err(|e| ReportError::write(path, e))
}
