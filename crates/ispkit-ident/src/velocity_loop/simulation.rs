//! Simulation-error fits of the 24-parameter velocity-loop model: the
//! closed-loop replay of the recorded reference through the known
//! controller, and the segmented (multiple-shooting) simulation error.
//!
//! # Coordinates of the search
//!
//! The search runs in 21 coordinates that carry exactly what a record
//! identifies (see the identifiability notes of [`super`]): `log10 b`; one
//! Coulomb level per half-plane; each sub-movement's static excess
//! `Ts_i - Tc_i >= 0`, Stribeck velocity, exponent and viscous coefficient;
//! the two half-plane biases. The pole `a` is fixed at 1. The 24 parameters
//! follow by a map whose Jacobian carries the intervals over (delta method).
//!
//! Families the record cannot place (exponents, viscous coefficients,
//! Stribeck velocities) can be held at stated values
//! ([`SimulationSettings::fixed`]): the search then runs in the others, the
//! map's Jacobian is taken in the searched coordinates only, and a fixed
//! parameter has its value as its interval and is never "at a bound".
//!
//! # The Stribeck-velocity bound
//!
//! The search caps the Stribeck velocities at `stribeck_reach` times the
//! record's largest rate. A Stribeck velocity is seen while the record
//! traverses an appreciable part of the dip: with a Gaussian curve at
//! `ws = 2 wmax` the curve has fallen `1 - exp(-1/4)` = 22 % of the way to
//! Coulomb at the record's largest rate; beyond a few `wmax` the curve over
//! the record is `Ts - (Ts - Tc) (w/ws)^2` to within a few % of the dip, and
//! only `(Ts - Tc) / ws^2` is identified. The default 0.5 (kept for the
//! records `ispkit identify` fits, which pass the breakaway) excludes every
//! plant whose breakaway ends above the record's rates: on such a record the
//! fit bends the curve with the exponent and the viscous term instead and
//! leaves them on their bounds. Records that stay below the breakaway's end
//! need a reach of about 2 (a Stribeck velocity beyond it is then reported
//! on its bound, not silently).
//!
//! # Delay
//!
//! Between the voltage of period `k` and the measured rate there is more than
//! the one period of the model when the record comes from a real sensor: the
//! gyro's own bandwidth, the current loop, a structural mode. A model that
//! ignores it explains the late response by a far too small gain `b` (on the
//! paper platform, with a 150 Hz gyro, about 100 times too small). The model
//! therefore takes the voltage `d` periods late, `v(k - 1 - d)`, with `d`
//! chosen by the objective among `0..=max_delay` unless given. `d` is a
//! structural setting, not one of the 24 parameters.

use ispkit_core::filter::{BiquadConfig, Notch};
use ispkit_core::friction::{HalfPlane, VelocityLoopModel};
use ispkit_core::math::RAD_PER_DEG;
use ispkit_core::pi::{Pi, PiConfig};
use serde::{Deserialize, Serialize};

use super::{SUBS, VelocityLoopData, VelocityLoopFit};
use crate::error::IdentError;
use crate::optimize::{
    Bounds, Budget, DeStrategy, DifferentialEvolution, Executor, LeastSquaresProblem,
    LevenbergMarquardt, Problem,
};
use crate::optimize::{JacobianMethod, jacobian};
use crate::uncertainty::{gram, sandwich, segment_meat, t95};

mod coordinates;
mod intervals;

use coordinates::{DIM, Reduced, coordinate_names, to_coordinates, to_parameters};
use intervals::identifiable_intervals;

/// The loop a record was taken in: the velocity-loop controller (notch on
/// the error ahead of the PI, as [`ispkit_core::controller`] does) and its
/// reference.
#[derive(Debug, Clone, PartialEq)]
pub struct KnownLoop {
    /// The PI controller.
    pub pi: PiConfig,
    /// The notch filter on the error, if the controller has one.
    pub notch: Option<BiquadConfig>,
    /// The reference at each period, deg/s.
    pub reference: Vec<f64>,
    /// Gimbal angle at the start of the record, deg.
    pub theta0: f64,
}

