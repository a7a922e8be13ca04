//! The carrier's turbulence observer (Section IV.B): estimates the azimuth
//! turbulence `w` that no sensor measures, as the MRAC's reference `-w_obs(k)`.
//!
//! Eq. (18), in the controller's units (rates deg/s, angles deg):
//!
//! ```text
//! w_obs = (w1 - w2_hat) / (cos th_e cos th_E - sin th_e sin th_E) - w2A_hat
//! ```
//!
//! It inverts Eq. (17) for a carrier that turns only in azimuth
//! (`w_Bx = w_By = 0`); the denominator is `cos(th_e + th_E)`, see
//! [`azimuth_coupling`]. Every measured value passes first through its own
//! first-order smoothing filter ("some filters are designed for these measured
//! values"); by default the filters are transparent.

use crate::error::{Error, Range, sample_time};
use crate::filter::{SmoothingConfig, SmoothingParams};
use crate::kinematics::azimuth_coupling;
use crate::math::{clamp, deg_to_rad};
use crate::status::Status;
use macro_rules_attribute::apply;

/// Default [`ObserverParams::min_denominator`].
pub const DEFAULT_MIN_DENOMINATOR: f64 = 0.1;
/// Default [`ObserverParams::output_bound`], deg/s.
pub const DEFAULT_OUTPUT_BOUND: f64 = 1000.0;

/// Field names of one filter's settings, as spelled in scenario files.
struct FilterNames {
    alpha: &'static str,
    cutoff_hz: &'static str,
    time_constant: &'static str,
    whole: &'static str,
}

macro_rules! filter_names {
    ($f:literal) => {
        FilterNames {
            alpha: concat!($f, ".alpha"),
            cutoff_hz: concat!($f, ".cutoff_hz"),
            time_constant: concat!($f, ".time_constant"),
            whole: $f,
        }
    };
}

fn build_filter(
    p: &SmoothingParams,
    ts: f64,
    names: &FilterNames,
) -> Result<SmoothingConfig, Error> {
    let rename = |field: &'static str| match field {
        "alpha" => names.alpha,
        "cutoff_hz" => names.cutoff_hz,
        "time_constant" => names.time_constant,
        _ => names.whole,
    };
    p.try_build(ts).map_err(|e| e.renamed(rename))
}

/// Settings of the turbulence observer.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ObserverParams {
    /// Filter on the gyro rate `w1`.
    pub w1_filter: SmoothingParams,
    /// Filter on the IAG resolver rate `w2_hat`.
    pub w2_filter: SmoothingParams,
    /// Filter on the OAG resolver rate `w2A_hat`.
    pub w2a_filter: SmoothingParams,
    /// Filter on the IEG angle `th_e`.
    pub theta_e_filter: SmoothingParams,
    /// Filter on the OEG angle `th_E`.
    pub theta_big_e_filter: SmoothingParams,
    /// Smallest `|cos(th_e + th_E)|` divided by, in `(0, 1]`. Below it the
    /// geometry is near singular: the observer divides by `±min_denominator`
    /// (sign kept) and flags [`Status::SINGULAR`].
    pub min_denominator: f64,
    /// Bound of `|w_obs|`, deg/s; beyond it the output is clipped and
    /// [`Status::SATURATED`] raised.
    pub output_bound: f64,
}

/// Accepted `min_denominator`.
pub const MIN_DENOMINATOR_RANGE: Range = Range::UNIT;
/// Accepted `output_bound`, deg/s.
pub const OUTPUT_BOUND_RANGE: Range = Range::POSITIVE;

impl ObserverParams {
    /// Eq. (18) as printed: no filters (the CLI's `--raw`), default safeguards.
    pub const RAW: ObserverParams = ObserverParams {
        w1_filter: SmoothingParams::Alpha(1.0),
        w2_filter: SmoothingParams::Alpha(1.0),
        w2a_filter: SmoothingParams::Alpha(1.0),
        theta_e_filter: SmoothingParams::Alpha(1.0),
        theta_big_e_filter: SmoothingParams::Alpha(1.0),
        min_denominator: DEFAULT_MIN_DENOMINATOR,
        output_bound: DEFAULT_OUTPUT_BOUND,
    };

    /// The same filter on all five measured values, default safeguards.
    pub fn uniform(filter: SmoothingParams) -> Self {
        ObserverParams {
            w1_filter: filter,
            w2_filter: filter,
            w2a_filter: filter,
            theta_e_filter: filter,
            theta_big_e_filter: filter,
            ..ObserverParams::RAW
        }
    }

