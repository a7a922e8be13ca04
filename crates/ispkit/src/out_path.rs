//! Checks of the output paths (`--out`) before any work, so that a path that
//! cannot be written is refused at once (exit 2, naming it) rather than
//! after a whole campaign.

use std::path::{Path, PathBuf};

use anyhow::Context;

use crate::exit::BadInput;

/// Writes `contents` to `path` whole: to `path` with `.partial` appended
/// first, then renamed into place, so that a reader (`merge`, a job that
/// waits for the file) never finds a part of it under the final name.
pub fn write_whole(path: &Path, contents: &str) -> anyhow::Result<()> {
    let mut partial = path.as_os_str().to_owned();
    partial.push(".partial");
    let partial = PathBuf::from(partial);
    std::fs::write(&partial, contents).with_context(|| format!("writing {}", partial.display()))?;
    std::fs::rename(&partial, path).with_context(|| format!("writing {}", path.display()))?;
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
