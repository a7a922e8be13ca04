//! One experiment: a scenario built once, run for a seed.
//!
//! At each control period `k` (time `t = k ts`), in this order:
//! 1. the carrier rates at the period's RK4 stage times, the elevation angles;
//! 2. the truth at the period start: `w1`, `w2`, `w` (recorded, and measured
//!    by the isolation meter for `t >= settle`);
//! 3. the sensors: gyro, resolvers, rate estimates;
//! 4. the controller's update, giving the voltage `v`;
//! 5. the plant over the period with `v` held.
//!
//! Experiments run in batches ([`Experiment::run_batch`]): one pass over the
//! periods does steps 1-5 for every lane, steps 2-4 lane by lane with each
//! lane's own blocks, step 5 for all lanes at once (the plant's lock-step
//! integrator, vectorized over the lanes). A single run is a batch of one.
//! A lane's result never depends on the other lanes or the batch size.

use std::path::Path;

use ispkit_core::controller::Controller;
use ispkit_core::friction::ImprovedStribeckConfig;
use ispkit_core::isolation::{IsolationConfig, IsolationParams};
use ispkit_core::math::RAD_PER_DEG;
use serde::{Deserialize, Serialize};

use crate::carrier::{Carrier, CarrierLanes, Elevation};
use crate::converter::ConverterGroup;
use crate::environment::{EnvironmentDraw, EnvironmentParams, experiment_seed};
use crate::error::SimError;
use crate::faults::{ActiveFaults, FaultSchedule};
use crate::plant::{LaneInputs, PlantConfig, PlantLanes, PlantScales, Substep};
use crate::scenario::{CompensatorParams, Scenario, Topology};
use crate::sensors::{GyroConfig, RateEstimatorConfig, ResolverConfig, ResolverParams};
use crate::table::Table;

mod closed_loop;
mod s0;

use closed_loop::{LaneRun, Period};
pub use s0::{S0Accumulator, s0_statistics};

/// The recorded signals of a run, one value per control period.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Signals {
    table: Table,
}

/// Names of the recorded channels, in order, with units.
pub const CHANNELS: [(&str, &str); 16] = [
    ("t", "s"),
    ("w", "deg/s: carrier azimuth turbulence"),
    ("w1", "deg/s: payload inertial rate (truth)"),
    ("w1_gyro", "deg/s: gyro reading"),
    ("w2", "deg/s: IAG rate relative to its mount (truth)"),
    (
        "w2_hat",
        "deg/s: IAG rate relative to the OAG, from its resolver",
    ),
    (
        "w2a_hat",
        "deg/s: OAG rate relative to the carrier, from its resolver",
    ),
    ("theta2", "deg: IAG angle from the resolver"),
    ("v", "V: control voltage"),
    ("u", "deg/s: MRAC command (u_ref without MRAC)"),
    ("ff", "V: friction feed-forward"),
    ("w_obs", "deg/s: observed turbulence"),
    ("s0", "adaptive parameter"),
    ("status", "flags of the controller's blocks"),
    (
        "fallback",
        "weight of the supervisor's fallback loop, 0 to 1 (0: MRAC drives)",
    ),
    (
        "gain",
        "adaptive law's gain: rho of the PA, (deg/s)^2, or P of the RLS, (deg/s)^-2 (0 without MRAC)",
    ),
];

/// One period's signals, in the order of [`CHANNELS`].
pub type Row = [f64; CHANNELS.len()];

/// Where a run's recorded periods go as they are produced, one row (in the
/// order of [`CHANNELS`]) per control period, from `t = 0` on: a file being
/// written, a counter, a decimator. The run hands every period to it and
/// keeps none, so that a recording's memory is the recorder's, whatever the
/// run's length ([`Experiment::run_batch_recorded`],
/// [`run_campaign_recorded`](crate::campaign::run_campaign_recorded)).
pub trait Recorder {
    /// Takes the row of one period. A recorder that fails (a full disk)
    /// keeps its failure and reports it when it is closed.
    fn record(&mut self, row: &Row);
}

