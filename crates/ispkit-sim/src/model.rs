//! Model files: a fitted friction model (and, for the velocity loop, its
//! linear part), as `ispkit identify --out` writes it and as a scenario's
//! compensator loads it.
//!
//! ```toml
//! kind = "velocity-loop"           # or "improved-stribeck", "rigid-body"
//! [friction]                        # ImprovedStribeckParams, SI
//! bias_left = 0.0
//! bias_right = 0.0
//! [friction.pos_left]
//! coulomb = 0.04
//! static = 0.06
//! stribeck_velocity = 0.01
//! exponent = 2.0
//! viscous = 0.02
//! # ... pos_right, neg_left, neg_right
//! ```

use std::path::Path;

use ispkit_core::friction::ImprovedStribeckParams;
use serde::{Deserialize, Serialize};

use crate::error::SimError;

/// What kind of model a file holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(rename_all = "kebab-case")]
pub enum ModelKind {
    /// The 24-parameter velocity-loop model (first-order part + improved Stribeck).
    VelocityLoop,
    /// An improved Stribeck friction model alone.
    ImprovedStribeck,
    /// A rigid-body friction model of one axis.
    RigidBody,
}

/// The first-order linear part of a velocity-loop model (Section II.A).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct LinearPart {
    /// Pole `a` of `w(k) = a w(k-1) + b [v(k-1) - Tf / Ke]`.
    pub a: f64,
    /// Input gain `b`, (deg/s)/V.
    pub b: f64,
    /// The known gain `K_e`, N m/V.
    pub ke: f64,
}

/// A model file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// What the file holds.
    pub kind: ModelKind,
    /// The friction model, SI.
    pub friction: ImprovedStribeckParams,
    /// The linear part, for velocity-loop models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub linear: Option<LinearPart>,
    /// RMSE of the fit, in the output's units.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rmse: Option<f64>,
}

impl ModelFile {
    /// Reads and parses a model file.
    pub fn read(path: &Path) -> Result<ModelFile, SimError> {
        let text = crate::input::read_toml_text(path)?;
        Self::from_toml(&text, path)
    }

    /// Parses a model file's text; `name` (the file) is used in messages,
    /// which also give the line, column and key.
    pub fn from_toml(text: &str, name: &Path) -> Result<ModelFile, SimError> {
        toml::from_str(text).map_err(|e| SimError::Parse {
            file: name.to_owned(),
            message: e.to_string(),
        })
    }

    /// Writes the model as TOML.
    pub fn write(&self, path: &Path) -> Result<(), SimError> {
        let text = toml::to_string(self).map_err(|e| SimError::invalid("model", e))?;
        std::fs::write(path, text).map_err(|source| SimError::Io {
            file: path.to_owned(),
            source,
        })
    }
}

/// The friction model of a model file, for a compensator.
pub fn read_compensator(path: &Path) -> Result<ImprovedStribeckParams, SimError> {
    Ok(ModelFile::read(path)?.friction)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_files_round_trip_and_reject_unknown_keys() {
        let m = ModelFile {
            kind: ModelKind::VelocityLoop,
            friction: ImprovedStribeckParams::default(),
            linear: Some(LinearPart {
                a: 1.0,
                b: 0.7,
                ke: 0.6,
            }),
            rmse: Some(0.134),
        };
        let text = toml::to_string(&m).unwrap();
        assert!(text.contains("static = 0.06"), "{text}");
        let back: ModelFile = toml::from_str(&text).unwrap();
        assert_eq!(back, m);
        let bad = text.replace("kind = ", "kinds = ");
        let e = toml::from_str::<ModelFile>(&bad).unwrap_err().to_string();
        assert!(e.contains("kinds"), "{e}");
    }
}
