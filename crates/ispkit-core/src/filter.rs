//! Linear filters of the velocity-stabilized loop (Section II.B): the notch
//! filter against the first structural mode, and the first-order smoothing
//! filter used on the friction compensation and on the observer's inputs.

use crate::error::{Error, Range, in_open, sample_time};
use crate::math::{exp, powf, tan};
use crate::status::Status;
use macro_rules_attribute::apply;

const TWO_PI: f64 = 2.0 * core::f64::consts::PI;

/// Settings of a notch filter.
///
/// Analog prototype, with `w0 = 2 pi center_hz`:
///
/// ```text
/// H(s) = (s^2 + 2 zeta_z w0 s + w0^2) / (s^2 + 2 zeta_p w0 s + w0^2)
/// zeta_p = width_hz / (2 center_hz),   zeta_z = zeta_p 10^(-depth_db / 20)
/// ```
///
/// so `|H(0)| = 1`, `|H(j w0)| = 10^(-depth_db/20)` (finite depth) and the
/// -3 dB width of the deep notch is `width_hz`. It is discretized by the
/// bilinear transform pre-warped at `center_hz`, so the digital filter has its
/// centre and depth exactly where the prototype has them.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotchParams {
    /// Centre frequency, Hz; below the Nyquist frequency `1 / (2 ts)`.
    pub center_hz: f64,
    /// Width of the notch, Hz; in `(0, 2 center_hz]` (damping of the poles up to 1).
    pub width_hz: f64,
    /// Attenuation at the centre, dB; in `[0, 120]`.
    pub depth_db: f64,
}

/// Accepted notch `center_hz`: above 0 and below the Nyquist frequency.
pub const CENTER_HZ_RULE: &str = "(0, 0.5/ts): above 0, below the Nyquist frequency";
/// Accepted notch `width_hz` (and at most twice `center_hz`).
pub const WIDTH_HZ_RANGE: Range = Range::POSITIVE;
/// What the notch `width_hz` must also satisfy.
pub const WIDTH_HZ_RULE: &str = "(0, 2 center_hz]";
/// Accepted notch `depth_db`.
pub const DEPTH_DB_RANGE: Range = Range::closed(0.0, 120.0);
/// Accepted smoothing weight `alpha`.
pub const ALPHA_RANGE: Range = Range::UNIT;
/// Accepted smoothing `cutoff_hz`.
pub const CUTOFF_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted smoothing `time_constant`, s.
pub const TIME_CONSTANT_RANGE: Range = Range::POSITIVE;

impl NotchParams {
    /// Validates and discretizes for sample time `ts` (s).
    pub fn try_build(&self, ts: f64) -> Result<BiquadConfig, Error> {
        let ts = sample_time(ts)?;
        let f0 = in_open("center_hz", self.center_hz, 0.0, 0.5 / ts)?;
        let width = WIDTH_HZ_RANGE.check("width_hz", self.width_hz)?;
        if width > 2.0 * f0 {
            return Err(Error::OutOfRange {
                field: "width_hz",
                value: width,
                min: 0.0,
                max: 2.0 * f0,
                inclusive: true,
            });
        }
        let depth_db = DEPTH_DB_RANGE.check("depth_db", self.depth_db)?;
        let zeta_p = width / (2.0 * f0);
        let zeta_z = zeta_p * powf(10.0, -depth_db / 20.0);
        // Pre-warped analog centre and bilinear constant.
        let k = 2.0 / ts;
        let w = k * tan(TWO_PI * f0 * ts / 2.0);
        let (k2, w2) = (k * k, w * w);
        let a0 = k2 + 2.0 * zeta_p * w * k + w2;
        let b = [
            (k2 + 2.0 * zeta_z * w * k + w2) / a0,
            2.0 * (w2 - k2) / a0,
            (k2 - 2.0 * zeta_z * w * k + w2) / a0,
        ];
        let a = [2.0 * (w2 - k2) / a0, (k2 - 2.0 * zeta_p * w * k + w2) / a0];
        Ok(BiquadConfig { b, a })
    }
}

/// Coefficients of a biquad `y(k) = b0 x(k) + b1 x(k-1) + b2 x(k-2) - a1 y(k-1) - a2 y(k-2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BiquadConfig {
    b: [f64; 3],
    a: [f64; 2],
}

