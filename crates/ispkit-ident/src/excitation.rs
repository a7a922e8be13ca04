//! What a record must hold to identify a model, checked by every fit before
//! it fits: enough samples for the parameters (and for the segments or the
//! decimation of the method), an input that varies, an output that varies,
//! values whose squares do not overflow, and, for the linear-in-parameters
//! models, regressors that are not (nearly) proportional.
//!
//! Each refusal says what is missing, in [`IdentError::Unidentifiable`] or
//! [`IdentError::TooFewSamples`] (or [`IdentError::TooLarge`]), so that
//! `ispkit identify` exits 2 (bad input) instead of writing a model with
//! zero-width intervals, an RMSE of 0 or bounds of 1e300.

use crate::error::{IdentError, Num};

/// A signal is constant when its spread (largest minus smallest sample) is
/// at most this fraction of its largest magnitude (0 for an all-zero one).
pub const CONSTANT_SPREAD: f64 = 1e-12;

/// The largest condition number of the column-scaled regressor matrix of a
/// linear-in-parameters fit: above it, the input does not excite the
/// model's parameters independently.
pub const MAX_CONDITION: f64 = 1e10;

/// The role of a signal in a fit, for the messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The input that excites the model.
    Input,
    /// The response the model is fitted to.
    Output,
}

/// Checks that the record has at least `needed` samples for `what`.
///
/// # Errors
///
/// [`IdentError::TooFewSamples`] naming `what`.
pub fn check_length(what: &str, found: usize, needed: usize) -> Result<(), IdentError> {
    if found >= needed {
        Ok(())
    } else {
        Err(IdentError::TooFewSamples {
            what: what.to_owned(),
            found,
            needed,
        })
    }
}

/// Checks that the squares of `x` (and their sum) are finite, so that the
/// fit's norms do not overflow.
///
/// # Errors
///
/// [`IdentError::TooLarge`] naming the signal and its largest sample.
pub fn check_magnitude(signal: &str, x: &[f64]) -> Result<(), IdentError> {
    // NaN is left to the finiteness checks.
    if !x.iter().map(|v| v * v).sum::<f64>().is_infinite() {
        return Ok(());
    }
    let (index, value) = x
        .iter()
        .copied()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .unwrap_or((0, f64::NAN));
    Err(IdentError::TooLarge {
        signal: signal.to_owned(),
        index,
        row: index + 2,
        value,
    })
}

/// Checks that `x` varies: not all zero, not constant (see
/// [`CONSTANT_SPREAD`]), and without overflowing squares.
///
/// # Errors
///
/// [`IdentError::Unidentifiable`] saying which signal is constant and why
/// that does not identify the model; [`IdentError::TooLarge`].
pub fn check_varies(signal: &str, role: Role, x: &[f64]) -> Result<(), IdentError> {
    check_magnitude(signal, x)?;
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(*v), hi.max(*v))
        });
    let peak = lo.abs().max(hi.abs());
    if x.is_empty() || hi - lo > CONSTANT_SPREAD * peak {
        return Ok(());
    }
    let level = if peak == 0.0 {
        "every sample is 0".to_owned()
    } else {
        format!("every sample is {}", Num(lo))
    };
    let what = match role {
        Role::Input => {
            "it does not excite the model: record with an input that varies (a multisine, a chirp, a PRBS)"
        }
        Role::Output => {
            "the record shows no response to fit: check the column, or excite the axis so that it moves"
        }
    };
    let role = match role {
        Role::Input => "input",
        Role::Output => "output",
    };
    Err(IdentError::unidentifiable(format!(
        "the {role} `{signal}` is constant ({level}): {what}"
    )))
}

/// The condition number of the matrix of `columns`, each scaled to unit
/// norm (`1` for orthogonal columns, infinite for dependent ones), from
/// the eigenvalues of the 2 × 2 Gram matrix; for two columns only.
fn condition_of_two(a: &[f64], b: &[f64]) -> f64 {
    let na2 = a.iter().map(|v| v * v).sum::<f64>();
    let (na, nb) = (na2.sqrt(), b.iter().map(|v| v * v).sum::<f64>().sqrt());
    if na == 0.0 || nb == 0.0 {
        return f64::INFINITY;
    }
    let dot = a.iter().zip(b).map(|(p, q)| p * q).sum::<f64>();
    let c = (dot / (na * nb)).abs().min(1.0);
    // The sine of the angle from what is left of `b` off `a` (accurate
    // where `1 - c` has rounded away).
    let f = dot / na2;
    let s = (a
        .iter()
        .zip(b)
        .map(|(p, q)| (q - f * p).powi(2))
        .sum::<f64>()
        .sqrt()
        / nb)
        .min(1.0);
    // Eigenvalues of [[1, c], [c, 1]]: 1 ± c; the condition of the matrix
    // is the square root of the Gram matrix's, sqrt((1 + c) / (1 - c)) =
    // (1 + c) / s since 1 - c = s² / (1 + c).
    if s == 0.0 {
        f64::INFINITY
    } else {
        (1.0 + c) / s
    }
}

