//! Atomic file replacement: write a temporary file beside the target (tempfile), flush it to
//! disk, and rename it over the target, so a reader never sees half a file.

use crate::ReportError;
use std::io::Write;
use std::path::Path;

/// The mode every output asks for before the umask: read and write for all, as `File::create`.
pub const OUTPUT_MODE: u32 = 0o666;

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
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        // A temporary file is made owner-only; the file it becomes is an ordinary output, so
        // it asks for 0666 and the process's umask decides, as for any file `create` makes.
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            builder.permissions(std::fs::Permissions::from_mode(OUTPUT_MODE));
        }
        let mut tmp = builder.tempfile_in(dir).map_err(|e| e.to_string())?;
        fill(tmp.as_file_mut())?;
        halt_hook(&name, tmp.as_file());
        tmp.as_file().sync_all().map_err(|e| e.to_string())?;
        tmp.persist(path).map(|_| ()).map_err(|e| e.error.to_string())
    })();
    result.map_err(|e| ReportError::write(path, e))
}

/// The test suite's stand-in for a kill while a file is written: with
/// `BRITTLE_TEST_HALT_WRITING=NAME`, writing the file NAME stops half-way (its temporary file
/// cut to half its length) and the process ends at once (exit 137, as SIGKILL would), before
/// the rename. Unset, one environment lookup per file written.
fn halt_hook(name: &str, tmp: &std::fs::File) {
    if std::env::var("BRITTLE_TEST_HALT_WRITING").is_ok_and(|v| v == name) {
        let len = tmp.metadata().map(|m| m.len()).unwrap_or(0);
        let _ = tmp.set_len(len / 2);
        std::process::exit(137);
    }
}

/// Remove the temporary files [`with_temp`] leaves beside its targets in `dir` when the
/// process was killed mid-write (`.NAME.XXXXXX.tmp`). Call only while holding the folder.
pub fn remove_stale_temps(dir: &Path) -> std::io::Result<usize> {
    let mut n = 0;
    for e in std::fs::read_dir(dir)?.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with('.') && name.ends_with(".tmp") && e.file_type().is_ok_and(|t| t.is_file()) {
            std::fs::remove_file(e.path())?;
            n += 1;
        }
    }
    Ok(n)
}