impl<F: FnMut(&Row)> Recorder for F {
    fn record(&mut self, row: &Row) {
        self(row);
    }
}

/// A recorder that may be absent: `None` records nothing.
impl<R: Recorder> Recorder for Option<R> {
    fn record(&mut self, row: &Row) {
        if let Some(r) = self {
            r.record(row);
        }
    }
}

impl Signals {
    /// The signals as a table (columns as [`CHANNELS`]).
    pub fn table(&self) -> &Table {
        &self.table
    }
}

/// Statistics of the adaptive parameter over the isolation window
/// (Section IV.F).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct S0Statistics {
    /// Largest `s0`.
    #[serde(with = "crate::serde_nan")]
    pub max: f64,
    /// Smallest `s0`.
    #[serde(with = "crate::serde_nan")]
    pub min: f64,
    /// `max - min`.
    #[serde(with = "crate::serde_nan")]
    pub range: f64,
    /// Mean of `s0`.
    #[serde(with = "crate::serde_nan")]
    pub mean: f64,
    /// Standard deviation of `s0 / mean(s0)` (the paper's "normalized to the
    /// same mean of 1"); infinite in magnitude when the mean is 0.
    #[serde(with = "crate::serde_nan")]
    pub normalized_std: f64,
}

/// The outcome of one experiment.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimResult {
    /// Index of the experiment in its campaign.
    pub index: u64,
    /// The experiment's seed.
    pub seed: u64,
    /// Isolation, Eq. (1), in percent.
    #[serde(with = "crate::serde_nan")]
    pub isolation_percent: f64,
    /// RMS ratio of the residual rate to the turbulence, percent.
    #[serde(with = "crate::serde_nan")]
    pub rms_percent: f64,
    /// Largest residual rate in the window, deg/s.
    #[serde(with = "crate::serde_nan")]
    pub max_residual_deg_s: f64,
    /// Largest turbulence rate in the window, deg/s.
    #[serde(with = "crate::serde_nan")]
    pub max_turbulence_deg_s: f64,
    /// Start of the isolation window, s.
    #[serde(with = "crate::serde_nan")]
    pub settle_s: f64,
    /// End of the isolation window, s.
    #[serde(with = "crate::serde_nan")]
    pub window_end_s: f64,
    /// Samples in the window.
    pub samples: usize,
    /// Fraction of periods with the control voltage at its bound.
    #[serde(with = "crate::serde_nan")]
    pub saturated_fraction: f64,
    /// `s0` statistics (MRAC only).
    pub s0: Option<S0Statistics>,
    /// The environment this experiment drew.
    pub environment: EnvironmentDraw,
    /// When the plant state became non-finite (NaN or infinite), s: the
    /// experiment ended there, and its statistics cover the periods before.
    /// `None` for a run that stayed finite: then absent from the summary,
    /// which is the summary of earlier releases.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_at_s: Option<f64>,
    /// The non-finite state variables at [`SimResult::diverged_at_s`]
    /// (`w_payload = NaN, twist = inf`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diverged_state: Option<String>,
    /// The recorded signals, when asked for.
    #[serde(skip)]
    pub signals: Option<Signals>,
}

/// A scenario, validated and built: ready to run any number of experiments.
#[derive(Debug, Clone)]
pub struct Experiment {
    scenario: Scenario,
    periods: usize,
    plant: PlantConfig,
    carrier: Carrier,
    reference: Option<crate::carrier::Profile>,
    elevation: Elevation,
    gyro: GyroConfig,
    resolvers: [ResolverConfig; 4],
    iag_rate: RateEstimatorConfig,
    oag_rate: RateEstimatorConfig,
    controller: Controller<ImprovedStribeckConfig>,
    isolation: IsolationConfig,
    environment: EnvironmentParams,
    faults: FaultSchedule,
}