    /// Validates and discretizes for sample time `ts` (s).
    ///
    /// A filter's error names it, e.g. `w1_filter.cutoff_hz`.
    pub fn try_build(&self, ts: f64) -> Result<ObserverConfig, Error> {
        let ts = sample_time(ts)?;
        let filters = [
            build_filter(&self.w1_filter, ts, &filter_names!("w1_filter"))?,
            build_filter(&self.w2_filter, ts, &filter_names!("w2_filter"))?,
            build_filter(&self.w2a_filter, ts, &filter_names!("w2a_filter"))?,
            build_filter(&self.theta_e_filter, ts, &filter_names!("theta_e_filter"))?,
            build_filter(
                &self.theta_big_e_filter,
                ts,
                &filter_names!("theta_big_e_filter"),
            )?,
        ];
        let min_denominator =
            MIN_DENOMINATOR_RANGE.check("min_denominator", self.min_denominator)?;
        let output_bound = OUTPUT_BOUND_RANGE.check("output_bound", self.output_bound)?;
        Ok(ObserverConfig {
            filters,
            min_denominator,
            output_bound,
        })
    }
}

impl Default for ObserverParams {
    /// [`ObserverParams::RAW`]: no smoothing.
    fn default() -> Self {
        ObserverParams::RAW
    }
}

/// One sample of the measured values, in the controller's units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObserverInput {
    /// `w1`: the IAG's inertial azimuth rate from the (flexible) rate gyro, deg/s.
    pub w1: f64,
    /// `w2_hat`: the IAG's rate relative to the IEG, from its resolver, deg/s.
    pub w2: f64,
    /// `th_e`: angle of the inner elevation gimbal (IEG), from its resolver, deg.
    pub theta_e: f64,
    /// `th_E`: angle of the outer elevation gimbal (OEG), from its resolver, deg.
    pub theta_big_e: f64,
    /// `w2A_hat = dth_A/dt`: the OAG's rate relative to the carrier, from its resolver, deg/s.
    pub w2a: f64,
}

impl ObserverInput {
    fn to_array(self) -> [f64; 5] {
        [self.w1, self.w2, self.w2a, self.theta_e, self.theta_big_e]
    }

    fn from_array(a: [f64; 5]) -> Self {
        let [w1, w2, w2a, theta_e, theta_big_e] = a;
        ObserverInput {
            w1,
            w2,
            theta_e,
            theta_big_e,
            w2a,
        }
    }
}

/// Validated observer settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverConfig {
    /// Filters on `[w1, w2, w2a, theta_e, theta_big_e]`.
    filters: [SmoothingConfig; 5],
    min_denominator: f64,
    output_bound: f64,
}

/// State of the observer: the filtered measurements and the last output.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObserverState {
    /// Filter outputs `[w1, w2, w2a, theta_e, theta_big_e]`.
    filtered: [f64; 5],
    /// Whether each filter has seen a finite sample since reset.
    primed: [bool; 5],
    /// Last output `w_obs`, deg/s.
    output: f64,
}

impl ObserverState {
    /// The filtered measurements (at rest: all 0).
    pub fn filtered(&self) -> ObserverInput {
        ObserverInput::from_array(self.filtered)
    }

    /// The last output `w_obs`, deg/s.
    pub fn output(&self) -> f64 {
        self.output
    }
}

impl ObserverConfig {
    /// Eq. (18) without filters and with the default safeguards ([`ObserverParams::RAW`]).
    pub const RAW: ObserverConfig = ObserverConfig {
        filters: [SmoothingConfig::NONE; 5],
        min_denominator: DEFAULT_MIN_DENOMINATOR,
        output_bound: DEFAULT_OUTPUT_BOUND,
    };

    /// Smallest `|cos(th_e + th_E)|` divided by.
    pub fn min_denominator(&self) -> f64 {
        self.min_denominator
    }

    /// Bound of `|w_obs|`, deg/s.
    pub fn output_bound(&self) -> f64 {
        self.output_bound
    }

    /// The smoothing factors of the filters on `w1, w2, w2a, theta_e, theta_big_e`.
    pub fn alphas(&self) -> [f64; 5] {
        self.filters.map(|f| f.alpha())
    }

