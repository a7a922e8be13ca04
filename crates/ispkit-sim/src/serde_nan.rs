//! Writing and reading back `f64` fields that may be NaN or infinite.
//!
//! A run on a still carrier has no isolation (Eq. (1) divides by the
//! turbulence), and its summary holds NaN there; a zero mean of `s0` makes
//! its normalized standard deviation infinite. JSON has neither: NaN is
//! written as `null`, and the infinities as the strings `"inf"` and `"-inf"`
//! (which `serde_json` would otherwise also write as `null`, losing the
//! sign). Fields that can be non-finite use
//! `#[serde(with = "crate::serde_nan")]`, so that every summary `ispkit run`
//! writes is read back by `report` and `merge`, finite values bit for bit.

use serde::{Deserialize, Deserializer, Serializer};

/// Writes `x`: a number when finite, `null` for NaN, `"inf"` or `"-inf"`.
///
/// # Errors
///
/// Those of the serializer.
// serde's `serialize_with` passes the field by reference.
#[allow(clippy::trivially_copy_pass_by_ref)]
pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
    if x.is_nan() {
        s.serialize_none()
    } else if *x == f64::INFINITY {
        s.serialize_str("inf")
    } else if *x == f64::NEG_INFINITY {
        s.serialize_str("-inf")
    } else {
        s.serialize_f64(*x)
    }
}

/// What a field may hold on disk.
#[derive(Deserialize)]
#[serde(untagged)]
enum Stored {
    Number(f64),
    Text(String),
}

/// Reads a number, `null` (NaN), or one of `"inf"`, `"+inf"`, `"-inf"`,
/// `"NaN"` (any case; `"infinity"` too).
///
/// # Errors
///
/// Anything else, naming what was found.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    match Option::<Stored>::deserialize(d)? {
        None => Ok(f64::NAN),
        Some(Stored::Number(x)) => Ok(x),
        Some(Stored::Text(t)) => match t.to_ascii_lowercase().as_str() {
            "inf" | "+inf" | "infinity" | "+infinity" => Ok(f64::INFINITY),
            "-inf" | "-infinity" => Ok(f64::NEG_INFINITY),
            "nan" => Ok(f64::NAN),
            _ => Err(serde::de::Error::custom(format!(
                "expected a number, null, \"inf\" or \"-inf\", found \"{t}\""
            ))),
        },
    }
}