/// State of a biquad (direct form I: the last two inputs and outputs).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BiquadState {
    x: [f64; 2],
    y: [f64; 2],
}

impl BiquadConfig {
    /// The identity filter.
    pub const IDENTITY: BiquadConfig = BiquadConfig {
        b: [1.0, 0.0, 0.0],
        a: [0.0, 0.0],
    };

    /// Numerator `[b0, b1, b2]`.
    pub fn numerator(&self) -> [f64; 3] {
        self.b
    }

    /// Denominator `[a1, a2]` (a0 = 1).
    pub fn denominator(&self) -> [f64; 2] {
        self.a
    }

    /// Gain `|H(e^{j 2 pi f ts})|` at frequency `f_hz`.
    pub fn gain(&self, f_hz: f64, ts: f64) -> f64 {
        let w = TWO_PI * f_hz * ts;
        let (c1, s1) = (crate::math::cos(w), crate::math::sin(w));
        let (c2, s2) = (crate::math::cos(2.0 * w), crate::math::sin(2.0 * w));
        let nr = self.b[0] + self.b[1] * c1 + self.b[2] * c2;
        let ni = -(self.b[1] * s1 + self.b[2] * s2);
        let dr = 1.0 + self.a[0] * c1 + self.a[1] * c2;
        let di = -(self.a[0] * s1 + self.a[1] * s2);
        crate::math::sqrt((nr * nr + ni * ni) / (dr * dr + di * di))
    }

    /// One sample. A non-finite input, or a result that would not be finite,
    /// leaves the state untouched and repeats the last output.
    #[inline]
    pub fn update(&self, state: &mut BiquadState, x: f64) -> (f64, Status) {
        if !x.is_finite() {
            return (state.y[0], Status::NON_FINITE_INPUT);
        }
        let y = self.b[0] * x + self.b[1] * state.x[0] + self.b[2] * state.x[1]
            - self.a[0] * state.y[0]
            - self.a[1] * state.y[1];
        if !y.is_finite() {
            return (state.y[0], Status::NON_FINITE_RESULT);
        }
        state.x = [x, state.x[0]];
        state.y = [y, state.y[0]];
        (y, Status::OK)
    }

    /// The state in which a constant input `x` gives a constant output.
    pub fn steady_state(&self, x: f64) -> BiquadState {
        let dc = (self.b[0] + self.b[1] + self.b[2]) / (1.0 + self.a[0] + self.a[1]);
        let y = if dc.is_finite() { dc * x } else { 0.0 };
        BiquadState {
            x: [x, x],
            y: [y, y],
        }
    }
}

/// A notch (or any biquad) filter with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Notch {
    config: BiquadConfig,
    state: BiquadState,
    status: Status,
}

/// `new` (at rest) and the one-sample `update` of a filter wrapper whose
/// configuration's `update(&mut state, x)` returns the output and its flags.
macro_rules! filter_wrapper {
    ($filter:ident, $config:ident, $new_doc:literal) => {
        #[doc = $new_doc]
        pub fn new(config: $config) -> Self {
            $filter {
                config,
                state: Default::default(),
                status: Status::OK,
            }
        }

        #[doc = concat!("See [`", stringify!($config), "::update`].")]
        #[inline]
        pub fn update(&mut self, x: f64) -> f64 {
            let (y, status) = self.config.update(&mut self.state, x);
            self.status = status;
            y
        }
    };
}

impl Notch {
    filter_wrapper!(Notch, BiquadConfig, "A filter at rest.");
    wrapper_accessors!(BiquadConfig, "Back to rest.", "The coefficients.");
}

/// Settings of the first-order smoothing (low-pass) filter
/// `y(k) = y(k-1) + alpha (x(k) - y(k-1))`.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum SmoothingParams {
    /// The smoothing factor itself, in `(0, 1]` (1 = no smoothing).
    Alpha(f64),
    /// Cut-off frequency, Hz: `alpha = 1 - exp(-2 pi fc ts)` (exact discretization
    /// of `1 / (s / (2 pi fc) + 1)` for a held input).
    CutoffHz(f64),
    /// Time constant, s: `alpha = 1 - exp(-ts / tau)`.
    TimeConstant(f64),
}

