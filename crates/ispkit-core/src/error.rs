//! The one error type of the core: returned by every `try_build`, never by `update`.

use core::fmt;

/// Why a set of parameters was rejected.
///
/// Every variant names the offending field (as it is spelled in the `*Params`
/// struct and in scenario files), so a message can point the user at it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Error {
    /// The field is NaN or infinite.
    NonFinite(&'static str),
    /// The field lies outside its accepted range.
    OutOfRange {
        /// The field's name.
        field: &'static str,
        /// The rejected value.
        value: f64,
        /// Smallest accepted value.
        min: f64,
        /// Largest accepted value.
        max: f64,
        /// Whether `min` and `max` themselves are accepted.
        inclusive: bool,
    },
    /// Two fields contradict each other (for example a lower bound above an upper bound).
    Inconsistent {
        /// The field that was checked last.
        field: &'static str,
        /// What the fields must satisfy.
        rule: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NonFinite(field) => write!(f, "`{field}` must be a finite number"),
            Error::OutOfRange {
                field,
                value,
                min,
                max,
                inclusive,
            } => {
                let (l, r) = if inclusive { ('[', ']') } else { ('(', ')') };
                let (min, max) = (Bound(min), Bound(max));
                write!(
                    f,
                    "`{field}` = {value} is outside the accepted range {l}{min}, {max}{r}"
                )
            }
            Error::Inconsistent { field, rule } => write!(f, "`{field}`: {rule}"),
        }
    }
}

impl core::error::Error for Error {}

/// A range's end in a message: `f64::MAX` (the largest finite value, "no
/// bound") reads as `inf` instead of its 309 digits.
struct Bound(f64);

impl fmt::Display for Bound {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0 >= f64::MAX {
            f.write_str("inf")
        } else if self.0 <= -f64::MAX {
            f.write_str("-inf")
        } else {
            write!(f, "{}", self.0)
        }
    }
}

/// Checks that `value` is finite.
pub(crate) fn finite(field: &'static str, value: f64) -> Result<f64, Error> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite(field))
    }
}

/// Checks that `value` is finite and lies in the closed interval `[min, max]`.
pub(crate) fn in_closed(field: &'static str, value: f64, min: f64, max: f64) -> Result<f64, Error> {
    finite(field, value)?;
    if value >= min && value <= max {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            field,
            value,
            min,
            max,
            inclusive: true,
        })
    }
}

/// Checks that `value` is finite and lies in the open interval `(min, max)`.
pub(crate) fn in_open(field: &'static str, value: f64, min: f64, max: f64) -> Result<f64, Error> {
    finite(field, value)?;
    if value > min && value < max {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            field,
            value,
            min,
            max,
            inclusive: false,
        })
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, Error> {
    in_open(field, value, 0.0, f64::INFINITY)
}

/// Checks that `value` is finite and not negative.
pub(crate) fn non_negative(field: &'static str, value: f64) -> Result<f64, Error> {
    in_closed(field, value, 0.0, f64::MAX)
}

/// Checks a sample time in seconds.
pub(crate) fn sample_time(ts: f64) -> Result<f64, Error> {
    positive("ts", ts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_field_and_range() {
        extern crate std;
        use std::string::ToString;
        let e = in_closed("lambda", 1.5, 0.9, 0.999).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`lambda` = 1.5 is outside the accepted range [0.9, 0.999]"
        );
        assert_eq!(
            finite("kp", f64::NAN).unwrap_err().to_string(),
            "`kp` must be a finite number"
        );
        assert_eq!(
            in_closed("coulomb", -0.5, 0.0, f64::MAX)
                .unwrap_err()
                .to_string(),
            "`coulomb` = -0.5 is outside the accepted range [0, inf]"
        );
        assert!(in_open("ts", 0.0, 0.0, 1.0).is_err());
        assert!(positive("ts", 1e-3).is_ok());
    }
}
