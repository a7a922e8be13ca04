//! The simulation-error objective of step 2: the model integrated from the
//! torque against the measured rate (see the module docs of [`super`]).

use serde::{Deserialize, Serialize};

use super::kernel::{Coefs, Kernel, Segment};
use super::{ModelForm, RigidBodyData, RigidBodyParams};
use crate::error::IdentError;
use crate::optimize::{Bounds, LeastSquaresProblem, Problem};

/// The simulation-error objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Objective {
    /// One-step prediction from each measured sample to the next.
    OneStep,
    /// Segmented simulation error, reset to the measured rate every `length`
    /// samples (at `k > 0` with `k mod length = 0`; that sample is not
    /// scored). With `start_at_rest` the first segment starts from rate 0 and
    /// its first sample is scored (IDENT-1's rule); otherwise from the
    /// measured rate, unscored.
    Segmented {
        /// Samples per segment `M`, at least 2.
        length: usize,
        /// Start the first segment at rest.
        start_at_rest: bool,
    },
    /// One open-loop simulation of the whole record. Chaotic in the
    /// parameters for friction integrators: for checking, not fitting.
    OpenLoop {
        /// Start at rest (scoring sample 0) rather than at the measured rate.
        start_at_rest: bool,
    },
}

impl Objective {
    /// A short name for reports: `one-step`, `segmented(50)`, `open-loop`.
    pub fn label(&self) -> String {
        match self {
            Objective::OneStep => "one-step".to_owned(),
            Objective::Segmented { length, .. } => format!("segmented({length})"),
            Objective::OpenLoop { .. } => "open-loop".to_owned(),
        }
    }

    /// The segments of a record of `n` samples with measured rate `y`, and
    /// the cluster (segment) of each sample, `usize::MAX` if not scored.
    fn segments(&self, y: &[f64]) -> Result<(Vec<Segment>, Vec<usize>), IdentError> {
        let n = y.len();
        let mut segs = Vec::new();
        let mut cluster = vec![usize::MAX; n];
        match *self {
            Objective::OneStep => {
                for k in 0..n - 1 {
                    segs.push(Segment {
                        start: k,
                        periods: 1,
                        w0: y[k],
                        score_start: false,
                    });
                    cluster[k + 1] = k;
                }
            }
            Objective::Segmented {
                length,
                start_at_rest,
            } => {
                if length < 2 {
                    return Err(IdentError::setting(
                        "segment",
                        length,
                        "needs at least 2 samples per segment",
                    ));
                }
                let mut start = 0;
                while start < n {
                    let periods = (length - 1).min(n - 1 - start);
                    let first = start == 0;
                    let at_rest = first && start_at_rest;
                    segs.push(Segment {
                        start,
                        periods,
                        w0: if at_rest { 0.0 } else { y[start] },
                        score_start: at_rest,
                    });
                    let j = segs.len() - 1;
                    let from = if at_rest { start } else { start + 1 };
                    for c in cluster.iter_mut().take(start + periods + 1).skip(from) {
                        *c = j;
                    }
                    start += length;
                }
            }
            Objective::OpenLoop { start_at_rest } => {
                segs.push(Segment {
                    start: 0,
                    periods: n - 1,
                    w0: if start_at_rest { 0.0 } else { y[0] },
                    score_start: start_at_rest,
                });
                let from = usize::from(!start_at_rest);
                for c in cluster.iter_mut().skip(from) {
                    *c = 0;
                }
            }
        }
        Ok((segs, cluster))
    }
}

/// The simulation error of a record as a [`LeastSquaresProblem`] over the
/// parameter vector of a [`ModelForm`]: residuals `model - measured` at
/// every sample (0 where not scored), cost the RMSE over the scored samples.
pub struct SimulationError {
    kernel: Kernel,
    form: ModelForm,
    bounds: Bounds,
    base: RigidBodyParams,
    cluster: Vec<usize>,
    objective: Objective,
    pub(crate) segments: Vec<Segment>,
    pub(crate) torque: Vec<f64>,
    pub(crate) velocity: Vec<f64>,
    pub(crate) ts: f64,
    pub(crate) substeps: usize,
}

