//! Files written whole: to a temporary name in their folder, synced, then
//! renamed into place; nothing left behind on an error.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A failure to write an output file, naming the file (not its temporary
/// name): the run failed, exit code 1. The file is not left behind.
#[derive(Debug, thiserror::Error)]
#[error("writing {}", file.display())]
pub struct WriteError {
    /// The file that could not be written.
    pub file: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// A file being written: its bytes go to a temporary name beside it
/// (`.ispkit-partial-PID-NAME`, in the same folder, so that the rename is
/// atomic; its extension is the file's),
/// which [`AtomicFile::commit`] flushes, syncs to the disk and renames into
/// place. Dropped uncommitted (an error, a panic unwinding), it removes the
/// temporary file: a reader never finds a part of a file under its name, and
/// a failed write leaves nothing.
#[derive(Debug)]
pub struct AtomicFile {
    path: PathBuf,
    partial: PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Starts writing `path`. An existing file's permissions are kept.
    ///
    /// # Errors
    ///
    /// [`WriteError`] naming `path` if the temporary file cannot be created.
    pub fn create(path: &Path) -> Result<AtomicFile, WriteError> {
        let fail = |source| WriteError {
            file: path.to_owned(),
            source,
        };
        let name = path.file_name().ok_or_else(|| {
            fail(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "no file name",
            ))
        })?;
        let partial = partial_name(path, name);
        // A new file, never one found under that name: a leftover of an
        // earlier process with the same id, or a link planted there, is
        // removed (the link itself, not what it points to) and not written
        // through.
        let open = || {
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&partial)
        };
        let file = match open() {
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                std::fs::remove_file(&partial).map_err(fail)?;
                open().map_err(fail)?
            }
            other => other.map_err(fail)?,
        };
        if let Ok(m) = std::fs::metadata(path)
            && m.is_file()
        {
            // Best effort: the file's mode survives its replacement.
            let _ = file.set_permissions(m.permissions());
        }
        Ok(AtomicFile {
            path: path.to_owned(),
            partial,
            out: Some(std::io::BufWriter::with_capacity(1 << 16, file)),
        })
    }

    /// The file's final name.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The error of `source` on this file.
    pub fn error(&self, source: std::io::Error) -> WriteError {
        WriteError {
            file: self.path.clone(),
            source,
        }
    }

    /// Flushes the file, syncs it to the disk (a full disk shows here if not
    /// before) and renames it into place.
    ///
    /// # Errors
    ///
    /// [`WriteError`] naming the file; the temporary file is removed.
    pub fn commit(mut self) -> Result<(), WriteError> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let done = out
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.partial, &self.path));
        done.map_err(|e| {
            let _ = std::fs::remove_file(&self.partial);
            self.error(e)
        })
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.out.as_mut() {
            Some(o) => o.write(buf),
            None => Err(std::io::ErrorKind::NotConnected.into()),
        }
    }

    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        match self.out.as_mut() {
            Some(o) => o.write_all(buf),
            None => Err(std::io::ErrorKind::NotConnected.into()),
        }
    }

    fn flush(&mut self) -> std::io::Result<()> {
        match self.out.as_mut() {
            Some(o) => o.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if let Some(out) = self.out.take() {
            // Unwritten bytes are dropped with the file they belonged to.
            let (file, _) = out.into_parts();
            drop(file);
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// The temporary name of `path` (whose file name is `name`) while it is
/// written: hidden, in the same folder, with the same extension.
fn partial_name(path: &Path, name: &std::ffi::OsStr) -> PathBuf {
    let mut temp = std::ffi::OsString::from(format!(".ispkit-partial-{}-", std::process::id()));
    temp.push(name);
    path.with_file_name(temp)
}

/// Writes `path` whole by a writer that takes a path (`write` writes the
/// temporary name it is given, which keeps the file's extension), then
/// renames it into place; on any error nothing is left.
///
/// # Errors
///
/// `write`'s error, or [`WriteError`] naming `path`.
pub fn write_by_path(
    path: &Path,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let name = path.file_name().unwrap_or(path.as_os_str());
    let partial = partial_name(path, name);
    let done = write(&partial).and_then(|()| {
        std::fs::File::open(&partial)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&partial, path))
            .map_err(|e| {
                WriteError {
                    file: path.to_owned(),
                    source: e,
                }
                .into()
            })
    });
    if done.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    done
}

/// Writes a model file (TOML) whole.
///
/// # Errors
///
/// [`WriteError`] naming `path`.
pub fn write_model(path: &Path, model: &ispkit_sim::model::ModelFile) -> anyhow::Result<()> {
    let text = toml::to_string(model)?;
    write_whole(path, &text)
}

/// Writes `path` whole through an [`AtomicFile`]: `write` fills it, then it
/// is renamed into place; on any error nothing is left.
///
/// # Errors
///
/// [`WriteError`] naming `path`.
pub fn write_with(
    path: &Path,
    write: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> Result<(), WriteError> {
    let mut f = AtomicFile::create(path)?;
    write(&mut f).map_err(|e| f.error(e))?;
    f.commit()
}

/// Writes `contents` to `path` whole ([`write_with`]), so that a reader
/// (`merge`, a job that waits for the file) never finds a part of it under
/// the final name.
pub fn write_whole(path: &Path, contents: &str) -> anyhow::Result<()> {
    Ok(write_with(path, |f| f.write_all(contents.as_bytes()))?)
}