/// What the simulation error compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum SimulationObjective {
    /// The model in closed loop with the known controller, driven by the
    /// recorded reference, against the measured rate: the paper's "model
    /// output against measured output". Well posed (the loop is stable and
    /// forgets its initial state), but needs the controller and reference.
    ClosedLoop,
    /// The model driven open loop by the measured voltage, restarted from the
    /// measured rate every `length` periods (multiple shooting). Needs only
    /// the log; well posed while a segment is shorter than the time friction
    /// takes to make the open-loop integrator diverge (a few tens of
    /// periods): a long open-loop replay of a friction integrator is chaotic
    /// in its parameters and must not be used as an objective.
    Segmented {
        /// Periods per segment.
        length: usize,
    },
}

/// Settings of a simulation-error fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SimulationSettings {
    /// The objective.
    pub objective: SimulationObjective,
    /// Input delay `d`, periods; `None` chooses it in `0..=max_delay`.
    pub delay: Option<usize>,
    /// Largest delay tried when `delay` is `None`.
    pub max_delay: usize,
    /// Seed of the global search.
    pub seed: u64,
    /// Objective evaluations of the global searches (differential
    /// evolution), shared equally by the candidate delays.
    pub evaluations: u64,
    /// Iterations of the Levenberg-Marquardt polish.
    pub polish_iterations: u64,
    /// Bounds of the Stribeck velocities, rad/s.
    pub stribeck_velocity: [f64; 2],
    /// Bounds of the exponents.
    pub exponent: [f64; 2],
    /// Bounds of the input gain `b`, (deg/s) per V per period (searched on a
    /// log scale).
    pub gain: [f64; 2],
    /// Periods per cluster of the sandwich covariance of the intervals (the
    /// residuals of a simulation are correlated over about the loop's time
    /// constant; clusters much longer than it make the intervals honest).
    pub cluster: usize,
    /// Upper bound of the Stribeck velocities as a multiple of the record's
    /// largest rate (the bound is the smaller of this and
    /// `stribeck_velocity[1]`); see the module docs for when 0.5 is right
    /// and when it excludes the plant.
    #[serde(default = "default_stribeck_reach")]
    pub stribeck_reach: f64,
    /// Search coordinates held at given values rather than searched (none
    /// by default).
    #[serde(default)]
    pub fixed: FixedCoordinates,
}

fn default_stribeck_reach() -> f64 {
    0.5
}

/// Search coordinates of the simulation fit held at stated values: each
/// family, when given, is fixed at its value in all four sub-movements.
/// A fixed coordinate is not searched, is not "at a bound", and has its value
/// as a degenerate 95 % interval.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct FixedCoordinates {
    /// Stribeck velocity `ws_i` of Eq. (3), rad/s (positive).
    pub stribeck_velocity: Option<f64>,
    /// Exponent `delta_i` of Eq. (3) (positive; 2 is the Gaussian curve).
    pub exponent: Option<f64>,
    /// Viscous coefficient `B_i` of Eq. (3), N m s/rad (non-negative).
    pub viscous: Option<f64>,
}

impl FixedCoordinates {
    /// The value of each of the [`DIM`] search coordinates, where fixed.
    fn values(&self) -> Result<[Option<f64>; DIM], IdentError> {
        let mut out = [None; DIM];
        let families = [
            ("stribeck_velocity", self.stribeck_velocity, 7, false),
            ("exponent", self.exponent, 11, false),
            ("viscous", self.viscous, 15, true),
        ];
        for (name, value, first, zero_allowed) in families {
            if let Some(v) = value {
                let ok = v.is_finite() && (v > 0.0 || (zero_allowed && v == 0.0));
                if !ok {
                    return Err(IdentError::setting(
                        format!("fixed.{name}"),
                        v,
                        if zero_allowed {
                            "must be finite and non-negative"
                        } else {
                            "must be finite and positive"
                        },
                    ));
                }
                for slot in out.iter_mut().skip(first).take(SUBS.len()) {
                    *slot = Some(v);
                }
            }
        }
        Ok(out)
    }
}

impl Default for SimulationSettings {
    fn default() -> Self {
        SimulationSettings {
            objective: SimulationObjective::ClosedLoop,
            delay: None,
            max_delay: 3,
            seed: 1,
            evaluations: 12_000,
            polish_iterations: 60,
            stribeck_velocity: [1e-3, 0.2],
            exponent: [0.5, 3.0],
            gain: [1e-4, 1e2],
            cluster: 500,
            stribeck_reach: 0.5,
            fixed: FixedCoordinates::default(),
        }
    }
}

/// The simulation-error problem at one delay.
struct SimulationProblem<'a> {
    data: &'a VelocityLoopData,
    known: Option<&'a KnownLoop>,
    objective: SimulationObjective,
    delay: usize,
    /// Bounds of the searched coordinates.
    bounds: Bounds,
    reduced: &'a Reduced,
}

