//! The outputs of one command in one folder: which files ispkit wrote there
//! before (by the folder's summary or its manifest), which this run writes,
//! and the earlier run's files it did not write again.

use std::collections::{BTreeMap, BTreeSet};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use super::atomic::remove_orphaned_partials;
use super::checks::check_dir;
use super::{AtomicFile, MANIFEST, WriteError, write_model, write_with};
use crate::exit::BadInput;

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
                let text = earlier_text(&dir.join("summary.json"));
                if let Ok(r) = serde_json::from_str::<ispkit_sim::campaign::CampaignResult>(&text) {
                    names.extend(["summary.json", "scenario.toml", REPORT].map(String::from));
                    names.extend(r.experiments.iter().map(|e| experiment_csv(e.index)));
                }
            }
            Summary::Sweep => {
                let ours = ["sweep.json", "sweep-part.json"].iter().any(|m| {
                    serde_json::from_str::<serde_json::Value>(&earlier_text(&dir.join(m))).is_ok()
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
                let text = earlier_text(&dir.join("sensor-study.json"));
                if serde_json::from_str::<serde_json::Value>(&text).is_ok() {
                    names.extend(["sensor-study.json", "sensor-study.md"].map(String::from));
                }
            }
        }
        names
    }
}

/// The most of an earlier summary or manifest that is read: 1 GiB. A run's
/// summary holds about 900 B per experiment (pretty-printed JSON), so this
/// is some 1.2 million experiments, each with its own CSV in the same
/// folder; a manifest line is a few tens of bytes. A larger file is not one
/// ispkit wrote.
const SUMMARY_LIMIT: u64 = 1 << 30;

