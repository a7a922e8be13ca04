//! Output paths checked before any work: a folder that can be made and
//! written, a file whose folder exists, no file in the way that ispkit did
//! not write, and the input not taken for the output.

use std::path::{Path, PathBuf};

use super::{AtomicFile, OutDir, write_by_path};
use crate::exit::BadInput;

/// The folder and the name of the single output file `path`.
fn split(path: &Path) -> Result<(&Path, String), BadInput> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .ok_or_else(|| BadInput::new(format!("output {}: no file name", path.display())))?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    Ok((dir, name))
}

/// Checks, before any work, that the single output file `path` of
/// `command` can be written: [`check_file`], and no file in the way that
/// ispkit did not write.
///
/// # Errors
///
/// [`BadInput`] naming the path.
pub fn check_single(path: &Path, command: &'static str) -> Result<(), BadInput> {
    check_file(path)?;
    let (dir, name) = split(path)?;
    OutDir::preflight(dir, command, None, &[name])?;
    Ok(())
}

/// Writes the single output file `path` of `command` whole (`write` fills
/// it), noted in its folder's [`MANIFEST`](super::MANIFEST) as ispkit's.
///
/// # Errors
///
/// [`BadInput`] for a file in the way; [`WriteError`](super::WriteError) naming the file.
pub fn write_single(
    path: &Path,
    command: &'static str,
    write: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    let (dir, name) = split(path)?;
    let out = OutDir::single(dir, command, &name)?;
    out.write_with(&name, write)?;
    out.finish()?;
    Ok(())
}

/// [`write_single`] by a writer that takes a path ([`write_by_path`]).
///
/// # Errors
///
/// As [`write_single`].
pub fn write_single_by_path(
    path: &Path,
    command: &'static str,
    write: impl FnOnce(&Path) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let (dir, name) = split(path)?;
    let out = OutDir::single(dir, command, &name)?;
    write_by_path(&out.claim(&name)?, write)?;
    out.finish()?;
    Ok(())
}

/// Refuses an output `out` that is the input `input` (the same file, by
/// any name): writing it would destroy what is being read.
///
/// # Errors
///
/// [`BadInput`] naming both.
pub fn not_the_input(out: &Path, input: &Path) -> Result<(), BadInput> {
    let same = match (std::fs::canonicalize(out), std::fs::canonicalize(input)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(BadInput::new(format!(
            "output {} is the input {}: refusing to overwrite it",
            out.display(),
            input.display()
        )));
    }
    Ok(())
}

/// Checks that `dir` can hold the output files: it is a folder, or it does
/// not exist and the nearest existing folder above it is one (so that it can
/// be created); and that folder is writable. Nothing is created.
pub fn check_dir(dir: &Path) -> Result<(), BadInput> {
    let refuse = |why: String| BadInput::new(format!("output {}: {why}", dir.display()));
    match std::fs::metadata(dir) {
        Ok(m) if m.is_dir() => {
            return writable(dir).map_err(|e| refuse(format!("the folder is not writable ({e})")));
        }
        Ok(_) => return Err(refuse("exists and is not a folder".to_owned())),
        // Missing, or below a file (not a directory), or in a folder that
        // cannot be searched: the nearest existing path above tells which.
        Err(_) => {}
    }
    let (ancestor, meta) = nearest_existing(dir).map_err(|(p, e)| {
        refuse(format!(
            "cannot be created: {} cannot be read ({e})",
            p.display()
        ))
    })?;
    if !meta.is_dir() {
        return Err(refuse(format!(
            "cannot be created: {} is not a folder",
            ancestor.display()
        )));
    }
    writable(&ancestor).map_err(|e| {
        refuse(format!(
            "cannot be created: {} is not writable ({e})",
            ancestor.display()
        ))
    })
}

/// Checks that the file `path` can be written: it is not a folder, and its
/// folder exists, is a folder and is writable. Nothing is created.
pub fn check_file(path: &Path) -> Result<(), BadInput> {
    let refuse = |why: String| BadInput::new(format!("output {}: {why}", path.display()));
    if std::fs::metadata(path).is_ok_and(|m| m.is_dir()) {
        return Err(refuse("is a folder, not a file".to_owned()));
    }
    let parent = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    match std::fs::metadata(parent) {
        Ok(m) if m.is_dir() => writable(parent).map_err(|e| {
            refuse(format!(
                "its folder {} is not writable ({e})",
                parent.display()
            ))
        }),
        Ok(_) => Err(refuse(format!("{} is not a folder", parent.display()))),
        Err(e) => Err(refuse(format!(
            "its folder {} cannot be read ({e})",
            parent.display()
        ))),
    }
}

/// The nearest path above `path` that exists, with its metadata; the
/// working folder's error if not even it can be read.
fn nearest_existing(
    path: &Path,
) -> Result<(PathBuf, std::fs::Metadata), (PathBuf, std::io::Error)> {
    let mut p = path.to_path_buf();
    loop {
        p = match p.parent() {
            Some(q) if !q.as_os_str().is_empty() => q.to_path_buf(),
            // A relative path: its first component is in the working folder.
            _ => PathBuf::from("."),
        };
        match std::fs::metadata(&p) {
            Ok(m) => return Ok((p, m)),
            Err(e) if p == Path::new(".") => return Err((p, e)),
            Err(_) => {}
        }
    }
}

/// Tries to create (then removes) a file in `dir`: the one sure test of
/// write permission, whoever the user and whatever the file system.
fn writable(dir: &Path) -> std::io::Result<()> {
    let probe = dir.join(format!(".ispkit-write-check-{}", std::process::id()));
    match std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&probe)
    {
        Ok(_) => std::fs::remove_file(&probe),
        // Left by an earlier process of the same id: the folder took it.
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => Ok(()),
        Err(e) => Err(e),
    }
}
