//! A named sensor chain: the angle sensors of the four gimbals, the
//! relative rates they give and the observer filters designed for them, as
//! a chain file (`scenarios/chains/*.toml`) gives them. The sensor study and
//! the what-ifs put a chain on the platform.

use ispkit_core::observer::ObserverParams;
use ispkit_sim::scenario::{Scenario, SensorParams};
use serde::{Deserialize, Serialize};

use crate::PaperError;

/// The chains the study compares, as shipped (`scenarios/chains/`).
pub const CHAIN_FILES: [(&str, &str); 3] = [
    (
        "resolver-1x-16bit.toml",
        include_str!("../../../scenarios/chains/resolver-1x-16bit.toml"),
    ),
    (
        "resolver-64x-16bit.toml",
        include_str!("../../../scenarios/chains/resolver-64x-16bit.toml"),
    ),
    (
        "encoder-26bit.toml",
        include_str!("../../../scenarios/chains/encoder-26bit.toml"),
    ),
];

/// A named sensor chain: a chain file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Chain {
    /// Short name.
    pub name: String,
    /// What it is, in a sentence.
    pub description: String,
    /// The `[sensors]` table it puts on the platform.
    pub sensors: SensorParams,
    /// The observer's filters designed for these sensors (Eq. (18) subtracts
    /// the relative rates from the gyro rate, so the filters match their
    /// lags); absent: the platform's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer: Option<ObserverParams>,
}

impl Chain {
    /// `platform` with this chain's sensors (and its observer filters).
    pub fn apply(&self, platform: &Scenario) -> Scenario {
        let mut s = platform.clone();
        s.sensors = self.sensors.clone();
        if let Some(o) = &self.observer {
            s.controller.observer = *o;
        }
        s
    }

    /// Reads a chain from its TOML text; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Chain, PaperError> {
        toml::from_str(text).map_err(|e| PaperError::Argument(format!("{origin}: {e}")))
    }
}

/// The shipped chains.
pub fn chains() -> Result<Vec<Chain>, PaperError> {
    CHAIN_FILES
        .iter()
        .map(|(file, text)| Chain::from_toml(text, &format!("scenarios/chains/{file}")))
        .collect()
}