impl Experiment {
    /// Validates and builds `scenario`; relative paths in it are resolved
    /// against `base_dir` (the scenario file's folder).
    pub fn new(scenario: &Scenario, base_dir: &Path) -> Result<Experiment, SimError> {
        let s = scenario;
        let periods = s.periods()?;
        let ts = s.timing.ts;
        let plant = s.plant.try_build("plant", ts, s.timing.substeps)?;
        let mut carrier = s.carrier.try_build("carrier", base_dir)?;
        carrier.prepare(0.5 * ts / f64::from(s.timing.substeps), plant.stage_count());
        let elevation = s.elevation.try_build("elevation")?;
        let reference = match &s.reference {
            Some(r) => Some(r.try_build("reference", base_dir)?),
            None => None,
        };
        let gyro = s
            .sensors
            .gyro
            .try_build("sensors.gyro", ts, s.timing.substeps)?;
        let h = ts / f64::from(s.timing.substeps);
        let resolver =
            |name: &str, p: &ResolverParams| p.try_build_at(&format!("sensors.{name}"), h);
        let resolvers = [
            resolver("iag_resolver", &s.sensors.iag_resolver)?,
            resolver("oag_resolver", &s.sensors.oag_resolver)?,
            resolver("ieg_resolver", &s.sensors.ieg_resolver)?,
            resolver("oeg_resolver", &s.sensors.oeg_resolver)?,
        ];
        let iag_rate = s.sensors.iag_rate.try_build("sensors.iag_rate", ts)?;
        let oag_rate = s.sensors.oag_rate.try_build("sensors.oag_rate", ts)?;
        for (rate, resolver, key, table) in [
            (
                &iag_rate,
                &resolvers[0],
                "sensors.iag_rate.kind",
                "sensors.iag_resolver",
            ),
            (
                &oag_rate,
                &resolvers[1],
                "sensors.oag_rate.kind",
                "sensors.oag_resolver",
            ),
        ] {
            if rate.is_converter() && resolver.converter().is_none() {
                return Err(SimError::invalid(
                    key,
                    format!(
                        "\"converter\" needs a converter on the resolver: add `{table}.converter`"
                    ),
                ));
            }
        }
        let compensator_params = match &s.compensator {
            CompensatorParams::Curve(c) => *c,
            CompensatorParams::File(f) => crate::model::read_compensator(&base_dir.join(f))?,
        };
        let compensator = compensator_params
            .try_build()
            .map_err(|e| SimError::core("compensator.curve", e))?;
        crate::scenario::validate_controller(&s.controller, ts)?;
        let controller = s
            .controller
            .try_build(ts, compensator)
            .map_err(|e| SimError::core("controller", e))?;
        s.environment.validate("environment")?;
        if let Some(length) = s.metric.length {
            crate::error::check(
                "metric.length",
                length,
                ispkit_core::isolation::LENGTH_RANGE,
            )?;
        }
        let settle = crate::error::check(
            "metric.settle",
            s.metric.settle,
            crate::scenario::SETTLE_RANGE,
        )?;
        let isolation = IsolationParams::from_seconds(settle, s.metric.length, ts)
            .and_then(|p| p.try_build())
            .map_err(|e| SimError::core("metric", e))?;
        if isolation.settle() >= periods {
            return Err(SimError::invalid(
                "metric.settle",
                format!(
                    "{settle} s is not before the end of the run ({} s)",
                    s.timing.duration
                ),
            ));
        }
        let faults = FaultSchedule::try_build(&s.faults, ts)?;
        Ok(Experiment {
            scenario: s.clone(),
            periods,
            plant,
            carrier,
            reference,
            elevation,
            gyro,
            resolvers,
            iag_rate,
            oag_rate,
            controller,
            isolation,
            environment: s.environment.clone(),
            faults,
        })
    }

    /// The scenario this was built from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// Control periods per run.
    pub fn periods(&self) -> usize {
        self.periods
    }

    /// Seed of experiment `index` of the scenario's campaign.
    pub fn seed_of(&self, index: u64) -> u64 {
        experiment_seed(self.scenario.experiments.seed, index)
    }