    /// One sample of Eq. (18).
    ///
    /// Each measured value is smoothed by `y(k) = y(k-1) + alpha (x(k) - y(k-1))`;
    /// a filter starts at its first finite sample (no start-up transient from 0).
    /// A non-finite measured value leaves its filter holding its last value
    /// (0 before the first finite one) and the output is computed from the held
    /// values, flagged [`Status::NON_FINITE_INPUT`]. Near the singular geometry
    /// `|cos(th_e + th_E)| < min_denominator` the divisor is `±min_denominator`
    /// ([`Status::SINGULAR`]); the output is clipped to `±output_bound`
    /// ([`Status::SATURATED`]). Should the result still not be finite (values
    /// near `f64::MAX`), nothing is updated and the last output is repeated
    /// ([`Status::NON_FINITE_RESULT`]).
    #[inline]
    pub fn update(&self, state: &mut ObserverState, input: &ObserverInput) -> (f64, Status) {
        let mut status = Status::OK;
        let mut next = *state;
        let x = input.to_array();
        for (((y, primed), f), x) in next
            .filtered
            .iter_mut()
            .zip(next.primed.iter_mut())
            .zip(self.filters.iter())
            .zip(x)
        {
            if *primed || !x.is_finite() {
                status |= f.update(y, x).1;
            } else {
                *y = x;
                *primed = true;
            }
        }
        let [w1, w2, w2a, theta_e, theta_big_e] = next.filtered;
        let mut d = azimuth_coupling(deg_to_rad(theta_e), deg_to_rad(theta_big_e));
        if d.abs() < self.min_denominator {
            status |= Status::SINGULAR;
            d = if d < 0.0 {
                -self.min_denominator
            } else {
                self.min_denominator
            };
        }
        let w = (w1 - w2) / d - w2a;
        if !w.is_finite() {
            return (state.output, status | Status::NON_FINITE_RESULT);
        }
        if w.abs() > self.output_bound {
            status |= Status::SATURATED;
        }
        next.output = clamp(w, -self.output_bound, self.output_bound);
        *state = next;
        (next.output, status)
    }
}

/// The turbulence observer: configuration and state together.
///
/// ```
/// use ispkit_core::observer::{Observer, ObserverInput};
///
/// let mut obs = Observer::raw();
/// // Elevation gimbals at 10 and 20 deg: w1 = (w + w2A) cos 30 deg + w2.
/// let (w, w2a, w2) = (3.0, 0.5, -1.0);
/// let w1 = (w + w2a) * 30f64.to_radians().cos() + w2;
/// let input = ObserverInput { w1, w2, theta_e: 10.0, theta_big_e: 20.0, w2a };
/// assert!((obs.update(&input) - w).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    config: ObserverConfig,
    state: ObserverState,
    status: Status,
}

impl Observer {
    /// An observer at rest (output 0, filters unprimed).
    pub fn new(config: ObserverConfig) -> Self {
        Observer {
            config,
            state: ObserverState::default(),
            status: Status::OK,
        }
    }

    /// Eq. (18) as printed, without filters ([`ObserverConfig::RAW`]).
    pub fn raw() -> Self {
        Observer::new(ObserverConfig::RAW)
    }

    /// See [`ObserverConfig::update`]; returns `w_obs`, deg/s.
    #[inline]
    pub fn update(&mut self, input: &ObserverInput) -> f64 {
        let (w, status) = self.config.update(&mut self.state, input);
        self.status = status;
        w
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.state = ObserverState::default();
        self.status = Status::OK;
    }

    /// The last output `w_obs`, deg/s.
    pub fn output(&self) -> f64 {
        self.state.output
    }

    /// The filtered measurements the last output was computed from.
    pub fn filtered(&self) -> ObserverInput {
        self.state.filtered()
    }

    /// The configuration.
    pub fn config(&self) -> &ObserverConfig {
        &self.config
    }

    /// The state.
    pub fn state(&self) -> &ObserverState {
        &self.state
    }

    /// Flags of the last update.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::{GimbalAngles, GimbalRates, azimuth_rate_eq17};
    use proptest::prelude::*;

    const TS: f64 = 1e-3;

    fn input(w1: f64, w2: f64, theta_e: f64, theta_big_e: f64, w2a: f64) -> ObserverInput {
        ObserverInput::from_array([w1, w2, w2a, theta_e, theta_big_e])
    }

