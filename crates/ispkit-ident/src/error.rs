//! Why an identification could not be done: bad data (where, and what is
//! wrong with it), unidentifiable data, invalid settings.

use std::fmt;

/// Why an identification could not be set up or run.
///
/// Data errors name the signal and the sample (0-based index into the
/// signal, which is row `index + 2` of a CSV file with one header line).
#[derive(Debug, thiserror::Error)]
pub enum IdentError {
    /// Two signals that must be sampled together have different lengths.
    #[error(
        "`{first}` has {first_len} samples but `{second}` has {second_len}; they must be sampled together"
    )]
    LengthMismatch {
        /// The first signal.
        first: String,
        /// Its length.
        first_len: usize,
        /// The second signal.
        second: String,
        /// Its length.
        second_len: usize,
    },
    /// Too few samples (or too few in one class of a split) for the fit.
    #[error("{what}: {found} samples, but at least {needed} are needed")]
    TooFewSamples {
        /// What was counted, e.g. `samples moving in the negative direction`.
        what: String,
        /// How many there are.
        found: usize,
        /// How many the fit needs.
        needed: usize,
    },
    /// A sample is NaN or infinite.
    #[error(
        "`{signal}`, sample {index} (row {row} of a CSV with a header): {value} is not a finite number"
    )]
    NonFinite {
        /// The signal.
        signal: String,
        /// 0-based sample index.
        index: usize,
        /// `index + 2`, the line in a CSV file with one header line.
        row: usize,
        /// The value found.
        value: f64,
    },
    /// A sample is so large that the fit's sums of squares overflow.
    #[error(
        "`{signal}`, sample {index} (row {row} of a CSV with a header): {} is too large for the fit (its square overflows); rescale the column", Num(*.value)
    )]
    TooLarge {
        /// The signal.
        signal: String,
        /// 0-based sample index.
        index: usize,
        /// `index + 2`, the line in a CSV file with one header line.
        row: usize,
        /// The value found.
        value: f64,
    },
    /// The time column does not increase.
    #[error(
        "`{signal}`, sample {index}: time {} does not increase past the previous {}", Num(*.value), Num(*.previous)
    )]
    NonMonotonicTime {
        /// The time signal.
        signal: String,
        /// 0-based sample index.
        index: usize,
        /// The previous time, s.
        previous: f64,
        /// This time, s.
        value: f64,
    },
    /// The time column is not sampled at a constant period.
    #[error(
        "`{signal}`, sample {index}: step {} s differs from the period {} s by more than 1 %", Num(*.step), Num(*.ts)
    )]
    IrregularSampling {
        /// The time signal.
        signal: String,
        /// 0-based sample index.
        index: usize,
        /// The step found, s.
        step: f64,
        /// The period, s.
        ts: f64,
    },
    /// The data do not determine the parameters (for example motion in one
    /// direction only for a +/- fit, or a constant input).
    #[error("unidentifiable: {reason}")]
    Unidentifiable {
        /// What is missing from the data.
        reason: String,
    },
    /// A setting is invalid.
    #[error("setting `{name}` = {value}: {rule}")]
    InvalidSetting {
        /// The setting.
        name: String,
        /// Its value, as written.
        value: String,
        /// What is accepted.
        rule: String,
    },
    /// A parameter's bounds are not a finite interval with `lower < upper`.
    #[error(
        "bounds of `{name}`: [{}, {}] is not a finite interval with lower < upper",
        Num(*.lower),
        Num(*.upper)
    )]
    InvalidBounds {
        /// The parameter.
        name: String,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A start point is outside its bounds.
    #[error(
        "start value of `{name}` = {} is outside its bounds [{}, {}]",
        Num(*.value),
        Num(*.lower),
        Num(*.upper)
    )]
    OutOfBounds {
        /// The parameter.
        name: String,
        /// The value.
        value: f64,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The cost (or a residual) is not finite where it must be.
    #[error("the objective is not finite at the {at}")]
    NonFiniteCost {
        /// Where, e.g. `start point`.
        at: String,
    },
    /// A linear system is singular: the columns named are (nearly) dependent.
    #[error("least squares: the regressors are linearly dependent ({what})")]
    Singular {
        /// Which problem, and which regressors if known.
        what: String,
    },
    /// A model's settings were rejected by `ispkit-core`.
    #[error("model settings: {0}")]
    Model(#[from] ispkit_core::Error),
    /// A data file could not be read.
    #[error(transparent)]
    Table(#[from] ispkit_data::TableError),
}

impl IdentError {
    /// An [`IdentError::InvalidSetting`].
    pub fn setting(
        name: impl Into<String>,
        value: impl fmt::Display,
        rule: impl Into<String>,
    ) -> Self {
        IdentError::InvalidSetting {
            name: name.into(),
            value: value.to_string(),
            rule: rule.into(),
        }
    }

    /// An [`IdentError::Unidentifiable`].
    pub fn unidentifiable(reason: impl Into<String>) -> Self {
        IdentError::Unidentifiable {
            reason: reason.into(),
        }
    }
}

/// A number as a message shows it: as Rust prints it between 1e-4 and
/// 1e15 in magnitude (and 0), in the shortest exponent form (`1e-300`,
/// `2.5e20`) outside, never with hundreds of digits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = self.0.abs();
        if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
            write!(f, "{}", self.0)
        } else {
            write!(f, "{:e}", self.0)
        }
    }
}

