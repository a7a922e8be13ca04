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
                let range = Range::of_error(min, max, inclusive);
                write!(
                    f,
                    "`{field}` = {} is outside the accepted range {range}",
                    Num(value)
                )
            }
            Error::Inconsistent { field, rule } => write!(f, "`{field}`: {rule}"),
        }
    }
}

impl core::error::Error for Error {}

impl Error {
    /// The same error naming its field as `rename` spells it (a block that
    /// builds a part under another name, such as the observer's filters).
    pub(crate) fn renamed(mut self, rename: impl FnOnce(&'static str) -> &'static str) -> Error {
        match &mut self {
            Error::NonFinite(field)
            | Error::OutOfRange { field, .. }
            | Error::Inconsistent { field, .. } => *field = rename(field),
        }
        self
    }
}

/// A number as a person reads it in a message: at most 24 characters
/// (`{}` of `f64` writes `1e300` with its 301 digits and the smallest
/// normal with 300), `f64::MAX` (the largest finite value, "no bound") as
/// `inf`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = self.0;
        if v >= f64::MAX {
            f.write_str("inf")
        } else if v <= -f64::MAX {
            f.write_str("-inf")
        } else if v != 0.0 && !(1e-4..1e16).contains(&if v < 0.0 { -v } else { v }) {
            write!(f, "{v:e}")
        } else {
            write!(f, "{v}")
        }
    }
}

/// The accepted range of a numeric setting, as data: the validation checks
/// a value with it (and words its error from it), and the scenario key
/// reference prints it. `Copy` and built in `const` context, no allocation.
///
/// An end at infinity is always open (`[0, inf)`: every finite value from
/// 0 up). An open end at 0 (`(0, 1]`, `(0, inf)`) accepts positive normal
/// numbers: the subnormals below `f64::MIN_POSITIVE` (2.2e-308) are refused
/// too, as no setting needs them and their reciprocals overflow.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// Lower end (`-inf` for none).
    pub lo: f64,
    /// Upper end (`inf` for none).
    pub hi: f64,
    /// Whether `lo` itself is refused.
    pub lo_open: bool,
    /// Whether `hi` itself is refused.
    pub hi_open: bool,
    /// Whether only whole numbers are accepted (an integer key).
    pub integer: bool,
}

impl Range {
    /// Every finite number.
    pub const FINITE: Range = Range::closed(f64::NEG_INFINITY, f64::INFINITY);
    /// `(0, inf)`: finite and greater than 0.
    pub const POSITIVE: Range = Range::open(0.0, f64::INFINITY);
    /// `[0, inf)`: finite and 0 or greater.
    pub const NON_NEGATIVE: Range = Range::closed(0.0, f64::INFINITY);
    /// `(0, 1]`: a factor such as a forgetting factor or a smoothing weight.
    pub const UNIT: Range = Range::open_closed(0.0, 1.0);

