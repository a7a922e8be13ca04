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

use ispkit_core::adaptive_law::AdaptiveLaw;
use ispkit_core::controller::{Controller, Measurements, Mode};
use ispkit_core::friction::ImprovedStribeckConfig;
use ispkit_core::isolation::{IsolationConfig, IsolationMeter, IsolationParams};
use ispkit_core::math::RAD_PER_DEG;
use serde::{Deserialize, Serialize};

use rand_chacha::ChaCha8Rng;

use crate::carrier::{Carrier, CarrierLanes, Elevation};
use crate::converter::{Converter, ConverterGroup};
use crate::environment::{EnvironmentDraw, EnvironmentParams, Stream, Streams, experiment_seed};
use crate::error::SimError;
use crate::faults::{ActiveFaults, FaultSchedule};
use crate::plant::{LaneInputs, PlantConfig, PlantLanes, PlantScales, Substep};
use crate::scenario::{CompensatorParams, Scenario, Topology};
use crate::sensors::{
    Gyro, GyroConfig, RateEstimator, RateEstimatorConfig, Resolver, ResolverConfig,
};
use crate::table::Table;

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
        let resolvers = [
            s.sensors
                .iag_resolver
                .try_build_at("sensors.iag_resolver", h)?,
            s.sensors
                .oag_resolver
                .try_build_at("sensors.oag_resolver", h)?,
            s.sensors
                .ieg_resolver
                .try_build_at("sensors.ieg_resolver", h)?,
            s.sensors
                .oeg_resolver
                .try_build_at("sensors.oeg_resolver", h)?,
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
        let settle = crate::error::non_negative("metric.settle", s.metric.settle)?;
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
            for (l, lane) in lanes.iter_mut().enumerate() {
                if lane.diverged.is_none()
                    && let Some(what) = non_finite(&state, l)
                {
                    lane.diverged = Some(((k + 1) as f64 * ts, what));
                    diverged += 1;
                }
            }
        }
        lanes.map(|lane| lane.finish(self))
    }
}

/// The non-finite (NaN or infinite) state variables of lane `l`, as
/// `name = value` (`w_payload = NaN, twist = inf`); `None` when all are finite.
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

/// What one lane sees at the start of period `k`.
struct Period {
    k: usize,
    t: f64,
    /// Carrier azimuth rate, rad/s.
    w_turb: f64,
    /// True payload inertial rate, rad/s.
    w1: f64,
    /// True relative rate, rad/s.
    w2: f64,
    /// IAG angle, rad.
    theta: f64,
    /// OAG angle, rad.
    theta_oag: f64,
    /// OAG rate relative to the carrier, rad/s.
    oag_rate: f64,
    theta_e: f64,
    theta_big_e: f64,
    /// The velocity-loop reference, deg/s, when it varies.
    reference: Option<f64>,
}

/// One experiment of a batch: everything of it but the plant's state.
struct LaneRun {
    index: u64,
    seed: u64,
    draw: EnvironmentDraw,
    gyro_rng: ChaCha8Rng,
    resolver_rngs: [ChaCha8Rng; 4],
    controller: Controller<ImprovedStribeckConfig>,
    gyro: Gyro,
    resolvers: [Resolver; 4],
    /// When the plant state became non-finite, s, and which variables:
    /// the lane's periods stop there.
    diverged: Option<(f64, String)>,
    /// The OAG, IEG and OEG resolvers' last `(input bits, reading)`, kept
    /// when they are noise-free: a reading is then a function of the angle
    /// alone, and these angles rarely change.
    readings: [Option<(u64, f64)>; 3],
    iag_rate: RateEstimator,
    oag_rate: RateEstimator,
    /// The IAG and OAG resolvers' tracking converters, when they have one.
    converters: [Option<Converter>; 2],
    meter: IsolationMeter,
    signals: Option<Table>,
    s0_values: S0Accumulator,
    saturated: usize,
    /// The gyro reading a hold or stuck fault keeps (its onset's), deg/s.
    gyro_held: f64,
}

impl LaneRun {
    fn new(e: &Experiment, index: u64, seed: u64, record: bool) -> LaneRun {
        let streams = Streams::new(seed);
        let draw = streams.draw_environment(&e.environment);
        let controller = e.controller.clone();
        let mut gyro = Gyro::new(e.gyro);
        gyro.set_bias(e.gyro.bias() + draw.gyro_bias);
        let signals = record.then(|| {
            let mut t = Table::with_columns(&CHANNELS.map(|c| c.0));
            t.reserve(e.periods);
            t
        });
        let s0_values = S0Accumulator::default();
        LaneRun {
            index,
            seed,
            draw,
            gyro_rng: streams.rng(Stream::Gyro),
            resolver_rngs: [
                streams.rng(Stream::ResolverIag),
                streams.rng(Stream::ResolverOag),
                streams.rng(Stream::ResolverIeg),
                streams.rng(Stream::ResolverOeg),
            ],
            controller,
            gyro,
            resolvers: e.resolvers.map(Resolver::new),
            readings: [None; 3],
            iag_rate: RateEstimator::new(e.iag_rate),
            oag_rate: RateEstimator::new(e.oag_rate),
            converters: [0, 1].map(|i| e.resolvers[i].converter().map(|c| Converter::new(*c))),
            meter: IsolationMeter::new(e.isolation),
            signals,
            s0_values,
            saturated: 0,
            gyro_held: 0.0,
            diverged: None,
        }
    }