    #[test]
    fn eq18_hand_computed_value() {
        // th_e = 10, th_E = 20 deg: denominator cos 30 deg = sqrt(3)/2;
        // (5 - 1) / (sqrt(3)/2) - 0.5 = 8/sqrt(3) - 0.5.
        let mut obs = Observer::raw();
        let w = obs.update(&input(5.0, 1.0, 10.0, 20.0, 0.5));
        assert!((w - (8.0 / 3f64.sqrt() - 0.5)).abs() < 1e-14, "{w}");
        assert!(obs.status().is_ok());
        // All angles 0: w = w1 - w2 - w2A.
        let w = obs.update(&input(2.0, 0.5, 0.0, 0.0, 0.25));
        assert!((w - 1.25).abs() < 1e-15);
        // Beyond 90 deg the coupling changes sign: cos 120 deg = -1/2.
        let w = obs.update(&input(2.0, 0.5, 70.0, 50.0, 0.25));
        assert!((w - (1.5 / -0.5 - 0.25)).abs() < 1e-13);
    }

    #[test]
    fn eq18_inverts_eq17_round_trip() {
        let mut obs = Observer::raw();
        let cases = [
            (3.0, 10.0, 20.0, 0.7, -2.0, 0.4),
            (-std::f64::consts::PI, -35.0, 12.0, 0.0, 1.5, -3.0),
            (0.01, 60.0, -75.0, 10.0, 0.0, 0.0),
        ];
        for (w, th_e, th_big_e, th_a, w2, w2a) in cases {
            let angles = GimbalAngles {
                oag: 0.3,
                oeg: deg_to_rad(th_big_e),
                ieg: deg_to_rad(th_e),
                iag: deg_to_rad(th_a),
            };
            let rates = GimbalRates {
                oag: w2a,
                oeg: 5.0,
                ieg: -4.0,
                iag: w2,
            };
            // Rates in deg/s: Eq. (17) is linear in them.
            let w1 = azimuth_rate_eq17([0.0, 0.0, w], &angles, &rates);
            let est = obs.update(&input(w1, w2, th_e, th_big_e, w2a));
            assert!((est - w).abs() < 1e-12, "{est} vs {w}");
            assert!(obs.status().is_ok());
        }
    }

    #[test]
    fn singular_geometry_is_bounded_and_flagged() {
        let mut obs = Observer::raw();
        // th_e + th_E = 90 deg: divide by +0.1 instead of ~6e-17.
        let w = obs.update(&input(2.0, 1.0, 45.0, 45.0, 0.5));
        assert!(obs.status().contains(Status::SINGULAR));
        assert!((w - (1.0 / 0.1 - 0.5)).abs() < 1e-12, "{w}");
        // Just past 90 deg: cos 92 deg < 0, the sign is kept.
        let w = obs.update(&input(2.0, 1.0, 46.0, 46.0, 0.5));
        assert!(obs.status().contains(Status::SINGULAR));
        assert!((w - (1.0 / -0.1 - 0.5)).abs() < 1e-12, "{w}");
        // Equal rates at the singularity: 0 / 0.1, no NaN.
        let w = obs.update(&input(1.0, 1.0, 45.0, 45.0, 0.0));
        assert!(w.abs() < 1e-15);
        // Far from the singularity the flag clears.
        obs.update(&input(1.0, 1.0, 10.0, 10.0, 0.0));
        assert!(obs.status().is_ok());
    }

    #[test]
    fn output_is_clipped_to_its_bound() {
        let mut obs = Observer::raw();
        let w = obs.update(&input(1e6, 0.0, 0.0, 0.0, 0.0));
        assert_eq!(w.to_bits(), DEFAULT_OUTPUT_BOUND.to_bits());
        assert!(obs.status().contains(Status::SATURATED));
        let w = obs.update(&input(f64::MAX, -f64::MAX, 45.0, 45.0, 0.0));
        assert!(w.is_finite() && w.abs() <= DEFAULT_OUTPUT_BOUND);
    }

    #[test]
    fn filters_smooth_each_measured_value_hand_step() {
        let p = ObserverParams {
            w1_filter: SmoothingParams::Alpha(0.5),
            theta_e_filter: SmoothingParams::Alpha(0.25),
            ..ObserverParams::RAW
        };
        let mut obs = Observer::new(p.try_build(TS).unwrap());
        // First sample primes every filter: plain Eq. (18).
        let w = obs.update(&input(2.0, 0.0, 0.0, 0.0, 0.0));
        assert!((w - 2.0).abs() < 1e-15);
        // w1: 2 + 0.5 (4 - 2) = 3; th_e: 0 + 0.25 (40 - 0) = 10 deg;
        // th_E = 20 deg unfiltered: w = 3 / cos 30 deg.
        let w = obs.update(&input(4.0, 0.0, 40.0, 20.0, 0.0));
        assert!((w - 3.0 / (3f64.sqrt() / 2.0)).abs() < 1e-14, "{w}");
        let f = obs.filtered();
        assert!((f.w1 - 3.0).abs() < 1e-15 && (f.theta_e - 10.0).abs() < 1e-15);
        obs.reset();
        assert_eq!(obs.state(), &ObserverState::default());
    }