impl Default for SmoothingParams {
    /// No smoothing.
    fn default() -> Self {
        SmoothingParams::Alpha(1.0)
    }
}

impl SmoothingParams {
    /// Validates and discretizes for sample time `ts` (s).
    pub fn try_build(&self, ts: f64) -> Result<SmoothingConfig, Error> {
        let ts = sample_time(ts)?;
        let alpha = match *self {
            SmoothingParams::Alpha(a) => ALPHA_RANGE.check("alpha", a)?,
            SmoothingParams::CutoffHz(fc) => {
                1.0 - exp(-TWO_PI * CUTOFF_HZ_RANGE.check("cutoff_hz", fc)? * ts)
            }
            SmoothingParams::TimeConstant(tau) => {
                1.0 - exp(-ts / TIME_CONSTANT_RANGE.check("time_constant", tau)?)
            }
        };
        if alpha.is_nan() || alpha <= 0.0 {
            return Err(Error::Inconsistent {
                field: "smoothing",
                rule: "gives a smoothing factor of 0 at this sample time (filter frozen)",
            });
        }
        Ok(SmoothingConfig { alpha })
    }
}

/// Validated smoothing factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmoothingConfig {
    alpha: f64,
}

impl SmoothingConfig {
    /// No smoothing (`alpha = 1`).
    pub const NONE: SmoothingConfig = SmoothingConfig { alpha: 1.0 };

    /// The smoothing factor `alpha`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// One sample; `state` is the last output. Non-finite input holds it.
    #[inline]
    pub fn update(&self, state: &mut f64, x: f64) -> (f64, Status) {
        if !x.is_finite() {
            return (*state, Status::NON_FINITE_INPUT);
        }
        let y = *state + self.alpha * (x - *state);
        if !y.is_finite() {
            return (*state, Status::NON_FINITE_RESULT);
        }
        *state = y;
        (y, Status::OK)
    }
}

/// A first-order smoothing filter with its state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Smoothing {
    config: SmoothingConfig,
    state: f64,
    status: Status,
}

impl Smoothing {
    filter_wrapper!(Smoothing, SmoothingConfig, "A filter at rest (output 0).");
    wrapper_accessors!(SmoothingConfig, "Back to rest.", "The configuration.");

    /// Starts from output `y` instead of 0 (a non-finite `y` is ignored).
    pub fn preset(&mut self, y: f64) {
        if y.is_finite() {
            self.state = y;
        }
    }