    /// Steps 2-4 of a period: the truth measured, the sensors read, the
    /// controller updated; returns the voltage to hold, V.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn period<const FAULTS: bool, const OBSERVE: bool>(
        &mut self,
        e: &Experiment,
        p: &Period,
        tracking: bool,
        ideal_observer: bool,
        faults: Option<&ActiveFaults>,
        lane: usize,
        observe: &mut impl FnMut(usize, &Row),
    ) -> f64 {
        let w1 = p.w1;
        let w_deg = p.w_turb / RAD_PER_DEG;
        let w1_deg = w1 / RAD_PER_DEG;
        let w2_deg = p.w2 / RAD_PER_DEG;
        let residual = if tracking { w2_deg + w_deg } else { w1_deg };
        self.meter.update(residual, w_deg);
        // Sensors.
        let mut w1_gyro = self.draw.gyro_scale * self.gyro.read(w1, &mut self.gyro_rng);
        let [r_iag, r_oag, r_ieg, r_oeg] = &mut self.resolver_rngs;
        let [iag, oag, ieg, oeg] = &mut self.resolvers;
        let [m_oag, m_ieg, m_oeg] = &mut self.readings;
        let [c_iag, c_oag] = &mut self.converters;
        let mut theta2 = match c_iag {
            Some(c) => c.angle_word(p.theta, iag.config().offset()),
            None => iag.read(p.theta, r_iag),
        };
        let mut theta_oag = match c_oag {
            Some(c) => c.angle_word(p.theta_oag, oag.config().offset()),
            None => read_memo(oag, m_oag, p.theta_oag, r_oag),
        };
        let mut theta_e_m = read_memo(ieg, m_ieg, p.theta_e, r_ieg);
        let mut theta_big_e_m = read_memo(oeg, m_oeg, p.theta_big_e, r_oeg);
        if FAULTS && let Some(f) = faults {
            // The sensors' own state and noise streams run on as without the
            // fault; only the readings the controller gets are faulty.
            if let Some((g, first)) = f.gyro {
                if first {
                    self.gyro_held = w1_gyro;
                }
                w1_gyro = g.apply(w1_gyro, self.gyro_held, f.spike);
            }
            for (reading, jump) in [
                &mut theta2,
                &mut theta_oag,
                &mut theta_e_m,
                &mut theta_big_e_m,
            ]
            .into_iter()
            .zip(f.resolver)
            {
                if jump != 0.0 {
                    *reading = crate::sensors::wrap_deg(*reading + jump);
                }
            }
        }
        let w2_hat = match &self.converters[0] {
            Some(c) if self.iag_rate.config().is_converter() => c.velocity_word(),
            _ => self.iag_rate.update(theta2, w2_deg),
        };
        let w2a_hat = match &self.converters[1] {
            Some(c) if self.oag_rate.config().is_converter() => c.velocity_word(),
            _ => self.oag_rate.update(theta_oag, p.oag_rate / RAD_PER_DEG),
        };
        let m = Measurements {
            w1: w1_gyro,
            w2: w2_hat,
            theta2,
            theta_e: theta_e_m,
            theta_big_e: theta_big_e_m,
            w2a: w2a_hat,
        };
        if let Some(r) = p.reference {
            self.controller.set_reference(r);
        }
        let w_obs = ideal_observer.then_some(w_deg);
        let out = self.controller.update(&m, w_obs);
        if out.status.contains(ispkit_core::Status::SATURATED) {
            self.saturated += 1;
        }
        if self.controller.mode() == Mode::Mrac && p.k >= e.isolation.settle() {
            self.s0_values.push(out.s0);
        }
        if OBSERVE || self.signals.is_some() {
            let row = [
                p.t,
                w_deg,
                w1_deg,
                w1_gyro,
                w2_deg,
                w2_hat,
                w2a_hat,
                theta2,
                out.v,
                out.u,
                out.ff,
                out.w_obs,
                out.s0,
                f64::from(out.status.bits()),
                out.fallback,
                if self.controller.mode() == Mode::Mrac {
                    self.controller.mrac().law().gain()
                } else {
                    0.0
                },
            ];
            if let Some(sig) = self.signals.as_mut() {
                sig.push_row(&row);
            }
            if OBSERVE {
                observe(lane, &row);
            }
        }
        out.v
    }

    fn finish(self, e: &Experiment) -> SimResult {
        let ts = e.plant.ts();
        let iso = self.meter.report();
        let settle_s = e.isolation.settle() as f64 * ts;
        let samples = iso.as_ref().map_or(0, |i| i.samples);
        SimResult {
            index: self.index,
            seed: self.seed,
            isolation_percent: iso.as_ref().map_or(f64::NAN, |i| i.percent()),
            rms_percent: iso
                .as_ref()
                .and_then(|i| i.rms_ratio)
                .map_or(f64::NAN, |r| 100.0 * r),
            max_residual_deg_s: self.meter.max_w1(),
            max_turbulence_deg_s: self.meter.max_w(),
            settle_s,
            window_end_s: settle_s + samples as f64 * ts,
            samples,
            saturated_fraction: self.saturated as f64 / e.periods as f64,
            s0: self.s0_values.statistics(),
            environment: self.draw,
            diverged_at_s: self.diverged.as_ref().map(|d| d.0),
            diverged_state: self.diverged.map(|d| d.1),
            signals: self.signals.map(|table| Signals { table }),
        }
    }
}

