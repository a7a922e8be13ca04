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
    /// The time column does not increase.
    #[error(
        "`{signal}`, sample {index}: time {value} does not increase past the previous {previous}"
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
        "`{signal}`, sample {index}: step {step} s differs from the period {ts} s by more than 1 %"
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
    #[error("bounds of `{name}`: [{lower}, {upper}] is not a finite interval with lower < upper")]
    InvalidBounds {
        /// The parameter.
        name: String,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// A start point is outside its bounds.
    #[error("start value of `{name}` = {value} is outside its bounds [{lower}, {upper}]")]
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
            ts,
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
    for (i, w) in t.windows(2).enumerate() {
        let step = w[1] - w[0];
        if (step - ts).abs() > 0.01 * ts {
            return Err(IdentError::IrregularSampling {
                signal: signal.to_owned(),
                index: i + 1,
                step,
                ts,
            });
        }
    }
    Ok(ts)
}