/// Checks a record of the first-order model `y(k) = a y(k-1) + b u(k-1)`:
/// at least `needed` samples, `u` and `y` varying, and the regressors
/// `y(k-1)`, `u(k-1)` not nearly proportional (the input persistently
/// exciting of the model's order: the regressor matrix of full rank,
/// condition number at most [`MAX_CONDITION`]).
///
/// # Errors
///
/// What is missing, as for [`check_length`] and [`check_varies`];
/// [`IdentError::Unidentifiable`] for proportional regressors.
pub fn check_first_order(
    (y_name, y): (&str, &[f64]),
    (u_name, u): (&str, &[f64]),
    needed: usize,
) -> Result<(), IdentError> {
    check_length("first-order record", y.len(), needed)?;
    check_varies(u_name, Role::Input, u)?;
    check_varies(y_name, Role::Output, y)?;
    let n = y.len().min(u.len());
    let m = n.saturating_sub(1);
    let cond = condition_of_two(&y[..m], &u[..m]);
    if cond > MAX_CONDITION {
        return Err(IdentError::unidentifiable(format!(
            "the regressors {y_name}(k-1) and {u_name}(k-1) are nearly proportional (condition number {}, at most {} accepted): the input does not excite the model's two parameters independently; record with an input that varies independently of the output (a multisine, a PRBS)",
            Num(cond),
            Num(MAX_CONDITION)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_or_zero_signal_is_refused_with_its_level() {
        let e = check_varies("u", Role::Input, &[0.0; 5]).unwrap_err();
        assert!(
            e.to_string()
                .contains("the input `u` is constant (every sample is 0)"),
            "{e}"
        );
        let e = check_varies("w", Role::Output, &[2.5; 5]).unwrap_err();
        assert!(
            e.to_string()
                .contains("the output `w` is constant (every sample is 2.5)"),
            "{e}"
        );
        // A spread of 5e-13 of the level is constant; 1e-11 is not.
        let x = [1.0, 1.0 + 5e-13];
        assert!(check_varies("u", Role::Input, &x).is_err());
        let x = [1.0, 1.0 + 1e-11];
        assert!(check_varies("u", Role::Input, &x).is_ok());
    }

    #[test]
    fn a_huge_sample_is_named_with_a_readable_number() {
        let e = check_varies("u", Role::Input, &[0.0, 1.0, 1e308, 2.0]).unwrap_err();
        assert!(
            matches!(
                e,
                IdentError::TooLarge {
                    index: 2,
                    row: 4,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("1e308"), "{e}");
        assert!(e.to_string().len() < 200, "{e}");
    }

    #[test]
    fn the_condition_of_two_columns_is_the_closed_form() {
        // Orthogonal unit columns: 1.
        let k = condition_of_two(&[1.0, 0.0], &[0.0, 3.0]);
        assert!((k - 1.0).abs() < 1e-15, "{k}");
        // Columns at 60 degrees: c = 1/2, sqrt(3).
        let k = condition_of_two(&[1.0, 0.0], &[0.5, 0.75f64.sqrt()]);
        assert!((k - 3f64.sqrt()).abs() < 1e-12, "{k}");
        // Proportional: infinite.
        assert!(condition_of_two(&[1.0, 2.0], &[2.0, 4.0]).is_infinite());
    }

    #[test]
    fn first_order_records_are_checked_for_length_excitation_and_rank() {
        let u: Vec<f64> = (0..50).map(|k| (0.3 * k as f64).sin()).collect();
        let mut y = vec![0.0; 50];
        for k in 1..50 {
            y[k] = 0.9 * y[k - 1] + 0.5 * u[k - 1];
        }
        assert!(check_first_order(("w2", &y), ("u", &u), 3).is_ok());
        let e = check_first_order(("w2", &y[..2]), ("u", &u[..2]), 3).unwrap_err();
        assert!(
            matches!(
                e,
                IdentError::TooFewSamples {
                    found: 2,
                    needed: 3,
                    ..
                }
            ),
            "{e}"
        );
        let e = check_first_order(("w2", &y), ("u", &[1.0; 50]), 3).unwrap_err();
        assert!(e.to_string().contains("input `u` is constant"), "{e}");
        // y(k) = 2 u(k): the regressors y(k-1), u(k-1) are proportional.
        let y2: Vec<f64> = u.iter().map(|v| 2.0 * v).collect();
        let e = check_first_order(("w2", &y2), ("u", &u), 3).unwrap_err();
        assert!(e.to_string().contains("nearly proportional"), "{e}");
    }
}