impl SimulationError {
    /// The objective on `data` for `form` within `bounds` (named as
    /// `form.names()`, in that order), integrating with RK4 at `substeps`
    /// per period. Parameters not in the form take `base`'s values.
    pub fn new(
        data: &RigidBodyData,
        form: ModelForm,
        objective: Objective,
        bounds: Bounds,
        substeps: usize,
        base: RigidBodyParams,
    ) -> Result<Self, IdentError> {
        let names = form.names();
        if bounds.names().len() != names.len()
            || bounds.names().iter().zip(&names).any(|(a, b)| a != b)
        {
            return Err(IdentError::setting(
                "bounds",
                bounds.names().join(","),
                format!(
                    "must name the parameters {} in this order",
                    names.join(", ")
                ),
            ));
        }
        for (i, n) in names.iter().enumerate() {
            let lo = bounds.lower()[i];
            let must_be_positive = matches!(*n, "inertia" | "stribeck_velocity");
            if must_be_positive && lo <= 0.0 {
                return Err(IdentError::InvalidBounds {
                    name: (*n).to_owned(),
                    lower: lo,
                    upper: bounds.upper()[i],
                });
            }
        }
        if substeps == 0 || substeps > 1000 {
            return Err(IdentError::setting(
                "substeps",
                substeps,
                "must be in 1..=1000",
            ));
        }
        let (segments, cluster) = objective.segments(&data.velocity)?;
        let kernel = Kernel::new(&data.torque, &data.velocity, &segments, data.ts, substeps);
        Ok(SimulationError {
            kernel,
            form,
            bounds,
            base,
            cluster,
            objective,
            segments,
            torque: data.torque.clone(),
            velocity: data.velocity.clone(),
            ts: data.ts,
            substeps,
        })
    }

    /// All parameters at the vector `x`.
    pub fn params(&self, x: &[f64]) -> RigidBodyParams {
        RigidBodyParams::from_vector(self.form, x, &self.base)
    }

    /// Number of scored samples.
    pub fn scored(&self) -> usize {
        self.kernel.scored()
    }

    /// The segment of each residual (`usize::MAX` where not scored), for
    /// confidence intervals clustered by segment.
    pub fn clusters(&self) -> &[usize] {
        &self.cluster
    }

    /// The objective.
    pub fn objective(&self) -> Objective {
        self.objective
    }

    /// RMSE at the full parameter set `p`.
    pub fn rmse_at(&self, p: &RigidBodyParams) -> f64 {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&p.coefs(), &mut r);
        self.cost_of_residuals(&r)
    }

    /// The same objective on another rate record `y` with other segments
    /// (the torque, form and bounds kept).
    pub(crate) fn with_data(&self, y: Vec<f64>, segments: Vec<Segment>) -> SimulationError {
        let kernel = Kernel::new(&self.torque, &y, &segments, self.ts, self.substeps);
        SimulationError {
            kernel,
            form: self.form,
            bounds: self.bounds.clone(),
            base: self.base,
            cluster: self.cluster.clone(),
            objective: self.objective,
            segments,
            torque: self.torque.clone(),
            velocity: y,
            ts: self.ts,
            substeps: self.substeps,
        }
    }

    /// Residuals at the vector `x`.
    pub(crate) fn residuals_vec(&self, x: &[f64]) -> Vec<f64> {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&self.params(x).coefs(), &mut r);
        r
    }

    /// Residuals at the full parameter set `p`.
    pub fn residuals_at(&self, p: &RigidBodyParams) -> Vec<f64> {
        let mut r = vec![0.0; self.kernel.samples()];
        self.kernel.residuals(&p.coefs(), &mut r);
        r
    }
}

impl Problem for SimulationError {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        self.rmse_at(&self.params(x))
    }

    /// A whole population simulated in one batched pass.
    fn cost_many(&self, xs: &[Vec<f64>]) -> Vec<f64> {
        self.residuals_many(xs)
            .iter()
            .map(|r| self.cost_of_residuals(r))
            .collect()
    }
}

impl LeastSquaresProblem for SimulationError {
    fn residual_count(&self) -> usize {
        self.kernel.samples()
    }

    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        self.kernel.residuals(&self.params(x).coefs(), out);
    }

    fn cost_of_residuals(&self, r: &[f64]) -> f64 {
        (r.iter().map(|v| v * v).sum::<f64>() / self.kernel.scored().max(1) as f64).sqrt()
    }

    /// A whole population simulated in one batched pass (a lane per
    /// parameter set and segment), bitwise equal to one at a time.
    fn residuals_many(&self, xs: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let cs: Vec<Coefs> = xs.iter().map(|x| self.params(x).coefs()).collect();
        self.kernel.residuals_many(&cs)
    }
}