    /// Runs experiment `index` (seed [`Experiment::seed_of`]); `record` keeps
    /// the signals of every period.
    pub fn run(&self, index: u64, record: bool) -> SimResult {
        self.run_seeded(index, self.seed_of(index), record)
    }

    /// Runs with an explicit seed: a batch of one ([`Experiment::run_batch`]).
    pub fn run_seeded(&self, index: u64, seed: u64, record: bool) -> SimResult {
        let [r] = self.run_batch([(index, seed)], record);
        r
    }

    /// Runs `L` experiments `(index, seed)` in lock-step: one pass over the
    /// periods advances every lane's plant together ([`PlantConfig::step_lanes`],
    /// vectorized over the lanes), each lane with its own environment, noise,
    /// sensors and controller. A lane's result is bitwise the result of
    /// running it alone, whatever the other lanes and `L`.
    pub fn run_batch<const L: usize>(&self, jobs: [(u64, u64); L], record: bool) -> [SimResult; L] {
        self.run_lanes::<L, false>(jobs, record, &mut |_, _| {})
    }

    /// Runs experiment `index` (seed [`Experiment::seed_of`]) and hands
    /// each period's signals (the values of a recorded row, [`CHANNELS`]) to
    /// `observe` instead of keeping them: for runs too long to record, whose
    /// memory then does not grow with their length.
    pub fn run_observed(&self, index: u64, mut observe: impl FnMut(&Row)) -> SimResult {
        let [r] =
            self.run_lanes::<1, true>([(index, self.seed_of(index))], false, &mut |_, row| {
                observe(row)
            });
        r
    }

    /// Runs `L` experiments `(index, seed)` in lock-step as
    /// [`Experiment::run_batch`] does, handing each period's row of lane `l`
    /// to `recorders[l]` as it is produced instead of keeping it: the
    /// memory of a run then does not grow with its length. The results
    /// (statistics, environment, divergence) are bitwise those of
    /// [`Experiment::run_batch`]; their `signals` are `None`.
    pub fn run_batch_recorded<const L: usize, R: Recorder>(
        &self,
        jobs: [(u64, u64); L],
        recorders: &mut [R; L],
    ) -> [SimResult; L] {
        self.run_lanes::<L, true>(jobs, false, &mut |l, row| {
            if let Some(r) = recorders.get_mut(l) {
                r.record(row);
            }
        })
    }

