//! Output files: their paths checked before any work (exit 2, naming the
//! path, rather than after a whole campaign), each written whole (to a
//! temporary name in its folder, then renamed into place), and none written
//! over a file that ispkit did not write.
//!
//! How ispkit knows its own files: a folder it writes into holds either
//! the summary file of the command that wrote it, which names that run's
//! files (`summary.json` of `run`, `sweep.json` or `sweep-part.json` of
//! `sweep`, `sensor-study.json` of `sensor-study`), or the manifest
//! [`MANIFEST`], which lists the files ispkit wrote there that no such
//! summary accounts for (an unfinished run's, `identify`'s, `reproduce`'s,
//! a single `--out FILE`), one `command name` per line. docs/reliability.md
//! states the rules.

use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::exit::BadInput;

/// The name of the manifest of a folder ispkit writes into.
pub const MANIFEST: &str = ".ispkit-outputs";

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

/// The commands that write into a folder whose summary names the files
/// they wrote there.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Summary {
    /// `run --out`: `summary.json`, naming its experiments.
    Run,
    /// `sweep --out`: `sweep.json` or `sweep-part.json`.
    Sweep,
    /// `sensor-study --out`: `sensor-study.json`.
    SensorStudy,
}

/// The HTML report `ispkit report DIR` adds to an output folder.
const REPORT: &str = "index.html";

impl Summary {
    /// The files of the earlier run in `dir` that its summary accounts
    /// for, if it has one (a summary that does not parse accounts for none).
    fn earlier(self, dir: &Path) -> BTreeSet<String> {
        let mut names = BTreeSet::new();
        match self {
            Summary::Run => {
                let text = std::fs::read_to_string(dir.join("summary.json")).unwrap_or_default();
                if let Ok(r) = serde_json::from_str::<ispkit_sim::campaign::CampaignResult>(&text) {
                    names.extend(["summary.json", "scenario.toml", REPORT].map(String::from));
                    names.extend(r.experiments.iter().map(|e| experiment_csv(e.index)));
                }
            }
            Summary::Sweep => {
                let ours = ["sweep.json", "sweep-part.json"].iter().any(|m| {
                    std::fs::read_to_string(dir.join(m))
                        .is_ok_and(|t| serde_json::from_str::<serde_json::Value>(&t).is_ok())
                });
                if ours {
                    names.extend(
                        [
                            "sweep.csv",
                            "sweep.json",
                            "sweep.svg",
                            "sweep-part.json",
                            REPORT,
                        ]
                        .map(String::from),
                    );
                }
            }
            Summary::SensorStudy => {
                let text =
                    std::fs::read_to_string(dir.join("sensor-study.json")).unwrap_or_default();
                if serde_json::from_str::<serde_json::Value>(&text).is_ok() {
                    names.extend(["sensor-study.json", "sensor-study.md"].map(String::from));
                }
            }
        }
        names
    }
}

/// The name of experiment `index`'s recorded signals in a run's folder.
pub fn experiment_csv(index: u64) -> String {
    format!("experiment-{index:04}.csv")
}

/// One `command name` line of a [`MANIFEST`].
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
struct Entry {
    command: String,
    name: String,
}

/// The entries of `dir`'s manifest (none if it has none; lines that are
/// not `command name` are skipped).
fn read_manifest(dir: &Path) -> BTreeSet<Entry> {
    let text = std::fs::read_to_string(dir.join(MANIFEST)).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#'))
        .filter_map(|l| l.split_once(' '))
        .filter(|(_, name)| is_plain_name(name))
        .map(|(command, name)| Entry {
            command: command.to_owned(),
            name: name.to_owned(),
        })
        .collect()
}

/// A file name with no folder part: what a manifest may name.
fn is_plain_name(name: &str) -> bool {
    !name.is_empty() && name != "." && name != ".." && !name.contains('/') && !name.contains('\\')
}

/// The outputs of one command in one folder: which existing files it may
/// replace (those ispkit wrote), which it wrote, and the cleanup of the
/// earlier run's files that it did not write again.
#[derive(Debug)]
pub struct OutDir {
    dir: PathBuf,
    command: &'static str,
    summary: Option<Summary>,
    /// A single `--out FILE`: it adds its file to the folder and removes
    /// none (the folder is not its own).
    single: bool,
    /// The files ispkit wrote in the folder before, by the folder's summary
    /// and manifest.
    known: BTreeSet<String>,
    /// The earlier run's files of this command: removed at the end unless
    /// written again.
    earlier: BTreeSet<String>,
    /// The manifest as read, and as it grows.
    manifest: Mutex<BTreeSet<Entry>>,
    /// The names this run claimed.
    claimed: Mutex<BTreeSet<String>>,
}

