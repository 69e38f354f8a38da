//! Reports: what tcpcal writes for people and for other tools, and how files are written
//! (always atomically: a temporary file renamed into place, never a half-written result).

pub mod calibration_format;
pub mod calibration_json;
pub mod calibration_text;
pub mod plots;
pub mod summary_json;
pub mod summary_md;
pub mod sweep_table;

pub use calibration_format::{CalibrationFormat, OutputFormat};

use crate::error::{Error, Result};
use std::path::Path;

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename,
/// so that a reader never sees a half-written file.
///
/// # Errors
/// [`Error::Io`] when the directory cannot be created or the file cannot be written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |action: &'static str| {
        move |source| Error::Io {
            path: path.to_path_buf(),
            action,
            source,
        }
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io("cannot create the directory of"))?;
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    let tmp = std::path::PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(io("cannot write"))?;
    std::fs::rename(&tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Error::Io {
            path: path.to_path_buf(),
            action: "cannot move the finished file into place",
            source,
        }
    })
}
