//! Reading back `f64` fields that may be NaN.
//!
//! A run on a still carrier has no isolation (Eq. 1 divides by the
//! turbulence), and its summary holds NaN there; JSON has no NaN, and
//! `serde_json` writes it as `null`. Fields that can be NaN read `null` back
//! as NaN with `#[serde(deserialize_with = "crate::serde_nan::deserialize")]`,
//! so a summary written by `ispkit run` is always readable by `report` and
//! `merge`.

use serde::{Deserialize, Deserializer};

/// `null` (or a number) as an `f64`, `null` meaning NaN.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}