impl OutDir {
    /// Opens `dir` (checked as [`check_dir`] does; created if missing) for
    /// the outputs of `command`; `summary`: the summary that names this
    /// command's files, if it has one. `planned`: the names to be written,
    /// as far as they are known before the work: each is checked
    /// ([`OutDir::claim`]).
    ///
    /// # Errors
    ///
    /// [`BadInput`] (exit 2) naming the folder, or a planned file that is
    /// in the way; an I/O failure creating the folder.
    pub fn open(
        dir: &Path,
        command: &'static str,
        summary: Option<Summary>,
        planned: &[String],
    ) -> anyhow::Result<OutDir> {
        let out = OutDir::preflight(dir, command, summary, planned)?;
        std::fs::create_dir_all(dir).map_err(|e| WriteError {
            file: dir.to_owned(),
            source: e,
        })?;
        out.record(planned)?;
        if summary == Some(Summary::Run) {
            // The earlier run's summary goes before the first new recording:
            // a folder holds a summary.json only beside the recordings of
            // the run it sums up (a run cut short leaves none).
            let earlier = dir.join("summary.json");
            match std::fs::remove_file(&earlier) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(WriteError {
                        file: earlier,
                        source: e,
                    }
                    .into());
                }
                _ => {}
            }
        }
        Ok(out)
    }

    /// The checks of [`OutDir::open`], nothing created: for a command that
    /// opens its folder only once its work is done.
    ///
    /// # Errors
    ///
    /// As [`OutDir::open`].
    pub fn preflight(
        dir: &Path,
        command: &'static str,
        summary: Option<Summary>,
        planned: &[String],
    ) -> Result<OutDir, BadInput> {
        check_dir(dir)?;
        let manifest = read_manifest(dir);
        let mut known: BTreeSet<String> = manifest.iter().map(|e| e.name.clone()).collect();
        let mut earlier: BTreeSet<String> = manifest
            .iter()
            .filter(|e| e.command == command)
            .map(|e| e.name.clone())
            .collect();
        for s in [Summary::Run, Summary::Sweep, Summary::SensorStudy] {
            let names = s.earlier(dir);
            if summary == Some(s) {
                earlier.extend(names.iter().cloned());
            }
            known.extend(names);
        }
        let out = OutDir {
            dir: dir.to_owned(),
            command,
            summary,
            single: false,
            known,
            earlier,
            manifest: Mutex::new(manifest),
            claimed: Mutex::new(BTreeSet::new()),
        };
        for name in planned {
            out.check(name)?;
        }
        Ok(out)
    }

    /// [`OutDir::open`] for the single file `name` of `command` in `dir`.
    fn single(dir: &Path, command: &'static str, name: &str) -> anyhow::Result<OutDir> {
        let mut out = OutDir::open(dir, command, None, &[name.to_owned()])?;
        out.single = true;
        Ok(out)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Refuses `name` if a file of that name is in the way: one ispkit did
    /// not write, or anything but a plain file.
    fn check(&self, name: &str) -> Result<(), BadInput> {
        let path = self.dir.join(name);
        let refuse = |why: &str| {
            BadInput::new(format!(
                "output {}: {why}; refusing to overwrite it (remove it, or choose another --out)",
                path.display()
            ))
        };
        match std::fs::symlink_metadata(&path) {
            Err(_) => Ok(()),
            Ok(m) if !m.file_type().is_file() => Err(refuse("exists and is not a plain file")),
            Ok(_) if !self.known.contains(name) && !self.recognized(&path, name) => {
                Err(refuse("exists and was not written by ispkit"))
            }
            Ok(_) => Ok(()),
        }
    }

    /// A file of a run whose summary is gone (a shard cut short, a summary
    /// removed), known by its contents: a recording whose first line is the
    /// header of [`CHANNELS`](ispkit_sim::experiment::CHANNELS), or a
    /// `scenario.toml` in ispkit's canonical form (it reads back and writes
    /// out as the same text: no comments, every key), which a scenario
    /// written by hand is not.
    fn recognized(&self, path: &Path, name: &str) -> bool {
        if self.summary != Some(Summary::Run) {
            return false;
        }
        if name.starts_with("experiment-") && name.ends_with(".csv") {
            use std::io::BufRead as _;
            let header = ispkit_sim::experiment::CHANNELS.map(|c| c.0).join(",");
            use std::io::Read as _;
            let mut first = String::new();
            // No more than the header and its newline is read.
            return std::fs::File::open(path)
                .map(|f| std::io::BufReader::new(f.take(header.len() as u64 + 2)))
                .and_then(|mut r| r.read_line(&mut first))
                .is_ok_and(|_| first.trim_end_matches('\n') == header);
        }
        if name == "scenario.toml" {
            let Ok(text) = ispkit_sim::file::read_text(path, ispkit_sim::file::TEXT_LIMIT) else {
                return false;
            };
            return ispkit_sim::scenario::Scenario::from_toml(&text, path)
                .ok()
                .and_then(|s| s.to_toml().ok())
                .is_some_and(|t| t == text);
        }
        false
    }

    /// Notes `names` in the manifest (and the claimed set) before they are
    /// written, so that a run cut short still knows them as its own.
    fn record(&self, names: &[String]) -> Result<(), WriteError> {
        let mut claimed = self
            .claimed
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        claimed.extend(names.iter().cloned());
        let mut manifest = self
            .manifest
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let before = manifest.len();
        manifest.extend(names.iter().map(|n| Entry {
            command: self.command.to_owned(),
            name: n.clone(),
        }));
        if manifest.len() == before {
            return Ok(());
        }
        write_manifest(&self.dir, &manifest)
    }

    /// The path of `name` in the folder, checked ([`OutDir::open`]'s
    /// refusals) and noted as written by this run.
    ///
    /// # Errors
    ///
    /// [`BadInput`] naming a file in the way; [`WriteError`] on the manifest.
    pub fn claim(&self, name: &str) -> anyhow::Result<PathBuf> {
        let listed = self
            .claimed
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .contains(name);
        if !listed {
            self.check(name)?;
            self.record(&[name.to_owned()])?;
        }
        Ok(self.dir.join(name))
    }

    /// Starts writing `name` ([`OutDir::claim`], [`AtomicFile::create`]).
    pub fn create(&self, name: &str) -> anyhow::Result<AtomicFile> {
        let path = self.claim(name)?;
        Ok(AtomicFile::create(&path)?)
    }

    /// Writes `name` whole with `write` ([`write_with`]).
    pub fn write_with(
        &self,
        name: &str,
        write: impl FnOnce(&mut AtomicFile) -> std::io::Result<()>,
    ) -> anyhow::Result<()> {
        let path = self.claim(name)?;
        write_with(&path, write)?;
        crate::verbose!("wrote {}", path.display());
        Ok(())
    }

    /// Writes `contents` as `name` whole.
    pub fn write(&self, name: &str, contents: &str) -> anyhow::Result<()> {
        self.write_with(name, |f| f.write_all(contents.as_bytes()))
    }

    /// Writes the model file `name` whole.
    pub fn write_model(
        &self,
        name: &str,
        model: &ispkit_sim::model::ModelFile,
    ) -> anyhow::Result<()> {
        let path = self.claim(name)?;
        write_model(&path, model)?;
        crate::verbose!("wrote {}", path.display());
        Ok(())
    }

    /// Ends the run's outputs: the earlier run's files of this command that
    /// this run did not write are removed, and the manifest keeps only what
    /// no summary accounts for (a command with a summary, written by now,
    /// drops its lines; the manifest goes when it is empty).
    ///
    /// # Errors
    ///
    /// [`WriteError`] naming a file that cannot be removed, or the manifest.
    pub fn finish(self) -> Result<(), WriteError> {
        let claimed = self
            .claimed
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let earlier = if self.single {
            BTreeSet::new()
        } else {
            self.earlier
        };
        for stale in earlier.difference(&claimed) {
            let path = self.dir.join(stale);
            match std::fs::remove_file(&path) {
                Ok(()) => crate::verbose!("removed {} (of the earlier run)", path.display()),
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => {
                    return Err(WriteError {
                        file: path,
                        source: e,
                    });
                }
            }
        }
        let mut manifest = self
            .manifest
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let before = manifest.clone();
        manifest.retain(|e| {
            let mine = e.command == self.command && !self.single;
            if mine {
                // This command's lines: those of this run, unless its summary names them.
                self.summary.is_none() && claimed.contains(&e.name)
            } else {
                // Another command's file that this run wrote over is this
                // run's now; one removed since is forgotten.
                !claimed.contains(&e.name) && self.dir.join(&e.name).exists()
            }
        });
        if self.summary.is_none() {
            for name in &claimed {
                manifest.insert(Entry {
                    command: self.command.to_owned(),
                    name: name.clone(),
                });
            }
        }
        if manifest == before {
            return Ok(());
        }
        write_manifest(&self.dir, &manifest)
    }
}

/// Writes (whole) or removes (when empty) `dir`'s manifest.
fn write_manifest(dir: &Path, entries: &BTreeSet<Entry>) -> Result<(), WriteError> {
    let path = dir.join(MANIFEST);
    if entries.is_empty() {
        return match std::fs::remove_file(&path) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(WriteError {
                file: path,
                source: e,
            }),
            _ => Ok(()),
        };
    }
    write_with(&path, |f| {
        writeln!(
            f,
            "# Files ispkit wrote here (command name); see docs/reliability.md."
        )?;
        for e in entries {
            writeln!(f, "{} {}", e.command, e.name)?;
        }
        Ok(())
    })
}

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
/// it), noted in its folder's [`MANIFEST`] as ispkit's.
///
/// # Errors
///
/// [`BadInput`] for a file in the way; [`WriteError`] naming the file.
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
