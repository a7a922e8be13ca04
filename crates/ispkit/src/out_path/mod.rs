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
mod atomic;
mod checks;
mod out_dir;

pub use atomic::{AtomicFile, WriteError, write_by_path, write_model, write_whole, write_with};
pub use checks::{
    check_dir, check_file, check_single, not_the_input, write_single, write_single_by_path,
};
pub use out_dir::{OutDir, Summary, experiment_csv};

/// The name of the manifest of a folder ispkit writes into.
pub const MANIFEST: &str = ".ispkit-outputs";
