//! What the program says on standard error: progress bars for work longer
//! than a second (drawn on a terminal only), status lines (`wrote FILE`,
//! silenced by `--quiet`) and the account of what is being done (`-v`:
//! files read, settings, timings).

use std::io::IsTerminal;
use std::sync::atomic::{AtomicU8, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

/// 0: `--quiet`, 1: normal, 2 and more: `-v`.
static LEVEL: AtomicU8 = AtomicU8::new(1);

/// Sets the verbosity from the global flags; `--quiet` wins over `-v`.
pub fn set_verbosity(quiet: bool, verbose: u8) {
    let level = if quiet { 0 } else { 1 + verbose.min(1) };
    LEVEL.store(level, Ordering::Relaxed);
}

/// Whether `--quiet` was given.
pub fn quiet() -> bool {
    LEVEL.load(Ordering::Relaxed) == 0
}

/// Whether `-v` was given.
pub fn verbose() -> bool {
    LEVEL.load(Ordering::Relaxed) >= 2
}

/// Writes a line to standard error. A diagnostic that cannot be written (a
/// closed or full standard error) is dropped rather than ending the run.
pub fn diagnostic(args: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    let _ = writeln!(std::io::stderr().lock(), "{args}");
}

/// A line on standard error with `-v` only.
#[macro_export]
macro_rules! verbose {
    ($($arg:tt)*) => {
        if $crate::progress::verbose() {
            $crate::progress::diagnostic(format_args!($($arg)*));
        }
    };
}

/// A status line on standard error (such as `wrote FILE`), unless `--quiet`.
#[macro_export]
macro_rules! status {
    ($($arg:tt)*) => {
        if !$crate::progress::quiet() {
            $crate::progress::diagnostic(format_args!($($arg)*));
        }
    };
}

/// A progress bar over `len` items, hidden unless stderr is a terminal, and
/// hidden with `--quiet` or when `hidden` is set (for example with `--json`).
pub fn bar(len: u64, what: &str, hidden: bool) -> ProgressBar {
    if hidden || quiet() || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    if let Ok(style) =
        ProgressStyle::with_template("{msg:>12} [{bar:40}] {pos}/{len} ({elapsed}, eta {eta})")
    {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}
