//! Mapping of failures to exit codes and messages, and the writes to
//! standard output that report their failure instead of panicking.

use std::io::Write as _;
use std::process::ExitCode;

/// The exit code when standard output is closed before all was written (the
/// reader of a pipe ended, as `head` does): 128 + SIGPIPE, which is what a
/// shell reports for `cat` or `seq` in the same place, so that a pipeline
/// under `set -o pipefail` still knows the output was cut short. Nothing is
/// printed: the reader asked for no more.
pub const CLOSED_PIPE: u8 = 141;

/// The exit code when a simulation diverged (its plant state became NaN or
/// infinite): the run went to its end and wrote its outputs, but some of
/// its numbers are not numbers.
pub const DIVERGED: u8 = 3;

/// Experiments whose plant state became non-finite: exit code
/// [`DIVERGED`]. The message names each, with the time and the state.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Diverged(pub String);

/// Writing to standard output failed (a full disk, a closed pipe).
#[derive(Debug, thiserror::Error)]
#[error("writing to standard output: {0}")]
pub struct OutputError(pub std::io::Error);

/// Writes `args` to standard output and flushes it, returning the failure
/// instead of panicking as `print!` does. Use through [`outln!`](crate::outln)
/// and [`out!`](crate::out).
pub fn print(args: std::fmt::Arguments<'_>) -> Result<(), OutputError> {
    let mut stdout = std::io::stdout().lock();
    stdout
        .write_fmt(args)
        .and_then(|()| stdout.flush())
        .map_err(OutputError)
}

/// Runs `write` on standard output and flushes it, the failure as an
/// [`OutputError`] (for writers such as a CSV table's).
pub fn write_stdout(
    write: impl FnOnce(&mut std::io::StdoutLock<'static>) -> std::io::Result<()>,
) -> Result<(), OutputError> {
    let mut stdout = std::io::stdout().lock();
    write(&mut stdout)
        .and_then(|()| stdout.flush())
        .map_err(OutputError)
}

/// `println!` that returns a [`OutputError`] instead of panicking.
#[macro_export]
macro_rules! outln {
    ($($arg:tt)*) => {
        $crate::exit::print(format_args!("{}\n", format_args!($($arg)*)))
    };
}

/// `print!` that returns a [`OutputError`] instead of panicking.
#[macro_export]
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::exit::print(format_args!($($arg)*))
    };
}

/// A failure caused by what the user gave us (a file, a flag, a value):
/// exit code 2. Everything else that fails is a failed run: exit code 1.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct BadInput(pub String);

impl BadInput {
    /// Wraps any displayable cause.
    pub fn new(cause: impl std::fmt::Display) -> Self {
        BadInput(cause.to_string())
    }
}

/// The lines printed for `e`: `error: ...`, then each cause that the
/// lines before do not already say (an I/O error is often in its wrapper's
/// message already: `nothere.csv: No such file or directory (os error 2)`
/// is said once, not again as its cause).
fn message_lines(e: &anyhow::Error) -> Vec<String> {
    let mut said = e.to_string();
    let mut lines = vec![format!("error: {said}")];
    for cause in e.chain().skip(1) {
        let text = cause.to_string();
        if said.contains(&text) {
            continue;
        }
        lines.push(format!("  caused by: {text}"));
        said.push('\n');
        said.push_str(&text);
    }
    lines
}

/// Prints the error chain and chooses the exit code.
pub fn finish(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let closed_pipe = e.chain().any(|c| {
                c.downcast_ref::<OutputError>()
                    .is_some_and(|o| o.0.kind() == std::io::ErrorKind::BrokenPipe)
            });
            if closed_pipe {
                return ExitCode::from(CLOSED_PIPE);
            }
            let diverged = e.chain().any(|c| c.is::<Diverged>());
            let bad_input = e.chain().any(|c| {
                c.is::<BadInput>()
                    || c.is::<ispkit_sim::TableError>()
                    || c.is::<ispkit_core::Error>()
                    || c.is::<ispkit_sim::SimError>()
                    || c.downcast_ref::<ispkit_paper::PaperError>()
                        .is_some_and(ispkit_paper::PaperError::is_bad_input)
            });
            // Standard error may be closed too: there is then nowhere to
            // say so, and the exit code still tells.
            let mut stderr = std::io::stderr().lock();
            for line in message_lines(&e) {
                let _ = writeln!(stderr, "{line}");
            }
            ExitCode::from(if diverged {
                DIVERGED
            } else if bad_input {
                2
            } else {
                1
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cause_is_said_once() {
        let io = || std::io::Error::from(std::io::ErrorKind::NotFound);
        let table = ispkit_sim::TableError::Io {
            file: "nothere.csv".into(),
            source: io(),
        };
        let lines = message_lines(&anyhow::Error::from(table));
        assert_eq!(lines, [format!("error: nothere.csv: {}", io())]);
        // A cause that adds something is still printed.
        let e = anyhow::Error::from(io()).context("reading x.toml");
        assert_eq!(
            message_lines(&e),
            [
                "error: reading x.toml".to_owned(),
                format!("  caused by: {}", io())
            ]
        );
    }
}