/// `resolver.read(angle, rng)`, from `memo` when the resolver is noise-free
/// and the angle is the last one (bit for bit): the same reading.
#[inline(always)]
fn read_memo(
    resolver: &mut Resolver,
    memo: &mut Option<(u64, f64)>,
    angle: f64,
    rng: &mut ChaCha8Rng,
) -> f64 {
    if resolver.config().noise_std() > 0.0 {
        return resolver.read(angle, rng);
    }
    match *memo {
        Some((bits, reading)) if bits == angle.to_bits() => reading,
        _ => {
            let reading = resolver.read(angle, rng);
            *memo = Some((angle.to_bits(), reading));
            reading
        }
    }
}

/// Section IV.F's statistics of `s0`, accumulated one value at a time: the
/// memory of a run does not grow with its length. The mean is the plain sum
/// divided by the count (as [`s0_statistics`]); the spread is Welford's
/// running sum of squared deviations, `normalized_std = sqrt(M2 / n) /
/// |mean|` (the two-pass value within a few roundings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct S0Accumulator {
    n: u64,
    sum: f64,
    max: f64,
    min: f64,
    running_mean: f64,
    m2: f64,
}

impl Default for S0Accumulator {
    fn default() -> Self {
        S0Accumulator {
            n: 0,
            sum: 0.0,
            max: f64::NEG_INFINITY,
            min: f64::INFINITY,
            running_mean: 0.0,
            m2: 0.0,
        }
    }
}

impl S0Accumulator {
    /// Counts one value.
    #[inline]
    pub fn push(&mut self, v: f64) {
        self.n += 1;
        self.sum += v;
        self.max = self.max.max(v);
        self.min = self.min.min(v);
        let d = v - self.running_mean;
        self.running_mean += d / self.n as f64;
        self.m2 += d * (v - self.running_mean);
    }

    /// The statistics of the values so far; `None` before the first.
    pub fn statistics(&self) -> Option<S0Statistics> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        let mean = self.sum / n;
        Some(S0Statistics {
            max: self.max,
            min: self.min,
            range: self.max - self.min,
            mean,
            normalized_std: (self.m2 / n).sqrt() / mean.abs(),
        })
    }
}

/// Section IV.F's statistics of `s0`, in two passes over `values`.
pub fn s0_statistics(values: &[f64]) -> Option<S0Statistics> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v / mean - 1.0).powi(2)).sum::<f64>() / n;
    Some(S0Statistics {
        max,
        min,
        range: max - min,
        mean,
        normalized_std: var.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_s0_statistics_agree_with_two_passes() {
        // s0 near 0.3 with a small ripple and a slow trend, as in a run.
        let values: Vec<f64> = (0..200_000)
            .map(|k| {
                let t = f64::from(k) * 1e-3;
                0.3 + 0.01 * (7.0 * t).sin() + 1e-4 * t
            })
            .collect();
        let mut acc = S0Accumulator::default();
        assert!(acc.statistics().is_none());
        values.iter().for_each(|v| acc.push(*v));
        let a = acc.statistics().unwrap();
        let b = s0_statistics(&values).unwrap();
        assert_eq!(a.max.to_bits(), b.max.to_bits());
        assert_eq!(a.min.to_bits(), b.min.to_bits());
        assert_eq!(a.mean.to_bits(), b.mean.to_bits());
        let rel = (a.normalized_std - b.normalized_std).abs() / b.normalized_std;
        assert!(rel < 1e-10, "{} vs {}", a.normalized_std, b.normalized_std);
        // The accumulator holds six numbers whatever the count.
        assert!(std::mem::size_of::<S0Accumulator>() <= 48);
    }
}