    fn run_lanes<const L: usize, const OBSERVE: bool>(
        &self,
        jobs: [(u64, u64); L],
        record: bool,
        observe: &mut impl FnMut(usize, &Row),
    ) -> [SimResult; L] {
        let ts = self.plant.ts();
        let tracking = self.scenario.topology == Topology::Tracking;
        let mut lanes = jobs.map(|(index, seed)| LaneRun::new(self, index, seed, record));
        let carriers = lanes
            .each_ref()
            .map(|lane| lane.draw.apply_to_carrier(&self.carrier));
        let carrier = CarrierLanes::new(&self.carrier, &carriers);
        let azimuth_only = carrier.azimuth_only();
        let mut state = PlantLanes::splat(&self.plant.initial_state());
        for (l, lane) in lanes.iter().enumerate() {
            let mut s = self.plant.initial_state();
            s.theta += lane.draw.initial_angle * RAD_PER_DEG;
            state.set_lane(l, &s);
        }
        // `change`: a plant-change fault's factors on friction and `K_e`.
        let scales_at = |lane: &LaneRun, t: f64, change: [f64; 2]| {
            let mut scales = PlantScales {
                friction: if lane.draw.friction_drift == 0.0 {
                    // friction_scale_at(t) exactly, without its fused multiply-add.
                    lane.draw.friction_scale
                } else {
                    lane.draw.friction_scale_at(t)
                },
                viscous: lane.draw.viscous_scale,
                ke: lane.draw.ke_scale,
                inertia: lane.draw.inertia_scale,
            };
            if change.map(f64::to_bits) != [1.0f64.to_bits(); 2] {
                scales.friction *= change[0];
                scales.ke *= change[1];
            }
            scales
        };
        let mut change = [1.0; 2];
        let mut constants = self
            .plant
            .lane_constants(&lanes.each_ref().map(|lane| scales_at(lane, 0.0, change)));
        let drifting = lanes.iter().any(|lane| lane.draw.friction_drift != 0.0);
        let stages = self.plant.stage_count();
        let mut roll = vec![[0.0f64; L]; stages];
        let mut pitch = vec![[0.0f64; L]; stages];
        let mut yaw = vec![[0.0f64; L]; stages];
        let still = vec![[0.0f64; L]; stages];
        let half_step = 0.5 * ts / f64::from(self.plant.substeps());
        let ideal_observer = self.scenario.sensors.ideal_observer;
        let gyro_dynamics = self.gyro.filter_coefficient().is_some();
        let fixed_elevation = self.elevation.is_fixed().then(|| {
            let [theta_big_e, theta_e] = self.elevation.angles(0.0);
            ([theta_big_e, theta_e], (theta_e + theta_big_e).sin_cos())
        });
        for (l, lane) in lanes.iter_mut().enumerate() {
            let s = state.lane(l);
            lane.iag_rate.preset(s.theta / RAD_PER_DEG, 0.0);
            lane.oag_rate.preset(0.0, 0.0);
            let [iag, oag] = &mut lane.converters;
            if let Some(c) = iag {
                c.preset(s.theta, 0.0);
            }
            if let Some(c) = oag {
                c.preset(s.theta_oag, 0.0);
            }
        }
        let converters =
            self.resolvers[0].converter().is_some() || self.resolvers[1].converter().is_some();
        let has_faults = !self.faults.is_empty();
        // Lanes whose plant state is no longer finite: they run no more periods.
        let mut diverged = 0;
        for (l, lane) in lanes.iter_mut().enumerate() {
            if let Some(what) = non_finite(&state, l) {
                lane.diverged = Some((0.0, what));
                diverged += 1;
            }
        }
        for k in 0..self.periods {
            if diverged == L {
                break;
            }
            let t = k as f64 * ts;
            let faults = if has_faults {
                self.faults.at(k as u64)
            } else {
                None
            };
            // The buffers start at zero; an axis at rest is never rewritten.
            carrier.fill_moving_stages(t, half_step, &mut roll, &mut pitch, &mut yaw);
            let ([theta_big_e, mut theta_e], (mut sin_el, mut cos_el)) = fixed_elevation
                .unwrap_or_else(|| {
                    let [theta_big_e, theta_e] = self.elevation.angles(t);
                    ([theta_big_e, theta_e], (theta_e + theta_big_e).sin_cos())
                });
            if has_faults {
                let now = faults.unwrap_or(ActiveFaults {
                    plant: [1.0; 2],
                    ..ActiveFaults::default()
                });
                if now.quiet {
                    for rows in [&mut roll, &mut pitch, &mut yaw] {
                        rows.iter_mut().for_each(|r| *r = [0.0; L]);
                    }
                }
                if let Some(sum) = now.elevation_sum {
                    theta_e = sum - theta_big_e;
                    (sin_el, cos_el) = sum.sin_cos();
                }
                if now.plant.map(f64::to_bits) != change.map(f64::to_bits) {
                    change = now.plant;
                    for (l, lane) in lanes.iter().enumerate() {
                        self.plant.set_lane_constants(
                            &mut constants,
                            l,
                            &scales_at(lane, t, change),
                        );
                    }
                }
            }
            if drifting && k > 0 {
                for (l, lane) in lanes.iter().enumerate() {
                    if lane.draw.friction_drift != 0.0 {
                        self.plant.set_lane_constants(
                            &mut constants,
                            l,
                            &scales_at(lane, t, change),
                        );
                    }
                }
            }
            let inputs = LaneInputs {
                yaw: if tracking { &still } else { &yaw },
                roll: if tracking { &still } else { &roll },
                pitch: if tracking { &still } else { &pitch },
                azimuth_only,
                sin_elevation: sin_el,
                cos_elevation: cos_el,
            };
            let reference = self
                .reference
                .as_ref()
                .map(|r| self.scenario.controller.u_ref + r.rate(t) / RAD_PER_DEG);
            // Truth at the period start.
            let w2 = self.plant.relative_rates(&state, &inputs);
            let w_turb = yaw.first().copied().unwrap_or([0.0; L]);
            let mut v = [0.0; L];
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.diverged.is_some() {
                    continue;
                }
                let period = Period {
                    k,
                    t,
                    w_turb: w_turb[l],
                    w1: state.w_payload[l],
                    w2: w2[l],
                    theta: state.theta[l],
                    theta_oag: state.theta_oag[l],
                    oag_rate: self.plant.oag_rate_of(state.theta[l]),
                    theta_e,
                    theta_big_e,
                    reference,
                };
                // Two copies of the lane's period: without faults, not one
                // instruction of the fault handling runs.
                v[l] = if has_faults {
                    lane.period::<true, OBSERVE>(
                        self,
                        &period,
                        tracking,
                        ideal_observer,
                        faults.as_ref(),
                        l,
                        observe,
                    )
                } else {
                    lane.period::<false, OBSERVE>(
                        self,
                        &period,
                        tracking,
                        ideal_observer,
                        None,
                        l,
                        observe,
                    )
                };
            }
            if let Some(f) = &faults
                && f.drive_offset != 0.0
            {
                // Behind the controller's bound: the plant sees it, the controller does not.
                v.iter_mut().for_each(|v| *v += f.drive_offset);
            }
            if converters {
                self.plant.step_lanes_sensed(
                    &mut state,
                    &constants,
                    &v,
                    &inputs,
                    |sub: &Substep<'_, L>| {
                        // Every lane's converters side by side (the same
                        // bits as each advanced on its own).
                        let mut group = ConverterGroup::new();
                        for (l, lane) in lanes.iter_mut().enumerate() {
                            if gyro_dynamics {
                                lane.gyro.advance(sub.w_payload[l]);
                            }
                            let [r_iag, r_oag, ..] = &mut lane.resolver_rngs;
                            let [iag, oag] = &mut lane.converters;
                            if let Some(c) = iag {
                                let z = c.draw_noise(r_iag);
                                group.push(c, sub.theta[0][l], sub.theta[1][l], z);
                            }
                            if let Some(c) = oag {
                                let z = c.draw_noise(r_oag);
                                group.push(c, sub.theta_oag[0][l], sub.theta_oag[1][l], z);
                            }
                        }
                        group.run();
                    },
                );
            } else if gyro_dynamics {
                self.plant
                    .step_lanes(&mut state, &constants, &v, &inputs, |wl: &[f64; L]| {
                        for (lane, w) in lanes.iter_mut().zip(wl) {
                            lane.gyro.advance(*w);
                        }
                    });
            } else {
                self.plant
                    .step_lanes(&mut state, &constants, &v, &inputs, |_: &[f64; L]| {});
            }
            // Only reads the state: a finite run's arithmetic is untouched.
            // The lanes are looked at one by one only when some value may be
            // non-finite.
            if may_be_non_finite(&state) {
                for (l, lane) in lanes.iter_mut().enumerate() {
                    if lane.diverged.is_none()
                        && let Some(what) = non_finite(&state, l)
                    {
                        lane.diverged = Some(((k + 1) as f64 * ts, what));
                        diverged += 1;
                    }
                }
            }
        }
        lanes.map(|lane| lane.finish(self))
    }
}