impl SimulationProblem<'_> {
    fn model(&self, y: &[f64]) -> Option<VelocityLoopModel> {
        let x = self.reduced.expand(y);
        VelocityLoopModel::from_array(&to_parameters(&x), self.data.ke).ok()
    }

    /// Writes the residuals `w_model(k) - w(k)` (0 where not scored).
    fn simulate(&self, model: &VelocityLoopModel, out: &mut [f64]) {
        let d = self.data;
        let n = d.w.len().min(out.len());
        match (self.objective, self.known) {
            (SimulationObjective::ClosedLoop, Some(known)) => {
                replay(model, known, &d.w[..n], d.ts, self.delay, &mut out[..n]);
            }
            (SimulationObjective::Segmented { length }, _) => {
                let length = length.max(2);
                let mut wm = 0.0;
                #[allow(clippy::needless_range_loop)] // rate, voltage and angle of one period
                for k in 0..n {
                    if k % length == 0 {
                        wm = d.w[k];
                        out[k] = 0.0;
                    } else {
                        out[k] = wm - d.w[k];
                    }
                    let v = if k >= self.delay {
                        d.v[k - self.delay]
                    } else {
                        0.0
                    };
                    wm = model.step_with_stiction(wm, v, d.theta[k]);
                }
            }
            (SimulationObjective::ClosedLoop, None) => out.fill(f64::NAN),
        }
    }

    /// The cluster of each residual, for the sandwich covariance.
    fn clusters(&self, cluster: usize) -> Vec<usize> {
        let n = self.data.w.len();
        match self.objective {
            SimulationObjective::ClosedLoop => (0..n).map(|k| k / cluster.max(1)).collect(),
            SimulationObjective::Segmented { length } => (0..n)
                .map(|k| {
                    if k % length.max(2) == 0 {
                        usize::MAX
                    } else {
                        k / length.max(2)
                    }
                })
                .collect(),
        }
    }
}

/// The model's input delay: the voltage of period `k - d` at period `k`
/// (0 V before the record starts), `d` at most [`InputDelay::MAX`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputDelay {
    ring: [f64; 8],
    delay: usize,
    k: usize,
}

impl InputDelay {
    /// Largest delay, periods.
    pub const MAX: usize = 7;

    /// A delay of `delay` periods (clamped to [`MAX`](Self::MAX)), at rest.
    pub fn new(delay: usize) -> Self {
        InputDelay {
            ring: [0.0; 8],
            delay: delay.min(Self::MAX),
            k: 0,
        }
    }

    /// Takes this period's voltage; returns the one `d` periods old.
    pub fn push(&mut self, v: f64) -> f64 {
        let n = self.ring.len();
        self.ring[self.k % n] = v;
        let out = if self.k >= self.delay {
            self.ring[(self.k - self.delay) % n]
        } else {
            0.0
        };
        self.k = self.k.wrapping_add(1);
        out
    }
}

/// The closed-loop replay: residuals `w_model(k) - w(k)`.
fn replay(
    model: &VelocityLoopModel,
    known: &KnownLoop,
    w: &[f64],
    ts: f64,
    delay: usize,
    out: &mut [f64],
) {
    let mut pi = Pi::new(known.pi);
    let mut notch = known.notch.map(Notch::new);
    let mut wm = w.first().copied().unwrap_or(0.0);
    let mut th = known.theta0;
    let mut late = InputDelay::new(delay);
    for (k, (r, wk)) in known.reference.iter().zip(w).enumerate() {
        if let Some(o) = out.get_mut(k) {
            *o = wm - wk;
        }
        let e = r - wm;
        let e = match &mut notch {
            Some(n) => n.update(e),
            None => e,
        };
        let vd = late.push(pi.update(e, 0.0));
        let next = model.step_with_stiction(wm, vd, th);
        th += ts * wm;
        wm = next;
    }
}

impl Problem for SimulationProblem<'_> {
    fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    fn cost(&self, x: &[f64]) -> f64 {
        let mut r = vec![0.0; self.residual_count()];
        self.residuals(x, &mut r);
        let c = self.cost_of_residuals(&r);
        if c.is_finite() { c } else { f64::INFINITY }
    }
}