    /// `[lo, hi]` (an infinite end is open).
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range::new(lo, hi, false, false)
    }

    /// `(lo, hi)`.
    pub const fn open(lo: f64, hi: f64) -> Range {
        Range::new(lo, hi, true, true)
    }

    /// `(lo, hi]`.
    pub const fn open_closed(lo: f64, hi: f64) -> Range {
        Range::new(lo, hi, true, false)
    }

    /// Whole numbers in `[lo, hi]`.
    pub const fn integers(lo: f64, hi: f64) -> Range {
        Range {
            integer: true,
            ..Range::closed(lo, hi)
        }
    }

    const fn new(lo: f64, hi: f64, lo_open: bool, hi_open: bool) -> Range {
        Range {
            lo,
            hi,
            lo_open: lo_open || lo == f64::NEG_INFINITY,
            hi_open: hi_open || hi == f64::INFINITY,
            integer: false,
        }
    }

    /// Whether `value` is accepted (finite, within the ends, whole if
    /// [`Range::integer`], and normal above an open 0).
    #[allow(clippy::float_cmp)] // a whole number is exactly its truncation
    pub fn contains(&self, value: f64) -> bool {
        let above = if self.lo_open {
            value > self.lo && !(self.lo == 0.0 && value < f64::MIN_POSITIVE)
        } else {
            value >= self.lo
        };
        let below = if self.hi_open {
            value < self.hi
        } else {
            value <= self.hi
        };
        value.is_finite() && above && below && (!self.integer || (value as i64) as f64 == value)
    }

    /// `value` if accepted, else the error naming `field`.
    pub fn check(&self, field: &'static str, value: f64) -> Result<f64, Error> {
        if !value.is_finite() {
            return Err(Error::NonFinite(field));
        }
        accepted(field, value, self.contains(value), self.as_error_bounds())
    }

    /// The ends as [`Error::OutOfRange`] holds them: both open, or both
    /// closed with an open 0 as the smallest normal and an open infinity as
    /// the largest finite number.
    fn as_error_bounds(&self) -> (f64, f64, bool) {
        if self.lo_open == self.hi_open {
            return (self.lo, self.hi, !self.lo_open);
        }
        let lo = match (self.lo_open, self.lo) {
            (true, 0.0) => f64::MIN_POSITIVE,
            (true, lo) => lo.next_up(),
            (false, lo) => lo,
        };
        let hi = match (self.hi_open, self.hi) {
            (true, f64::INFINITY) => f64::MAX,
            (true, hi) => hi.next_down(),
            (false, hi) => hi,
        };
        (lo, hi, true)
    }

    /// The range an [`Error::OutOfRange`] states (the inverse of the
    /// bounds [`Range::check`] puts in it).
    #[allow(clippy::float_cmp)] // the smallest normal stands for an open 0, exactly
    pub fn of_error(min: f64, max: f64, inclusive: bool) -> Range {
        if !inclusive {
            return Range::open(min, max);
        }
        let (lo, lo_open) = if min == f64::MIN_POSITIVE {
            (0.0, true)
        } else {
            (min, false)
        };
        let hi = if max >= f64::MAX { f64::INFINITY } else { max };
        Range::new(lo, hi, lo_open, false)
    }
}

/// `[a, b]` closed, `(a, b)` open, as the key reference and the messages
/// write it: `(0, 1]`, `[0, inf)`.
impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}{}, {}{}",
            if self.lo_open { '(' } else { '[' },
            Num(self.lo),
            Num(self.hi),
            if self.hi_open { ')' } else { ']' }
        )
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
    in_interval(field, value, min, max, true)
}

/// Checks that `value` is finite and lies in the open interval `(min, max)`.
pub(crate) fn in_open(field: &'static str, value: f64, min: f64, max: f64) -> Result<f64, Error> {
    in_interval(field, value, min, max, false)
}

/// Checks that `value` is finite and lies between `min` and `max`, the ends
/// accepted when `inclusive`.
fn in_interval(
    field: &'static str,
    value: f64,
    min: f64,
    max: f64,
    inclusive: bool,
) -> Result<f64, Error> {
    finite(field, value)?;
    let inside = if inclusive {
        value >= min && value <= max
    } else {
        value > min && value < max
    };
    accepted(field, value, inside, (min, max, inclusive))
}

/// `value` if it lies `inside` its range, else the [`Error::OutOfRange`]
/// naming `field` with the range's `(min, max, inclusive)`.
fn accepted(
    field: &'static str,
    value: f64,
    inside: bool,
    (min, max, inclusive): (f64, f64, bool),
) -> Result<f64, Error> {
    if inside {
        Ok(value)
    } else {
        Err(Error::OutOfRange {
            field,
            value,
            min,
            max,
            inclusive,
        })
    }
}

