//! Errors of the simulator: invalid settings (with the scenario key path) and
//! unreadable data files.

use std::fmt::Display;

use ispkit_core::Range;
use ispkit_core::error::Num;

use crate::table::TableError;

/// Why a simulation could not be set up or run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A setting is invalid; `key` is its path in the scenario, e.g.
    /// `platform.friction.pos_left.coulomb`.
    #[error("`{key}`: {message}")]
    Invalid {
        /// Dotted path of the offending key.
        key: String,
        /// What is wrong and what is accepted.
        message: String,
    },
    /// A scenario or model file is not valid TOML for its schema (the message
    /// names the line, column and key).
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: std::path::PathBuf,
        /// What the parser reported.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{file}: {source}")]
    Io {
        /// The file.
        file: std::path::PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A data file (recorded profile, log) could not be read.
    #[error(transparent)]
    Table(#[from] TableError),
}

impl SimError {
    /// An invalid setting at `key`.
    pub fn invalid(key: impl Into<String>, message: impl Display) -> Self {
        SimError::Invalid {
            key: key.into(),
            message: message.to_string(),
        }
    }

    /// A core block's validation error, placed under the scenario path `prefix`
    /// (the core error names the field inside the block).
    pub fn core(prefix: &str, e: ispkit_core::Error) -> Self {
        let field = match e {
            ispkit_core::Error::NonFinite(f) => f,
            ispkit_core::Error::OutOfRange { field, .. } => field,
            ispkit_core::Error::Inconsistent { field, .. } => field,
        };
        let key = if prefix.is_empty() {
            field.to_owned()
        } else {
            format!("{prefix}.{field}")
        };
        SimError::Invalid {
            key,
            message: e.to_string(),
        }
    }
}

/// `value` if `range` accepts it, else the error at `key`, worded from the
/// range: `must be a finite number, got NaN`, `-1 must be a finite number
/// greater than 0`, `-1 must be a finite number, 0 or greater`, or `1.5 is
/// outside the accepted range [0, 1]`.
pub fn check(key: &str, value: f64, range: Range) -> Result<f64, SimError> {
    if range.contains(value) {
        return Ok(value);
    }
    let v = Num(value);
    let message = if range == Range::FINITE {
        format!("must be a finite number, got {v}")
    } else if range == Range::POSITIVE {
        format!("{v} must be a finite number greater than 0")
    } else if range == Range::NON_NEGATIVE {
        format!("{v} must be a finite number, 0 or greater")
    } else {
        format!("{v} is outside the accepted range {range}")
    };
    Err(SimError::invalid(key, message))
}

/// `Err(SimError::invalid(key, ...))` unless `value` is finite.
pub fn finite(key: &str, value: f64) -> Result<f64, SimError> {
    check(key, value, Range::FINITE)
}

/// `Err` unless `value` is finite and in `[min, max]`.
pub fn in_range(key: &str, value: f64, min: f64, max: f64) -> Result<f64, SimError> {
    check(key, value, Range::closed(min, max))
}

/// `Err` unless `value` is finite and in `(min, max]`.
pub fn in_half_open_range(key: &str, value: f64, min: f64, max: f64) -> Result<f64, SimError> {
    check(key, value, Range::open_closed(min, max))
}

/// `Err` unless `value` is finite and strictly positive (a normal number).
pub fn positive(key: &str, value: f64) -> Result<f64, SimError> {
    check(key, value, Range::POSITIVE)
}

/// `Err` unless `value` is finite and not negative.
pub fn non_negative(key: &str, value: f64) -> Result<f64, SimError> {
    check(key, value, Range::NON_NEGATIVE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn core_errors_get_the_scenario_path() {
        let e = SimError::core("controller.pi", ispkit_core::Error::NonFinite("kp"));
        assert_eq!(
            e.to_string(),
            "`controller.pi.kp`: `kp` must be a finite number"
        );
        assert!(in_range("a", 2.0, 0.0, 1.0).is_err());
        assert!(positive("b", 0.0).is_err());
        assert!(non_negative("c", 0.0).is_ok());
        // A huge or tiny value reads in a few characters.
        assert_eq!(
            in_range("d", -1e300, 0.0, 1.0).unwrap_err().to_string(),
            "`d`: -1e300 is outside the accepted range [0, 1]"
        );
        assert_eq!(
            check("e", 0.0, Range::UNIT).unwrap_err().to_string(),
            "`e`: 0 is outside the accepted range (0, 1]"
        );
    }
}