impl LeastSquaresProblem for SimulationProblem<'_> {
    fn residual_count(&self) -> usize {
        self.data.w.len()
    }

    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        match self.model(x) {
            Some(m) => self.simulate(&m, out),
            None => out.fill(f64::INFINITY),
        }
    }

    fn cost_of_residuals(&self, r: &[f64]) -> f64 {
        let ssr: f64 = r.iter().map(|e| e * e).sum();
        (ssr / r.len().max(1) as f64).sqrt()
    }
}

/// The search box from the record's scales: torques up to what the largest
/// voltage makes, viscous torques up to that at the fastest rate, Stribeck
/// velocities up to `stribeck_reach` times the fastest rate; only the
/// coordinates `reduced` searches.
fn search_bounds(
    data: &VelocityLoopData,
    s: &SimulationSettings,
    reduced: &Reduced,
) -> Result<Bounds, IdentError> {
    let vmax = data.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let wmax = data.w.iter().fold(0.0f64, |m, w| m.max(w.abs())) * RAD_PER_DEG;
    let torque = (data.ke * vmax).max(1e-12);
    let viscous = torque / wmax.max(1e-6);
    let [ws_lo, ws_hi] = s.stribeck_velocity;
    let ws_hi = ws_hi.min(s.stribeck_reach * wmax).max(ws_lo * 1.01);
    let mut spec: Vec<(String, f64, f64)> = vec![(
        "log10_b".into(),
        s.gain[0].max(1e-300).log10(),
        s.gain[1].max(1e-300).log10(),
    )];
    spec.push(("left.coulomb".into(), 0.0, torque));
    spec.push(("right.coulomb".into(), 0.0, torque));
    for sub in SUBS {
        spec.push((format!("{}.static_excess", sub.name()), 0.0, torque));
    }
    for sub in SUBS {
        spec.push((format!("{}.stribeck_velocity", sub.name()), ws_lo, ws_hi));
    }
    for sub in SUBS {
        spec.push((
            format!("{}.exponent", sub.name()),
            s.exponent[0],
            s.exponent[1],
        ));
    }
    for sub in SUBS {
        spec.push((format!("{}.viscous", sub.name()), 0.0, viscous));
    }
    spec.push(("bias_left".into(), -0.5 * torque, 0.5 * torque));
    spec.push(("bias_right".into(), -0.5 * torque, 0.5 * torque));
    let searched: Vec<(String, f64, f64)> = reduced
        .free
        .iter()
        .filter_map(|&i| spec.get(i).cloned())
        .collect();
    Bounds::new(&searched)
}

/// The result of a simulation-error fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationFit {
    /// The 24 parameters, their 95 % intervals, the evaluations, the model.
    pub fit: VelocityLoopFit,
    /// The objective's RMSE at the optimum, deg/s.
    pub rmse: f64,
    /// The input delay used, periods.
    pub delay: usize,
    /// The objective's RMSE at the best point of each candidate delay, deg/s.
    pub rmse_by_delay: Vec<(usize, f64)>,
    /// How the intervals were computed.
    pub ci_method: String,
    /// Warnings of the intervals.
    pub warnings: Vec<String>,
    /// The search coordinates that ended on a bound of the search box
    /// (`neg_right.viscous`, `pos_left.exponent`, ...): the record did not
    /// place them, and the fit reports them with their whole range.
    pub at_bounds: Vec<String>,
    /// The search coordinates held at the values of
    /// [`SimulationSettings::fixed`] (`pos_left.exponent`, ...): not
    /// searched, their value as a degenerate interval, never at a bound.
    #[serde(default)]
    pub fixed: Vec<String>,
}

/// Fits the 24-parameter model by simulation error: a global search
/// (differential evolution, seeded, thread-count independent) in the
/// coordinates of the module docs for each candidate delay, a
/// Levenberg-Marquardt polish of the best, then 95 % intervals from the
/// Jacobian of the residuals with a sandwich covariance clustered over blocks
/// of `settings.cluster` periods (simulation residuals are serially
/// correlated; the plain `σ² (JᵀJ)⁻¹` would be far too narrow), mapped to the
/// 24 parameters by the delta method. `start` (e.g. a one-step fit) seeds the
/// search. `known` is required for [`SimulationObjective::ClosedLoop`].
pub fn fit_simulation(
    data: &VelocityLoopData,
    known: Option<&KnownLoop>,
    start: Option<&VelocityLoopModel>,
    settings: &SimulationSettings,
) -> Result<SimulationFit, IdentError> {
    fit_simulation_observed(data, known, start, settings, &mut |_| {})
}