/// The error of a count that must be at least 1 (an integer setting whose
/// largest accepted value is `max`) and is 0.
pub(crate) fn zero_count(field: &'static str, max: f64) -> Error {
    Error::OutOfRange {
        field,
        value: 0.0,
        min: 1.0,
        max,
        inclusive: true,
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, Error> {
    Range::POSITIVE.check(field, value)
}

/// Checks a sample time in seconds.
pub(crate) fn sample_time(ts: f64) -> Result<f64, Error> {
    positive("ts", ts)
}

/// Asserts that `result` is [`Error::OutOfRange`] naming `field` (tests).
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_out_of_range<T>(result: Result<T, Error>, field: &str) {
    assert_rejected(result, "out of range", field);
}

/// Asserts that `result` is [`Error::Inconsistent`] naming `field` (tests).
#[cfg(test)]
#[track_caller]
pub(crate) fn assert_inconsistent<T>(result: Result<T, Error>, field: &str) {
    assert_rejected(result, "inconsistent", field);
}

/// Asserts that `result` is an error of `kind` naming `field`; a failure
/// prints the result it got.
#[cfg(test)]
#[track_caller]
fn assert_rejected<T>(result: Result<T, Error>, kind: &str, field: &str) {
    let got = match result {
        Ok(_) => None,
        Err(Error::NonFinite(f)) => Some(("non-finite", f)),
        Err(Error::OutOfRange { field: f, .. }) => Some(("out of range", f)),
        Err(Error::Inconsistent { field: f, .. }) => Some(("inconsistent", f)),
    };
    assert_eq!(got, Some((kind, field)), "expected `{field}` {kind}");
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
            "`coulomb` = -0.5 is outside the accepted range [0, inf)"
        );
        assert!(in_open("ts", 0.0, 0.0, 1.0).is_err());
        assert!(positive("ts", 1e-3).is_ok());
    }

    #[test]
    fn ranges_read_as_a_person_writes_them() {
        extern crate std;
        use std::string::ToString;
        assert_eq!(Range::UNIT.to_string(), "(0, 1]");
        assert_eq!(Range::NON_NEGATIVE.to_string(), "[0, inf)");
        assert_eq!(Range::POSITIVE.to_string(), "(0, inf)");
        assert_eq!(Range::FINITE.to_string(), "(-inf, inf)");
        assert_eq!(Range::integers(8.0, 24.0).to_string(), "[8, 24]");
        // The messages of the forgetting factor and a gain: no 300 digits.
        let e = Range::UNIT.check("lambda", 0.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`lambda` = 0 is outside the accepted range (0, 1]"
        );
        let e = Range::NON_NEGATIVE.check("kp", -1e300).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`kp` = -1e300 is outside the accepted range [0, inf)"
        );
        assert_eq!(
            Num(f64::MIN_POSITIVE).to_string(),
            "2.2250738585072014e-308"
        );
        assert_eq!(Num(4294967.295).to_string(), "4294967.295");
        assert_eq!(Num(5e-324).to_string(), "5e-324");
    }

    #[test]
    fn each_end_accepts_or_refuses_as_written() {
        let r = Range::open_closed(0.0, 1.0);
        assert!(!r.contains(0.0) && r.contains(1.0) && !r.contains(1.0 + f64::EPSILON));
        // An open 0 takes the smallest normal, not the subnormals below it.
        assert!(r.contains(f64::MIN_POSITIVE) && !r.contains(f64::MIN_POSITIVE / 2.0));
        let c = Range::closed(0.1, 10.0);
        assert!(c.contains(0.1) && c.contains(10.0));
        assert!(!c.contains(0.1f64.next_down()) && !c.contains(10.0f64.next_up()));
        let o = Range::open(-90.0, 90.0);
        assert!(!o.contains(-90.0) && !o.contains(90.0) && o.contains(89.999));
        assert!(!Range::NON_NEGATIVE.contains(f64::INFINITY));
        assert!(Range::NON_NEGATIVE.contains(f64::MAX));
        assert!(!Range::FINITE.contains(f64::NAN));
        let i = Range::integers(1.0, 128.0);
        assert!(i.contains(1.0) && i.contains(128.0) && !i.contains(1.5) && !i.contains(129.0));
        // The bounds an error holds state the same range.
        for r in [r, c, o, Range::NON_NEGATIVE, Range::POSITIVE, Range::UNIT] {
            let (min, max, inclusive) = r.as_error_bounds();
            let back = Range::of_error(min, max, inclusive);
            assert_eq!(
                (back.lo, back.hi, back.lo_open, back.hi_open),
                (r.lo, r.hi, r.lo_open, r.hi_open)
            );
        }
    }
}
