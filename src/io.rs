//! Files as tcpcal writes and reads them. Every write is atomic: the bytes go to a
//! temporary file in the same directory, renamed into place when complete, so a reader
//! (or a run that was interrupted) never sees a half-written result. Every failure is an
//! [`Error::Io`] naming the file and what was being done.

use crate::error::{Error, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary file next to `path` that becomes `path`: `PATH.PID.tmp`.
fn temporary(path: &Path) -> PathBuf {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(format!(".{}.tmp", std::process::id()));
    PathBuf::from(tmp)
}

fn io_error<'a>(path: &'a Path, action: &'static str) -> impl FnOnce(std::io::Error) -> Error + 'a {
    move |source| Error::Io {
        path: path.to_path_buf(),
        action,
        source,
    }
}

/// Creates the parent directory of `path` (and its parents) when it does not exist.
fn create_parent(path: &Path) -> Result<()> {
    match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(io_error(path, "cannot create the directory of"))
        }
        None => Ok(()),
    }
}

/// Renames the finished temporary `tmp` to `path`, removing `tmp` if that fails.
fn move_into_place(tmp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(tmp, path).map_err(|source| {
        let _ = std::fs::remove_file(tmp);
        Error::Io {
            path: path.to_path_buf(),
            action: "cannot move the finished file into place",
            source,
        }
    })
}

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename,
/// so that a reader never sees a half-written file.
///
/// # Errors
/// [`Error::Io`] when the directory cannot be created or the file cannot be written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    create_parent(path)?;
    let tmp = temporary(path);
    std::fs::write(&tmp, bytes).map_err(io_error(path, "cannot write"))?;
    move_into_place(&tmp, path)
}

/// A file written piece by piece and put in place only by [`AtomicFile::commit`]: until
/// then the bytes are in a temporary file next to it, which is removed when the
/// `AtomicFile` is dropped uncommitted (an error or a cancelled run leaves nothing).
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<BufWriter<File>>,
}

impl AtomicFile {
    /// Starts writing `path` (creating its directory).
    ///
    /// # Errors
    /// [`Error::Io`] when the directory or the temporary file cannot be created.
    pub fn create(path: &Path) -> Result<AtomicFile> {
        create_parent(path)?;
        let tmp = temporary(path);
        let file = File::create(&tmp).map_err(io_error(path, "cannot write"))?;
        Ok(AtomicFile {
            path: path.to_path_buf(),
            tmp,
            writer: Some(BufWriter::new(file)),
        })
    }

    /// Flushes the bytes written and renames the file into place.
    ///
    /// # Errors
    /// [`Error::Io`] when the bytes cannot be written or the file cannot be moved.
    pub fn commit(mut self) -> Result<()> {
        if let Some(w) = self.writer.take() {
            if let Err(e) = w.into_inner() {
                let _ = std::fs::remove_file(&self.tmp);
                return Err(io_error(&self.path, "cannot write")(e.into_error()));
            }
        }
        move_into_place(&self.tmp, &self.path)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.writer.as_mut() {
            Some(w) => w.write(buf),
            None => Err(std::io::Error::other("the file is already committed")),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.writer.as_mut().map_or(Ok(()), Write::flush)
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Reads a text file; `action` says what for in the message ("cannot read scenario").
///
/// # Errors
/// [`Error::Io`] naming the file.
pub fn read_to_string(path: &Path, action: &'static str) -> Result<String> {
    std::fs::read_to_string(path).map_err(io_error(path, action))
}

/// Reads a whole file as bytes; `action` says what for ("cannot read touch log").
///
/// # Errors
/// [`Error::Io`] naming the file and `action`.
pub fn read(path: &Path, action: &'static str) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(io_error(path, action))
}

/// Creates an output directory and its parents.
///
/// # Errors
/// [`Error::Io`] "cannot create the output directory".
pub fn create_dir_all(path: &Path) -> Result<()> {
    std::fs::create_dir_all(path).map_err(io_error(path, "cannot create the output directory"))
}