/// The text of an earlier summary or of the manifest, or nothing if it is
/// absent, not a regular file (a FIFO is not waited on, a device not read
/// without end), over [`SUMMARY_LIMIT`] or not UTF-8: such a file accounts
/// for no file.
fn earlier_text(path: &Path) -> String {
    ispkit_sim::file::read_text(path, SUMMARY_LIMIT).unwrap_or_default()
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
    let text = earlier_text(&dir.join(MANIFEST));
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
    /// The folder, locked for this command while it writes there
    /// ([`FolderLock`]); unlocked before [`OutDir::open`].
    _lock: FolderLock,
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
        check_dir(dir)?;
        std::fs::create_dir_all(dir).map_err(|e| WriteError {
            file: dir.to_owned(),
            source: e,
        })?;
        // The folder is locked before what it holds is read.
        let lock = FolderLock::acquire(dir);
        let mut out = OutDir::preflight(dir, command, summary, planned)?;
        out._lock = lock;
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
            _lock: FolderLock::UNLOCKED,
        };
        for name in planned {
            out.check(name)?;
        }
        Ok(out)
    }

    /// [`OutDir::open`] for the single file `name` of `command` in `dir`.
    pub(super) fn single(dir: &Path, command: &'static str, name: &str) -> anyhow::Result<OutDir> {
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
    /// this run did not write are removed, as are temporary files left by a
    /// process that was killed mid-write, and the manifest keeps only what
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
        for left in remove_orphaned_partials(&self.dir) {
            crate::verbose!(
                "removed {} (left by a process that is gone)",
                self.dir.join(left).display()
            );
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

/// The folders this process has locked, by their canonical path: a second
/// [`OutDir`] of the same folder in one process shares the lock instead of
/// waiting for itself (a lock taken through one handle blocks another
/// handle of the same process), and the lock is released when the last of
/// them is dropped, in whichever order they are.
static LOCKED: Mutex<BTreeMap<PathBuf, SharedLock>> = Mutex::new(BTreeMap::new());

/// A folder's lock, held through its open handle, and how many
/// [`FolderLock`]s of this process share it.
#[derive(Debug)]
struct SharedLock {
    /// The folder, locked (closing it releases the lock).
    _folder: std::fs::File,
    /// The [`FolderLock`]s that hold it, at least 1.
    holders: usize,
}

/// A folder locked for one ispkit command: an advisory lock (`flock`) on
/// the folder itself, so nothing is added to it, released when the
/// command's [`OutDir`] is dropped. What the folder holds (its summary,
/// manifest, earlier files) is then read and changed by one command at a
/// time: a second command into the folder waits for the first, saying so,
/// as if it had been started after it. Where a folder cannot be opened or
/// locked (a file system without locks; systems other than Unix), nothing
/// is locked. The lock is the machine's: on a network file system,
/// processes on other machines may not see it.
#[derive(Debug)]
struct FolderLock {
    /// The locked folder's key in [`LOCKED`], `None` if nothing was locked.
    held: Option<PathBuf>,
}

impl FolderLock {
    /// Nothing locked.
    const UNLOCKED: FolderLock = FolderLock { held: None };

    /// Locks `dir`, waiting for another process that holds it; shares the
    /// lock if this process holds it already.
    fn acquire(dir: &Path) -> FolderLock {
        let unlocked = FolderLock::UNLOCKED;
        let Ok(key) = std::fs::canonicalize(dir) else {
            return unlocked;
        };
        // Held while waiting: another thread of this process that opens the
        // same folder meanwhile must find it taken, not wait for it.
        let mut locked = LOCKED
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(shared) = locked.get_mut(&key) {
            shared.holders += 1;
            return FolderLock { held: Some(key) };
        }
        let Ok(folder) = std::fs::File::open(&key) else {
            return unlocked;
        };
        let taken = match folder.try_lock() {
            Ok(()) => true,
            Err(std::fs::TryLockError::WouldBlock) => {
                crate::progress::diagnostic(format_args!(
                    "waiting for another ispkit process writing into {}",
                    dir.display()
                ));
                folder.lock().is_ok()
            }
            Err(std::fs::TryLockError::Error(_)) => false,
        };
        if !taken {
            return unlocked;
        }
        locked.insert(
            key.clone(),
            SharedLock {
                _folder: folder,
                holders: 1,
            },
        );
        FolderLock { held: Some(key) }
    }
}

impl Drop for FolderLock {
    fn drop(&mut self) {
        let Some(key) = self.held.take() else {
            return;
        };
        let mut locked = LOCKED
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        if let Some(shared) = locked.get_mut(&key) {
            shared.holders = shared.holders.saturating_sub(1);
            if shared.holders == 0 {
                // Closing the handle releases the lock.
                locked.remove(&key);
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_process_holds_a_folder_through_two_outputs_at_once() {
        // The second output of a folder this process has locked shares the
        // lock: it neither waits for itself nor is refused.
        let dir = tempfile::tempdir().unwrap();
        let first = OutDir::open(dir.path(), "run", None, &[]).unwrap();
        let second = OutDir::open(dir.path(), "plot", None, &["a.svg".into()]).unwrap();
        drop(second);
        drop(first);
        // And the folder is free again for the next.
        let key = std::fs::canonicalize(dir.path()).unwrap();
        assert!(!LOCKED.lock().unwrap().contains_key(&key));
        drop(OutDir::open(dir.path(), "run", None, &[]).unwrap());
    }

    /// Whether another handle (as another process would) could lock `dir`
    /// now; if so, it is unlocked again at once.
    fn free_for_another_handle(dir: &Path) -> bool {
        let f = std::fs::File::open(dir).unwrap();
        match f.try_lock() {
            Ok(()) => true,
            Err(std::fs::TryLockError::WouldBlock) => false,
            Err(std::fs::TryLockError::Error(e)) => panic!("{e}"),
        }
    }

    #[test]
    #[cfg(unix)]
    fn the_folder_stays_locked_until_its_last_output_is_dropped() {
        let dir = tempfile::tempdir().unwrap();
        let first = OutDir::open(dir.path(), "run", None, &[]).unwrap();
        let second = OutDir::open(dir.path(), "plot", None, &["a.svg".into()]).unwrap();
        assert!(!free_for_another_handle(dir.path()));
        // The first to be opened is dropped first: the second still writes.
        drop(first);
        assert!(!free_for_another_handle(dir.path()));
        drop(second);
        assert!(free_for_another_handle(dir.path()));
        let key = std::fs::canonicalize(dir.path()).unwrap();
        assert!(!LOCKED.lock().unwrap().contains_key(&key));
    }
}
