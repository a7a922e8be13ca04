//! The report of `ispkit identify`, typed for every model: what `--json`
//! prints and `report.json` holds (docs/formats.md, "identify").
//!
//! The JSON is the serialization of [`IdentifyReport`] through a
//! `serde_json::Value`, so its keys come out sorted at every level; a
//! report read back ([`IdentifyReport::from_json`]) prints the same bytes.

use serde::{Deserialize, Serialize};

use crate::fit_report::{FitReport, named};

/// The report of one `ispkit identify` run, by model and method.
///
/// Untagged: the variants are told apart by their keys (`method` and the
/// idim-ls figures; `samples` and `stages` for a [`FitReport`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum IdentifyReport {
    /// `--model rigid-body --method idim-ls`.
    Idim(IdimReport),
    /// `--model first-order-pm`, and `--model rigid-body` by simulation
    /// error.
    Fit(FitOutcome),
    /// `--model velocity-loop`.
    VelocityLoop(VelocityLoopReport),
}

impl IdentifyReport {
    /// The total wall time of the run, s.
    pub fn seconds(&self) -> f64 {
        match self {
            IdentifyReport::Idim(r) => r.report.seconds,
            IdentifyReport::Fit(r) => r.report.seconds,
            IdentifyReport::VelocityLoop(r) => r.seconds,
        }
    }

    /// Sets the total wall time of the run (the command's, reading the log
    /// included), s.
    pub fn set_seconds(&mut self, seconds: f64) {
        match self {
            IdentifyReport::Idim(r) => r.report.seconds = seconds,
            IdentifyReport::Fit(r) => r.report.seconds = seconds,
            IdentifyReport::VelocityLoop(r) => r.seconds = seconds,
        }
    }

    /// The report as the JSON value `ispkit identify` prints (keys sorted).
    ///
    /// # Errors
    ///
    /// None in practice: every field serializes.
    pub fn to_value(&self) -> Result<serde_json::Value, serde_json::Error> {
        serde_json::to_value(self)
    }

    /// The report as pretty JSON, the bytes of `ispkit identify --json`.
    ///
    /// # Errors
    ///
    /// As [`IdentifyReport::to_value`].
    pub fn to_json(&self) -> Result<String, serde_json::Error> {
        serde_json::to_string_pretty(&self.to_value()?)
    }

    /// A report read from its JSON.
    ///
    /// # Errors
    ///
    /// JSON that is not a report of any model.
    pub fn from_json(json: &str) -> Result<Self, serde_json::Error> {
        serde_json::from_str(json)
    }
}

/// A fit's report, and its validation on a second record when asked.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitOutcome {
    /// The fit's report.
    #[serde(flatten)]
    pub report: FitReport,
    /// `--validate`: the figures on the second record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<Validation>,
}

/// A simulation-error fit's figures on a second record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// The record, as given.
    pub file: String,
    /// The objective's RMSE on it, in the output's unit.
    pub rmse: Option<f64>,
    /// For a Coulomb law, the inverse model's relative torque error, %.
    pub relative_error_percent: Option<f64>,
}

/// The report of the inverse-model least squares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdimReport {
    /// The fit's report.
    #[serde(flatten)]
    pub report: FitReport,
    /// `idim-ls`.
    pub method: String,
    /// The parameters' standard errors, `sqrt(sigma^2 [(X^T X)^-1]_ii)`,
    /// by name like `parameters`.
    #[serde(with = "named")]
    pub standard_errors: Vec<(String, f64)>,
    /// `100 ||u - û|| / ||u||` over the regression's rows, %.
    pub relative_error_percent: f64,
    /// The record's RMS frequency, Hz.
    pub bandwidth_hz: f64,
    /// The derivative filter's cut-off, Hz.
    pub cutoff_hz: f64,
    /// The decimation factor.
    pub decimate: usize,
    /// `--validate`: the relative torque error on the second record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub validation: Option<IdimValidation>,
}

/// The inverse model's figure on a second record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IdimValidation {
    /// The record, as given.
    pub file: String,
    /// The relative torque error, %.
    pub relative_error_percent: f64,
}