    /// The last output.
    pub fn output(&self) -> f64 {
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const TS: f64 = 1e-3;

    fn notch(f0: f64, width: f64, depth: f64) -> BiquadConfig {
        NotchParams {
            center_hz: f0,
            width_hz: width,
            depth_db: depth,
        }
        .try_build(TS)
        .unwrap()
    }

    #[test]
    fn notch_matches_its_analog_prototype_at_dc_and_centre() {
        for (f0, w, d) in [(120.0, 40.0, 20.0), (250.0, 10.0, 40.0), (60.0, 60.0, 6.0)] {
            let c = notch(f0, w, d);
            // DC: (b0+b1+b2)/(1+a1+a2) = 1 exactly in exact arithmetic.
            assert!((c.gain(0.0, TS) - 1.0).abs() < 1e-12, "dc at f0 = {f0}");
            // Centre: pre-warping puts the prototype's depth exactly at f0.
            let depth = 10f64.powf(-d / 20.0);
            assert!(
                (c.gain(f0, TS) / depth - 1.0).abs() < 1e-9,
                "depth at f0 = {f0}"
            );
            // Far from the centre the notch passes (within the prototype's shoulder).
            assert!(c.gain(1.0, TS) > 0.999);
            // The centre is the minimum.
            assert!(c.gain(f0 * 1.05, TS) > c.gain(f0, TS));
            assert!(c.gain(f0 * 0.95, TS) > c.gain(f0, TS));
        }
    }

    #[test]
    fn notch_width_is_the_minus_3_db_band_of_a_deep_notch() {
        // Deep notch: |H| = 1/sqrt(2) at the analog band edges
        // w = w0 (sqrt(1 + zeta^2) +- zeta). Bilinear maps edges by
        // f_d = atan(w_a ts / 2) / (pi ts) after pre-warping at w0.
        let (f0, width) = (100.0, 20.0);
        let c = notch(f0, width, 120.0);
        let zeta = width / (2.0 * f0);
        let wa0 = 2.0 / TS * (core::f64::consts::PI * f0 * TS).tan();
        for s in [1.0, -1.0] {
            let wa = wa0 * ((1.0 + zeta * zeta).sqrt() + s * zeta);
            let fd = (wa * TS / 2.0).atan() / (core::f64::consts::PI * TS);
            assert!((c.gain(fd, TS) - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-6);
        }
    }

    #[test]
    fn notch_time_response_agrees_with_its_gain() {
        // A sine at the centre, after the transient, comes out at the depth.
        let c = notch(50.0, 20.0, 20.0);
        let mut f = Notch::new(c);
        let mut peak: f64 = 0.0;
        for k in 0..20_000 {
            let y = f.update((TWO_PI * 50.0 * k as f64 * TS).sin());
            if k > 15_000 {
                peak = peak.max(y.abs());
            }
        }
        assert!((peak - 0.1).abs() < 2e-3, "peak {peak}");
    }

    #[test]
    fn notch_rejects_bad_settings() {
        let p = NotchParams {
            center_hz: 600.0,
            width_hz: 10.0,
            depth_db: 20.0,
        };
        crate::error::assert_out_of_range(p.try_build(TS), "center_hz");
        let p = NotchParams {
            center_hz: 100.0,
            width_hz: -1.0,
            depth_db: 20.0,
        };
        crate::error::assert_out_of_range(p.try_build(TS), "width_hz");
        let p = NotchParams {
            center_hz: 100.0,
            width_hz: 10.0,
            depth_db: f64::INFINITY,
        };
        assert_eq!(p.try_build(TS), Err(Error::NonFinite("depth_db")));
    }

    #[test]
    fn smoothing_hand_computed_and_discretizations() {
        let c = SmoothingParams::Alpha(0.2).try_build(TS).unwrap();
        let mut s = Smoothing::new(c);
        assert!((s.update(1.0) - 0.2).abs() < 1e-15);
        assert!((s.update(1.0) - 0.36).abs() < 1e-15);
        let fc = SmoothingParams::CutoffHz(10.0).try_build(TS).unwrap();
        assert!((fc.alpha() - (1.0 - (-TWO_PI * 0.01f64).exp())).abs() < 1e-15);
        let tau = SmoothingParams::TimeConstant(0.02).try_build(TS).unwrap();
        assert!((tau.alpha() - (1.0 - (-0.05f64).exp())).abs() < 1e-15);
        // Step response of the exact discretization equals the continuous one at the samples.
        let mut s = Smoothing::new(tau);
        let mut y = 0.0;
        for _ in 0..20 {
            y = s.update(1.0);
        }
        assert!((y - (1.0 - (-20.0 * TS / 0.02f64).exp())).abs() < 1e-12);
        assert!(SmoothingParams::Alpha(0.0).try_build(TS).is_err());
        assert!(SmoothingParams::Alpha(1.5).try_build(TS).is_err());
        assert!(SmoothingParams::CutoffHz(f64::NAN).try_build(TS).is_err());
    }

    #[test]
    fn steady_state_is_a_fixed_point() {
        let c = notch(80.0, 30.0, 30.0);
        let mut st = c.steady_state(2.5);
        for _ in 0..5 {
            let (y, _) = c.update(&mut st, 2.5);
            assert!((y - 2.5).abs() < 1e-12);
        }
    }

    proptest! {
        #[test]
        fn filters_never_emit_non_finite(
            xs in proptest::collection::vec(prop_oneof![any::<f64>(), -1e3..1e3f64], 1..300),
            f0 in 1.0..400.0f64, depth in 0.0..80.0f64,
        ) {
            let mut n = Notch::new(notch(f0, f0, depth));
            let mut s = Smoothing::new(SmoothingParams::CutoffHz(f0).try_build(TS).unwrap());
            for x in xs {
                prop_assert!(n.update(x).is_finite());
                prop_assert!(s.update(x).is_finite());
            }
        }
    }
}