/// Checks that every sample of `x` is finite.
pub(crate) fn check_finite(signal: &str, x: &[f64]) -> Result<(), IdentError> {
    match x.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(IdentError::NonFinite {
            signal: signal.to_owned(),
            index,
            row: index + 2,
            value: x[index],
        }),
    }
}

/// Checks that `b` has as many samples as `a`.
pub(crate) fn check_same_length(a: (&str, &[f64]), b: (&str, &[f64])) -> Result<(), IdentError> {
    if a.1.len() == b.1.len() {
        Ok(())
    } else {
        Err(IdentError::LengthMismatch {
            first: a.0.to_owned(),
            first_len: a.1.len(),
            second: b.0.to_owned(),
            second_len: b.1.len(),
        })
    }
}

/// Checks a sampling period.
pub(crate) fn check_ts(ts: f64) -> Result<f64, IdentError> {
    if ts.is_finite() && ts > 0.0 {
        Ok(ts)
    } else {
        Err(IdentError::setting(
            "ts",
            Num(ts),
            "the sample time must be a positive number of seconds",
        ))
    }
}

/// Checks a time column: finite, increasing, sampled at a constant period
/// (each step within 1 % of the mean step). Returns the mean period, s.
pub fn sample_time_of(signal: &str, t: &[f64]) -> Result<f64, IdentError> {
    check_finite(signal, t)?;
    if t.len() < 2 {
        return Err(IdentError::TooFewSamples {
            what: format!("time column `{signal}`"),
            found: t.len(),
            needed: 2,
        });
    }
    for (i, w) in t.windows(2).enumerate() {
        if w[1] <= w[0] {
            return Err(IdentError::NonMonotonicTime {
                signal: signal.to_owned(),
                index: i + 1,
                previous: w[0],
                value: w[1],
            });
        }
    }
    let n = t.len();
    let ts = (t[n - 1] - t[0]) / (n - 1) as f64;
    let off = |ts: f64| {
        t.windows(2)
            .map(|w| w[1] - w[0])
            .enumerate()
            .find(|(_, step)| (step - ts).abs() > 0.01 * ts)
    };
    let Some(first) = off(ts) else {
        return Ok(ts);
    };
    // One gap moves the mean step off every regular one: the step that is
    // wrong is the one that differs from the typical (median) step.
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let median = steps[steps.len() / 2];
    let ((i, step), ts) = match off(median) {
        Some(culprit) => (culprit, median),
        None => (first, ts),
    };
    Err(IdentError::IrregularSampling {
        signal: signal.to_owned(),
        index: i + 1,
        step,
        ts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_gap_in_the_time_column_is_reported_where_it_is() {
        // 1 ms steps, with one 5 ms step from sample 2999 to 3000.
        let t: Vec<f64> = (0..6000)
            .map(|k| k as f64 * 1e-3 + if k >= 3000 { 4e-3 } else { 0.0 })
            .collect();
        let e = sample_time_of("t", &t).unwrap_err();
        match &e {
            IdentError::IrregularSampling {
                index, step, ts, ..
            } => {
                assert_eq!(*index, 3000, "{e}");
                assert!((step - 5e-3).abs() < 1e-12, "{e}");
                assert!((ts - 1e-3).abs() < 1e-12, "{e}");
            }
            other => panic!("{other}"),
        }
        // A regular column gives its mean step, as before.
        let t: Vec<f64> = (0..100).map(|k| k as f64 * 0.5).collect();
        assert_eq!(sample_time_of("t", &t).unwrap().to_bits(), 0.5f64.to_bits());
    }

    #[test]
    fn numbers_in_messages_are_short() {
        assert_eq!(Num(0.001).to_string(), "0.001");
        assert_eq!(Num(0.0).to_string(), "0");
        assert_eq!(Num(-2.5).to_string(), "-2.5");
        assert_eq!(Num(1e-300).to_string(), "1e-300");
        assert_eq!(Num(f64::MAX).to_string(), "1.7976931348623157e308");
        let e = IdentError::InvalidBounds {
            name: "inertia".into(),
            lower: 4.5e-304,
            upper: f64::INFINITY,
        };
        assert_eq!(
            e.to_string(),
            "bounds of `inertia`: [4.5e-304, inf] is not a finite interval with lower < upper"
        );
    }
}
