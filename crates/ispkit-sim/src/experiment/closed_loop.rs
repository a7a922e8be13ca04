//! The closed loop of one experiment, period by period: the truth measured,
//! the sensors read (gyro, resolvers and their converters, rate estimates,
//! faults), the controller updated. The controller's mode makes it the PI
//! loop of Fig. 1, the PI + NFFCS loop of Fig. 3 or the MRAC loop of Fig. 5;
//! the plant's integration over the period is the batch's, in
//! [`Experiment::run_batch`](super::Experiment::run_batch).

use ispkit_core::adaptive_law::AdaptiveLaw;
use ispkit_core::controller::{Controller, Measurements, Mode};
use ispkit_core::friction::ImprovedStribeckConfig;
use ispkit_core::isolation::IsolationMeter;
use ispkit_core::math::RAD_PER_DEG;
use rand_chacha::ChaCha8Rng;

use super::{CHANNELS, Experiment, Row, S0Accumulator, Signals, SimResult};
use crate::converter::Converter;
use crate::environment::{EnvironmentDraw, Stream, Streams};
use crate::faults::ActiveFaults;
use crate::sensors::{Gyro, RateEstimator, Resolver};
use crate::table::Table;

/// What one lane sees at the start of period `k`.
pub(super) struct Period {
    pub(super) k: usize,
    pub(super) t: f64,
    /// Carrier azimuth rate, rad/s.
    pub(super) w_turb: f64,
    /// True payload inertial rate, rad/s.
    pub(super) w1: f64,
    /// True relative rate, rad/s.
    pub(super) w2: f64,
    /// IAG angle, rad.
    pub(super) theta: f64,
    /// OAG angle, rad.
    pub(super) theta_oag: f64,
    /// OAG rate relative to the carrier, rad/s.
    pub(super) oag_rate: f64,
    pub(super) theta_e: f64,
    pub(super) theta_big_e: f64,
    /// The velocity-loop reference, deg/s, when it varies.
    pub(super) reference: Option<f64>,
}

/// One experiment of a batch: everything of it but the plant's state.
pub(super) struct LaneRun {
    pub(super) index: u64,
    pub(super) seed: u64,
    pub(super) draw: EnvironmentDraw,
    pub(super) gyro_rng: ChaCha8Rng,
    pub(super) resolver_rngs: [ChaCha8Rng; 4],
    pub(super) controller: Controller<ImprovedStribeckConfig>,
    pub(super) gyro: Gyro,
    pub(super) resolvers: [Resolver; 4],
    /// When the plant state became non-finite, s, and which variables:
    /// the lane's periods stop there.
    pub(super) diverged: Option<(f64, String)>,
    /// The OAG, IEG and OEG resolvers' last `(input bits, reading)`, kept
    /// when they are noise-free: a reading is then a function of the angle
    /// alone, and these angles rarely change.
    pub(super) readings: [Option<(u64, f64)>; 3],
    pub(super) iag_rate: RateEstimator,
    pub(super) oag_rate: RateEstimator,
    /// The IAG and OAG resolvers' tracking converters, when they have one.
    pub(super) converters: [Option<Converter>; 2],
    pub(super) meter: IsolationMeter,
    pub(super) signals: Option<Table>,
    pub(super) s0_values: S0Accumulator,
    pub(super) saturated: usize,
    /// The gyro reading a hold or stuck fault keeps (its onset's), deg/s.
    pub(super) gyro_held: f64,
}

impl LaneRun {
    pub(super) fn new(e: &Experiment, index: u64, seed: u64, record: bool) -> LaneRun {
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
    pub(super) fn period<const FAULTS: bool, const OBSERVE: bool>(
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

    pub(super) fn finish(self, e: &Experiment) -> SimResult {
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
