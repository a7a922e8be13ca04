//! The typed result of every fit: [`FitReport`], serializable to the JSON
//! that `ispkit identify --json` prints.
//!
//! `parameters` and `ci95` are ordered name/value lists in Rust and JSON
//! objects (name → value, name → `[low, high]`) in JSON, in the model's
//! parameter order.

use serde::{Deserialize, Serialize};

use crate::optimize::{OptimResult, Termination};

/// One stage of a fit (equation-error start, global search, local polish).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stage {
    /// What ran: `least-squares`, `de`, `ga`, `lm`, `nelder-mead`.
    pub solver: String,
    /// Its best cost (the fit's objective, RMSE in the output's unit).
    pub cost: f64,
    /// Iterations.
    pub iterations: u64,
    /// Cost evaluations (a residual vector is one).
    pub evaluations: u64,
    /// Why it stopped.
    pub termination: Termination,
    /// Wall time, s.
    pub seconds: f64,
}

impl From<&OptimResult> for Stage {
    fn from(r: &OptimResult) -> Self {
        Stage {
            solver: r.solver.clone(),
            cost: r.cost,
            iterations: r.iterations,
            evaluations: r.evaluations,
            termination: r.termination,
            seconds: r.seconds,
        }
    }
}

/// The result of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The model: `first-order-pm`, `rigid-body`, `velocity-loop`.
    pub model: String,
    /// The objective that was minimized, e.g. `segmented(50)`, `one-step`,
    /// `least-squares`.
    pub objective: String,
    /// Parameter values, in the model's order and in the units of the data.
    #[serde(with = "named")]
    pub parameters: Vec<(String, f64)>,
    /// 95 % confidence intervals `[low, high]`, same order.
    #[serde(with = "named")]
    pub ci95: Vec<(String, [f64; 2])>,
    /// How the intervals were computed.
    pub ci_method: String,
    /// RMSE of the objective at the result, in the output's unit.
    pub rmse: f64,
    /// Number of scored samples.
    pub samples: usize,
    /// Total cost evaluations.
    pub evaluations: u64,
    /// Total wall time, s.
    pub seconds: f64,
    /// Why the last stage stopped.
    pub termination: Termination,
    /// The stages, in order.
    pub stages: Vec<Stage>,
    /// What the user should know (a fallback taken, a parameter on its
    /// bound, an interval that is not informative).
    pub warnings: Vec<String>,
}

impl FitReport {
    /// The value of parameter `name`.
    pub fn parameter(&self, name: &str) -> Option<f64> {
        self.parameters.iter().find(|(n, _)| n == name).map(|p| p.1)
    }

    /// The 95 % interval of parameter `name`.
    pub fn interval(&self, name: &str) -> Option<[f64; 2]> {
        self.ci95.iter().find(|(n, _)| n == name).map(|p| p.1)
    }

    /// The report as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }
}

/// Serializes an ordered `Vec<(String, T)>` as a JSON object.
pub(crate) mod named {
    use serde::de::{MapAccess, Visitor};
    use serde::ser::SerializeMap;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};
    use std::fmt;
    use std::marker::PhantomData;

    pub fn serialize<S: Serializer, T: Serialize>(
        v: &[(String, T)],
        s: S,
    ) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(v.len()))?;
        for (k, x) in v {
            m.serialize_entry(k, x)?;
        }
        m.end()
    }

    struct V<T>(PhantomData<T>);

    impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
        type Value = Vec<(String, T)>;
        fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            f.write_str("an object of name → value")
        }
        fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<Self::Value, A::Error> {
            let mut out = Vec::new();
            while let Some((k, v)) = a.next_entry::<String, T>()? {
                out.push((k, v));
            }
            Ok(out)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>, T: Deserialize<'de>>(
        d: D,
    ) -> Result<Vec<(String, T)>, D::Error> {
        d.deserialize_map(V(PhantomData))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn report_json_has_name_value_objects_and_round_trips() {
        let r = FitReport {
            model: "rigid-body".into(),
            objective: "segmented(50)".into(),
            parameters: vec![("inertia".into(), 8.7e-4), ("coulomb".into(), 0.04)],
            ci95: vec![
                ("inertia".into(), [8.6e-4, 8.8e-4]),
                ("coulomb".into(), [0.039, 0.041]),
            ],
            ci_method: "jacobian".into(),
            rmse: 0.017,
            samples: 11761,
            evaluations: 120,
            seconds: 0.5,
            termination: Termination::CostTolerance,
            stages: vec![],
            warnings: vec![],
        };
        let j = r.to_json();
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["parameters"]["coulomb"], 0.04);
        assert_eq!(v["ci95"]["inertia"][1], 8.8e-4);
        assert_eq!(v["termination"], "cost_tolerance");
        // Order is kept.
        let keys: Vec<&String> = v["parameters"].as_object().unwrap().keys().collect();
        assert_eq!(keys.len(), 2);
        let back: FitReport = serde_json::from_str(&j).unwrap();
        assert_eq!(back, r);
        assert_eq!(back.parameter("coulomb"), Some(0.04));
        assert_eq!(back.interval("inertia"), Some([8.6e-4, 8.8e-4]));
    }
}
