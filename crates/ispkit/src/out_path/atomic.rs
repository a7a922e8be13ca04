//! Files written whole: to a temporary name in their folder, synced, then
//! renamed into place and the folder synced; nothing left behind on an
//! error.

use std::io::Write;
use std::path::{Path, PathBuf};

/// A failure to write an output file, naming the file (not its temporary
/// name): the run failed, exit code 1. The temporary file is not left
/// behind.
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
    /// before), renames it into place and syncs its folder.
    ///
    /// # Errors
    ///
    /// [`WriteError`] naming the file; the temporary file is removed (if
    /// only the folder's sync failed, the file is in place, whole).
    pub fn commit(mut self) -> Result<(), WriteError> {
        let Some(out) = self.out.take() else {
            return Ok(());
        };
        let done = out
            .into_inner()
            .map_err(std::io::IntoInnerError::into_error)
            .and_then(|f| f.sync_all())
            .and_then(|()| std::fs::rename(&self.partial, &self.path))
            .and_then(|()| sync_folder_of(&self.path));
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

/// Syncs the folder that holds `path` to the disk, so that the rename into
/// place survives a power cut as the file's bytes do (POSIX makes a new
/// directory entry durable only through the directory's own `fsync`).
/// A folder that cannot be synced is accepted as it is: a file system
/// that cannot sync one (`EINVAL`: some network and FUSE file systems), or
/// a folder that may be written but not read (`chmod 333`), which cannot be
/// opened to be synced. On systems other than Unix there is nothing to do.
fn sync_folder_of(path: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::io::ErrorKind::{InvalidInput, PermissionDenied, Unsupported};
        let folder = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        match std::fs::File::open(folder).and_then(|d| d.sync_all()) {
            Err(e) if matches!(e.kind(), InvalidInput | PermissionDenied | Unsupported) => Ok(()),
            other => other,
        }
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        Ok(())
    }
}

/// How a temporary name begins; the writing process's id follows, then `-`
/// and the file's name.
const PARTIAL_PREFIX: &str = ".ispkit-partial-";

/// The id of the process that writes the temporary file `name`, if `name`
/// is a temporary name.
fn partial_writer(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(PARTIAL_PREFIX)?;
    let (pid, file) = rest.split_once('-')?;
    // All digits: `parse` alone would take a sign (`+12`).
    if file.is_empty() || !pid.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    pid.parse().ok()
}

/// How long a temporary file must have been left untouched before it is
/// taken for a leftover: a minute. A recording streams as the experiment
/// runs, which simulates much faster than real time, so its 64 KiB buffer
/// reaches the file many times a second; every other file is written whole
/// in well under a minute. The wait keeps the file of a writer that `/proc`
/// cannot see (a process on another machine that shares the folder) from
/// being taken for one whose writer is gone.
const PARTIAL_LEFT_FOR: std::time::Duration = std::time::Duration::from_secs(60);

/// Removes the temporary files in `dir` whose writer is no longer running:
/// what a process killed mid-write (`SIGKILL`, out of memory) left behind.
/// A process is known to be gone only where `/proc` lists the running
/// processes (Linux); elsewhere nothing is removed. A file whose id is that
/// of a running process (its writer, or another process that reused the
/// id), one modified less than [`PARTIAL_LEFT_FOR`] ago, or anything that is
/// not a plain file is left alone. Best effort: a file that cannot be
/// removed stays. Returns the names removed.
pub(super) fn remove_orphaned_partials(dir: &Path) -> Vec<String> {
    let procs = Path::new("/proc");
    if !procs.join("self").exists() {
        return Vec::new();
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut removed = Vec::new();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(name) = name.to_str() else { continue };
        let Some(pid) = partial_writer(name) else {
            continue;
        };
        let plain = entry.file_type().is_ok_and(|t| t.is_file());
        let left = entry
            .metadata()
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .is_some_and(|age| age >= PARTIAL_LEFT_FOR);
        if plain
            && left
            && pid != std::process::id()
            && !procs.join(pid.to_string()).exists()
            && std::fs::remove_file(entry.path()).is_ok()
        {
            removed.push(name.to_owned());
        }
    }
    removed
}

