//! What a run leaves on disk besides its CSV: ParaView fields ([`vtk`], [`fields`]), PNG plots
//! ([`plot`]), and the atomic write every file goes through, so an interrupted write never
//! leaves a partial file looking complete.

pub mod fields;
pub mod picture;
pub mod plot;
pub mod vtk;

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::CoreError;

/// An I/O error naming the path.
pub(crate) fn io_error(path: &Path, e: impl std::fmt::Display) -> CoreError {
    CoreError::Io { path: path.display().to_string(), reason: e.to_string() }
}

/// Writes `bytes` to `path` atomically: a temporary file next to it, flushed to disk (fsync),
/// then renamed over `path` (and the directory synced). A crash at any point leaves either the
/// old file or the new one, never a mixture.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CoreError> {
    let name = path.file_name().ok_or_else(|| io_error(path, "not a file name"))?;
    let mut tmp_name = name.to_os_string();
    tmp_name.push(".partial");
    let tmp: PathBuf = path.with_file_name(tmp_name);
    let result = (|| -> std::io::Result<()> {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)?;
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            // persist the rename; not every platform can open a directory, so best effort
            if let Ok(d) = File::open(dir) {
                let _ = d.sync_all();
            }
        }
        Ok(())
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io_error(path, e)
    })
}

/// Creates `dir` (and parents) and proves it is writable by writing and removing a probe file,
/// so a bad output directory is reported before any work is done.
pub fn prepare_dir(dir: &Path) -> Result<(), CoreError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| io_error(dir, format!("cannot create the output directory: {e}")))?;
    if !dir.is_dir() {
        return Err(io_error(dir, "the output path exists and is not a directory"));
    }
    let probe = dir.join(".ifem-write-probe");
    std::fs::write(&probe, b"probe")
        .map_err(|e| io_error(dir, format!("the output directory is not writable: {e}")))?;
    std::fs::remove_file(&probe).map_err(|e| io_error(&probe, e))?;
    Ok(())
}