/// The report of a velocity-loop fit (the 24 parameters).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VelocityLoopReport {
    /// `velocity-loop`.
    pub model: String,
    /// `one-step`, `segmented(M)` or `closed-loop`.
    pub objective: String,
    /// The parameters by name.
    #[serde(with = "named")]
    pub parameters: Vec<(String, f64)>,
    /// Their 95 % intervals `[low, high]`, by name.
    #[serde(with = "named")]
    pub ci95: Vec<(String, [f64; 2])>,
    /// How the intervals were computed.
    pub ci_method: String,
    /// The objective's RMSE, deg/s.
    pub rmse: f64,
    /// The input delay, periods.
    pub delay: usize,
    /// The known gain Ke, N m/V.
    pub ke: f64,
    /// Objective evaluations.
    pub evaluations: u64,
    /// Total wall time, s.
    pub seconds: f64,
    /// What the fit could not tell.
    pub warnings: Vec<String>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Termination;

    fn fit_report() -> FitReport {
        FitReport {
            model: "rigid-body".into(),
            objective: "one-step".into(),
            // In the JSON's (sorted) order, so that the report read back
            // is this one.
            parameters: vec![("coulomb".into(), 0.25), ("inertia".into(), 0.5)],
            ci95: vec![
                ("coulomb".into(), [0.125, 0.375]),
                ("inertia".into(), [0.25, 0.75]),
            ],
            ci_method: "jacobian".into(),
            rmse: 0.0625,
            samples: 99,
            evaluations: 12,
            seconds: 0.5,
            termination: Termination::ClosedForm,
            stages: vec![],
            warnings: vec!["w".into()],
        }
    }

    #[test]
    fn each_variant_reads_back_as_itself_with_the_same_bytes() {
        let reports = [
            IdentifyReport::Fit(FitOutcome {
                report: fit_report(),
                validation: None,
            }),
            IdentifyReport::Fit(FitOutcome {
                report: fit_report(),
                validation: Some(Validation {
                    file: "v.csv".into(),
                    rmse: Some(0.5),
                    relative_error_percent: None,
                }),
            }),
            IdentifyReport::Idim(IdimReport {
                report: fit_report(),
                method: "idim-ls".into(),
                standard_errors: vec![("coulomb".into(), 0.0625), ("inertia".into(), 0.125)],
                relative_error_percent: 2.5,
                bandwidth_hz: 1.5,
                cutoff_hz: 60.0,
                decimate: 9,
                validation: Some(IdimValidation {
                    file: "v.csv".into(),
                    relative_error_percent: 3.5,
                }),
            }),
            IdentifyReport::VelocityLoop(VelocityLoopReport {
                model: "velocity-loop".into(),
                objective: "segmented(50)".into(),
                parameters: vec![("a".into(), 0.5)],
                ci95: vec![("a".into(), [0.25, 0.75])],
                ci_method: "m".into(),
                rmse: 0.5,
                delay: 1,
                ke: 0.6,
                evaluations: 8000,
                seconds: 1.5,
                warnings: vec![],
            }),
        ];
        for r in &reports {
            let j = r.to_json().unwrap();
            let back = IdentifyReport::from_json(&j).unwrap();
            assert_eq!(&back, r, "{j}");
            assert_eq!(back.to_json().unwrap(), j);
        }
        // The keys: sorted, the validation's `relative_error_percent` null.
        let j = reports[1].to_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["validation"]["rmse"], 0.5);
        assert!(v["validation"]["relative_error_percent"].is_null());
        assert!(j.find("\"ci95\"").unwrap() < j.find("\"model\"").unwrap());
        // standard_errors by name, like parameters.
        let j = reports[2].to_json().unwrap();
        let v: serde_json::Value = serde_json::from_str(&j).unwrap();
        assert_eq!(v["standard_errors"]["coulomb"], 0.0625);
        assert_eq!(v["method"], "idim-ls");
    }

    #[test]
    fn the_run_time_is_set_on_every_variant() {
        let mut r = IdentifyReport::Fit(FitOutcome {
            report: fit_report(),
            validation: None,
        });
        r.set_seconds(7.25);
        assert_eq!(r.seconds().to_bits(), 7.25f64.to_bits());
        assert_eq!(r.to_value().unwrap()["seconds"], 7.25);
    }
}