/// The temporary name of `path` (whose file name is `name`) while it is
/// written: hidden, in the same folder, with the same extension.
fn partial_name(path: &Path, name: &std::ffi::OsStr) -> PathBuf {
    let mut temp = std::ffi::OsString::from(format!("{PARTIAL_PREFIX}{}-", std::process::id()));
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
            .and_then(|()| sync_folder_of(path))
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_temporary_name_gives_its_writer() {
        let dir = tempfile::tempdir().unwrap();
        let name = partial_name(&dir.path().join("a.csv"), "a.csv".as_ref());
        let name = name.file_name().unwrap().to_str().unwrap();
        assert_eq!(partial_writer(name), Some(std::process::id()));
        assert_eq!(partial_writer(".ispkit-partial-12-b-c.csv"), Some(12));
        for not in [
            "a.csv",
            ".ispkit-partial-12",
            ".ispkit-partial-12-",
            ".ispkit-partial--a.csv",
            ".ispkit-partial-1x-a.csv",
            ".ispkit-partial-+12-a.csv",
            ".ispkit-partial-99999999999-a.csv",
        ] {
            assert_eq!(partial_writer(not), None, "{not}");
        }
    }

    #[test]
    #[cfg(target_os = "linux")]
    fn only_the_partials_of_processes_that_are_gone_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        // Linux ids are at most 2^22 (`pid_max`): no process has this one.
        let gone = ".ispkit-partial-4294967295-experiment-0000.csv";
        let running = format!(".ispkit-partial-{}-a.csv", std::process::id());
        let init = ".ispkit-partial-1-b.csv"; // init runs as long as the system
        let fresh = ".ispkit-partial-4294967293-c.csv"; // written a moment ago
        let an_hour_ago = std::time::SystemTime::now() - std::time::Duration::from_secs(3600);
        for name in [gone, running.as_str(), init, "a.csv", fresh] {
            let f = std::fs::File::create(dir.path().join(name)).unwrap();
            if name != fresh {
                f.set_modified(an_hour_ago).unwrap();
            }
        }
        // A folder under a temporary name, as old as the files: not a file.
        let folder = dir.path().join(".ispkit-partial-4294967294-d");
        std::fs::create_dir(&folder).unwrap();
        std::fs::File::open(&folder)
            .unwrap()
            .set_modified(an_hour_ago)
            .unwrap();
        // A link under a temporary name, as old as the files: not a file
        // (removing it would remove the link, not what it names).
        let link = ".ispkit-partial-4294967292-l.csv";
        std::os::unix::fs::symlink("a.csv", dir.path().join(link)).unwrap();
        let touched = std::process::Command::new("touch")
            .args(["-h", "-d", "1 hour ago"])
            .arg(dir.path().join(link))
            .status()
            .unwrap();
        assert!(touched.success());
        assert_eq!(remove_orphaned_partials(dir.path()), [gone]);
        let mut left: Vec<String> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        left.sort();
        let mut expected = [
            ".ispkit-partial-1-b.csv",
            fresh,
            ".ispkit-partial-4294967294-d",
            link,
            running.as_str(),
            "a.csv",
        ];
        expected.sort_unstable();
        assert_eq!(left, expected);
    }

    #[test]
    #[cfg(unix)]
    fn a_folder_is_synced_or_its_absence_reported() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_whole(&path, "x\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x\n");
        sync_folder_of(&path).unwrap();
        // A bare name is in the current folder.
        sync_folder_of(Path::new("a.txt")).unwrap();
        // A folder that is not there cannot be synced: the error is the
        // open's, not a silent success.
        let gone = dir.path().join("no-such-folder").join("a.txt");
        assert_eq!(
            sync_folder_of(&gone).unwrap_err().kind(),
            std::io::ErrorKind::NotFound
        );
    }
}