/// Whether some state variable of some lane may be NaN or infinite: false
/// only when all are finite. The variables of each lane are summed, and a
/// sum is finite only if every term is (a NaN or an infinity stays one, or
/// two opposite infinities make a NaN); a finite sum that overflowed is a
/// false alarm, which [`non_finite`] then clears lane by lane.
fn may_be_non_finite<const L: usize>(state: &PlantLanes<L>) -> bool {
    let mut sum = state.theta;
    for var in [
        &state.w_shaft,
        &state.w_payload,
        &state.twist,
        &state.current,
        &state.bristle,
        &state.theta_oag,
    ] {
        for (s, v) in sum.iter_mut().zip(var) {
            *s += v;
        }
    }
    !sum.iter().all(|s| s.is_finite())
}

/// The non-finite (NaN or infinite) state variables of lane `l`, as
/// `name = value` (`w_payload = NaN, twist = inf`); `None` when all are finite.
#[cold]
#[inline(never)]
fn non_finite<const L: usize>(state: &PlantLanes<L>, l: usize) -> Option<String> {
    let vars = [
        ("theta", state.theta[l]),
        ("w_shaft", state.w_shaft[l]),
        ("w_payload", state.w_payload[l]),
        ("twist", state.twist[l]),
        ("current", state.current[l]),
        ("bristle", state.bristle[l]),
        ("theta_oag", state.theta_oag[l]),
    ];
    if vars.iter().all(|(_, v)| v.is_finite()) {
        return None;
    }
    let bad: Vec<String> = vars
        .iter()
        .filter(|(_, v)| !v.is_finite())
        .map(|(name, v)| format!("{name} = {v}"))
        .collect();
    Some(bad.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::PlantState;
    use proptest::prelude::*;

    /// Four lanes of the state `s`.
    fn lanes(s: PlantState) -> PlantLanes<4> {
        PlantLanes::splat(&s)
    }

    /// The state variables of lane `l`, in [`non_finite`]'s order.
    fn vars(state: &mut PlantLanes<4>, l: usize) -> [&mut f64; 7] {
        [
            &mut state.theta[l],
            &mut state.w_shaft[l],
            &mut state.w_payload[l],
            &mut state.twist[l],
            &mut state.current[l],
            &mut state.bristle[l],
            &mut state.theta_oag[l],
        ]
    }

    #[test]
    fn every_non_finite_variable_of_every_lane_is_seen() {
        let names = [
            "theta",
            "w_shaft",
            "w_payload",
            "twist",
            "current",
            "bristle",
            "theta_oag",
        ];
        for l in 0..4 {
            for (i, name) in names.iter().enumerate() {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut state = lanes(PlantState::default());
                    *vars(&mut state, l)[i] = bad;
                    assert!(may_be_non_finite(&state), "lane {l} {name} = {bad}");
                    assert_eq!(
                        non_finite(&state, l),
                        Some(format!("{name} = {bad}")),
                        "lane {l}"
                    );
                    for other in (0..4).filter(|&o| o != l) {
                        assert_eq!(non_finite(&state, other), None);
                    }
                }
            }
        }
        // Opposite infinities in one lane: their sum is a NaN, still seen.
        let mut state = lanes(PlantState::default());
        state.theta[2] = f64::INFINITY;
        state.current[2] = f64::NEG_INFINITY;
        assert!(may_be_non_finite(&state));
        assert_eq!(
            non_finite(&state, 2).as_deref(),
            Some("theta = inf, current = -inf")
        );
    }

    #[test]
    fn an_overflowing_sum_of_finite_values_is_a_false_alarm_cleared_lane_by_lane() {
        let mut state = lanes(PlantState::default());
        state.theta[1] = f64::MAX;
        state.w_shaft[1] = f64::MAX;
        assert!(may_be_non_finite(&state));
        assert!((0..4).all(|l| non_finite(&state, l).is_none()));
    }

    proptest! {
        /// Finite states are never taken for non-finite ones unless their
        /// sum overflows (not within the plant's physical range).
        #[test]
        fn finite_states_are_finite(v in proptest::collection::vec(-1e300f64..1e300, 28)) {
            let mut state = lanes(PlantState::default());
            for l in 0..4 {
                for (i, x) in vars(&mut state, l).into_iter().enumerate() {
                    *x = v[7 * l + i];
                }
            }
            prop_assert!(!may_be_non_finite(&state));
            prop_assert!((0..4).all(|l| non_finite(&state, l).is_none()));
        }
    }
}