/// [`fit_simulation`], telling `progress` the fraction of the global
/// searches done (0 to 1) as it goes (for a progress bar).
pub fn fit_simulation_observed(
    data: &VelocityLoopData,
    known: Option<&KnownLoop>,
    start: Option<&VelocityLoopModel>,
    settings: &SimulationSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<SimulationFit, IdentError> {
    super::check_data(data)?;
    super::check_input(data)?;
    if let Some(k) = known
        && k.reference.len() != data.w.len()
    {
        return Err(IdentError::LengthMismatch {
            first: "w".into(),
            first_len: data.w.len(),
            second: "reference".into(),
            second_len: k.reference.len(),
        });
    }
    if settings.objective == SimulationObjective::ClosedLoop && known.is_none() {
        return Err(IdentError::unidentifiable(
            "the closed-loop objective needs the controller and its reference (a known loop)",
        ));
    }
    if let SimulationObjective::Segmented { length } = settings.objective
        && length < 2
    {
        return Err(IdentError::setting(
            "segment",
            length as f64,
            "must be at least 2 periods",
        ));
    }
    if settings.max_delay > 7 || settings.delay.is_some_and(|d| d > 7) {
        return Err(IdentError::setting(
            "delay",
            settings.delay.unwrap_or(settings.max_delay) as f64,
            "must be at most 7 periods",
        ));
    }
    if !(settings.stribeck_reach.is_finite() && settings.stribeck_reach > 0.0) {
        return Err(IdentError::setting(
            "stribeck_reach",
            settings.stribeck_reach,
            "must be finite and positive",
        ));
    }
    let reduced = Reduced::new(&settings.fixed.values()?);
    let bounds = search_bounds(data, settings, &reduced)?;
    let x0 = start.map(|m| {
        let mut x = reduced.reduce(&to_coordinates(&m.to_array()));
        bounds.clamp(&mut x);
        x
    });
    let delays: Vec<usize> = match settings.delay {
        Some(d) => vec![d],
        None => (0..=settings.max_delay).collect(),
    };
    let problem_at = |delay: usize| SimulationProblem {
        data,
        known,
        objective: settings.objective,
        delay,
        bounds: bounds.clone(),
        reduced: &reduced,
    };
    // Each candidate delay: a global search (differential evolution,
    // current-to-best, a small population: the cost is smooth enough away
    // from the optimum's neighbourhood) and a Levenberg-Marquardt polish,
    // so that the delays are compared at their optima.
    let total = settings.evaluations.max(1) as f64;
    let mut done = 0u64;
    let mut search = |delay: usize, evaluations: u64, start: Option<Vec<f64>>| {
        let p = problem_at(delay);
        let de = DifferentialEvolution {
            seed: settings.seed.wrapping_add(delay as u64),
            population: 48,
            strategy: DeStrategy::CurrentToBest1Bin,
            ..DifferentialEvolution::default()
        };
        let before = done;
        let observer = |pr: &crate::optimize::Progress<'_>| {
            progress(((before + pr.evaluations) as f64 / total).min(1.0));
            crate::optimize::Control::Continue
        };
        let mut ex = Executor::new(&p, de)
            .budget(Budget::evaluations(evaluations))
            .observe(1, observer);
        if let Some(s) = start {
            ex = ex.start(s);
        }
        let g = ex.run()?;
        done += evaluations;
        let lm = Executor::new(&p, LevenbergMarquardt::default())
            .start(g.x.clone())
            .budget(Budget::iterations(settings.polish_iterations))
            .run()?;
        let evaluations = g.evaluations + lm.evaluations;
        Ok::<_, IdentError>(if lm.cost < g.cost {
            (lm.x, lm.cost, evaluations)
        } else {
            (g.x, g.cost, evaluations)
        })
    };
    let budget = settings.evaluations / delays.len().max(1) as u64;
    let results: Vec<(usize, Vec<f64>, f64, u64)> = delays
        .iter()
        .map(|&d| search(d, budget.max(200), x0.clone()).map(|(x, c, e)| (d, x, c, e)))
        .collect::<Result<_, _>>()?;
    let evaluations: u64 = results.iter().map(|r| r.3).sum();
    let rmse_by_delay: Vec<(usize, f64)> = results.iter().map(|r| (r.0, r.2)).collect();
    let Some((delay, y, cost, _)) = results.into_iter().min_by(|a, b| a.2.total_cmp(&b.2)) else {
        return Err(IdentError::unidentifiable("no candidate delay"));
    };
    let problem = problem_at(delay);
    let mut evaluations = evaluations;
    let clusters = problem.clusters(settings.cluster);
    let iv = identifiable_intervals(&problem, &y, &clusters);
    evaluations += iv.evaluations;
    let x = reduced.expand(&y);
    let p = to_parameters(&x);
    let model = VelocityLoopModel::from_array(&p, data.ke)?;
    // The map's Jacobian in the searched coordinates: a parameter that
    // depends on fixed coordinates only has a zero row, hence its value as
    // its interval.
    let jm = reduced.map_jacobian(&y);
    let dim = reduced.free.len();
    // The 24 parameters with an unidentified coordinate at each of its two
    // bounds (the map is monotone in each coordinate): the range it allows,
    // exactly rather than by the map's linearization (a log-scaled Stribeck
    // velocity reaches far more on one side).
    let at_bounds: Vec<Option<[[f64; 24]; 2]>> = (0..dim)
        .map(|a| {
            (!iv.kept[a]).then(|| {
                [bounds.lower()[a], bounds.upper()[a]].map(|v| {
                    let mut z = y.clone();
                    z[a] = v;
                    to_parameters(&reduced.expand(&z))
                })
            })
        })
        .collect();
    let ci95: Vec<[f64; 2]> = (0..24)
        .map(|j| {
            let g = &jm[j];
            // A parameter that depends on an unidentified coordinate ranges
            // over what that coordinate's bound allows.
            let (mut lo, mut hi) = (p[j], p[j]);
            let mut var = 0.0;
            for a in 0..dim {
                if g[a] == 0.0 {
                    continue;
                }
                if iv.kept[a] {
                    for b in 0..dim {
                        if iv.kept[b] {
                            var += g[a] * iv.covariance[a * dim + b] * g[b];
                        }
                    }
                } else if let Some([low, high]) = &at_bounds[a] {
                    let (dl, dh) = (low[j] - p[j], high[j] - p[j]);
                    lo += dl.min(dh).min(0.0);
                    hi += dl.max(dh).max(0.0);
                }
            }
            let h = iv.quantile * var.max(0.0).sqrt();
            // Levels, viscous coefficients and curve shapes are physical
            // only where non-negative (the model rejects them otherwise).
            let name = VelocityLoopModel::PARAMETER_NAMES[j];
            let floor = if name.contains('.') {
                0.0
            } else {
                f64::NEG_INFINITY
            };
            [(lo - h).max(floor), hi + h]
        })
        .collect();
    Ok(SimulationFit {
        fit: VelocityLoopFit {
            parameters: VelocityLoopModel::PARAMETER_NAMES
                .iter()
                .zip(p)
                .map(|(n, v)| ((*n).to_owned(), v))
                .collect(),
            ci95,
            one_step_rmse: f64::NAN,
            evaluations,
            clamped: Vec::new(),
            model: Some(model),
        },
        rmse: cost,
        delay,
        rmse_by_delay,
        ci_method: iv.method,
        warnings: iv.warnings,
        at_bounds: iv.at_bounds,
        fixed: {
            let names = coordinate_names();
            (0..DIM)
                .filter(|i| !reduced.free.contains(i))
                .filter_map(|i| names.get(i).cloned())
                .collect()
        },
    })
}

/// RMSE of `model` replayed in closed loop with the known controller (input
/// delay `delay` periods) against the measured rate `w`, deg/s.
pub fn closed_loop_rmse(
    model: &VelocityLoopModel,
    known: &KnownLoop,
    w: &[f64],
    ts: f64,
    delay: usize,
) -> f64 {
    let n = known.reference.len().min(w.len());
    let mut r = vec![0.0; n];
    replay(model, known, &w[..n], ts, delay, &mut r);
    (r.iter().map(|e| e * e).sum::<f64>() / n.max(1) as f64).sqrt()
}

/// The closed-loop replay of `model`: the model's rate at each period, deg/s
/// (for plots of the fit against the measurement).
pub fn closed_loop_response(
    model: &VelocityLoopModel,
    known: &KnownLoop,
    w: &[f64],
    ts: f64,
    delay: usize,
) -> Vec<f64> {
    let n = known.reference.len().min(w.len());
    let mut r = vec![0.0; n];
    replay(model, known, &w[..n], ts, delay, &mut r);
    r.iter().zip(w).map(|(e, wk)| e + wk).collect()
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the values compared are copies, not computations
mod tests;