    #[test]
    fn non_finite_measurement_holds_its_filter() {
        let mut obs = Observer::raw();
        obs.update(&input(5.0, 1.0, 10.0, 20.0, 0.5));
        // w1 lost: its held 5 is used with the new w2 = 2.
        let w = obs.update(&input(f64::NAN, 2.0, 10.0, 20.0, 0.5));
        assert!(obs.status().contains(Status::NON_FINITE_INPUT));
        assert!((w - (3.0 / (3f64.sqrt() / 2.0) - 0.5)).abs() < 1e-14, "{w}");
        // An angle lost before any finite sample: held at its rest value 0.
        let mut obs = Observer::raw();
        let w = obs.update(&input(2.0, 1.0, f64::INFINITY, 0.0, 0.0));
        assert!(obs.status().contains(Status::NON_FINITE_INPUT));
        assert!((w - 1.0).abs() < 1e-15);
    }

    #[test]
    fn try_build_names_the_field() {
        let p = ObserverParams {
            w2_filter: SmoothingParams::Alpha(0.0),
            ..ObserverParams::RAW
        };
        crate::error::assert_out_of_range(p.try_build(TS), "w2_filter.alpha");
        let p = ObserverParams {
            theta_big_e_filter: SmoothingParams::CutoffHz(f64::NAN),
            ..ObserverParams::RAW
        };
        assert_eq!(
            p.try_build(TS),
            Err(Error::NonFinite("theta_big_e_filter.cutoff_hz"))
        );
        let p = ObserverParams {
            min_denominator: 0.0,
            ..ObserverParams::RAW
        };
        crate::error::assert_out_of_range(p.try_build(TS), "min_denominator");
        let p = ObserverParams {
            output_bound: -1.0,
            ..ObserverParams::RAW
        };
        crate::error::assert_out_of_range(p.try_build(TS), "output_bound");
        assert!(ObserverParams::RAW.try_build(0.0).is_err());
        assert_eq!(
            ObserverParams::default().try_build(TS),
            Ok(ObserverConfig::RAW)
        );
        let c = ObserverParams::uniform(SmoothingParams::Alpha(0.3))
            .try_build(TS)
            .unwrap();
        assert!(c.alphas().iter().all(|a| (a - 0.3).abs() < 1e-15));
    }

    fn any_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            -1e3..1e3f64,
        ]
    }

    proptest! {
        #[test]
        fn eq18_round_trip_for_any_regular_geometry(
            w in -100.0..100.0f64, th_e in -40.0..40.0f64, th_big_e in -40.0..40.0f64,
            w2 in -100.0..100.0f64, w2a in -100.0..100.0f64,
        ) {
            let angles = GimbalAngles {
                ieg: deg_to_rad(th_e), oeg: deg_to_rad(th_big_e), ..GimbalAngles::default()
            };
            let rates = GimbalRates { oag: w2a, iag: w2, ..GimbalRates::default() };
            let w1 = azimuth_rate_eq17([0.0, 0.0, w], &angles, &rates);
            let est = Observer::raw().update(&input(w1, w2, th_e, th_big_e, w2a));
            prop_assert!((est - w).abs() < 1e-10, "{est} vs {w}");
        }

        #[test]
        fn output_is_finite_and_bounded_for_any_input(
            xs in proptest::collection::vec(proptest::array::uniform5(any_value()), 1..100),
            alpha in 0.01..=1.0f64, bound in 1.0..1e4f64, min_den in 1e-6..=1.0f64,
        ) {
            let p = ObserverParams {
                output_bound: bound,
                min_denominator: min_den,
                ..ObserverParams::uniform(SmoothingParams::Alpha(alpha))
            };
            let mut obs = Observer::new(p.try_build(TS).unwrap());
            for [w1, w2, th_e, th_big_e, w2a] in xs {
                let w = obs.update(&input(w1, w2, th_e, th_big_e, w2a));
                prop_assert!(w.is_finite() && w.abs() <= bound);
                let f = obs.filtered().to_array();
                prop_assert!(f.iter().all(|v| v.is_finite()));
            }
        }
    }
}
