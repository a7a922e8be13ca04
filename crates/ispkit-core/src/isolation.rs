//! The isolation metric of the turbulence isolation system, Eq. (1):
//!
//! ```text
//! phi = |w1|_max / |w|_max
//! ```
//!
//! with `w1` the platform's rate relative to inertial space (the gyro) and `w`
//! the carrier's turbulence, both in one unit (deg/s at the controller). The
//! maxima are taken "when the ISP is in stable operation and the sampling time
//! span is at least one period of turbulence signal": a settling span is
//! skipped, then a window is measured. Lower is better.
//!
//! [`IsolationMeter`] measures one window of a run (streaming, O(1) memory);
//! [`SlidingIsolation`] keeps Eq. (1) over the last `N` samples for online
//! monitoring.

use crate::error::{Error, Range, finite, sample_time, zero_count};
use crate::math::sqrt;
use crate::status::Status;
use macro_rules_attribute::apply;

/// Which samples of a run Eq. (1) is measured over, counted in samples.
///
/// Sample `k` (the `k`-th call of `update`, from 0) is measured when
/// `settle <= k < settle + length`.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct IsolationParams {
    /// Samples skipped before measuring (the transient), samples.
    pub settle: usize,
    /// Samples measured, at least 1; `None` = until the end of the run.
    pub length: Option<usize>,
}

/// Largest span accepted by [`IsolationParams::from_seconds`], samples (exact in f64).
const MAX_SAMPLES: f64 = 9.007_199_254_740_992e15;

/// Accepted start of the measurement `settle_s`, s.
pub const SETTLE_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted measurement length `length_s`, s (absent: to the end).
pub const LENGTH_RANGE: Range = Range::NON_NEGATIVE;

impl IsolationParams {
    /// The window in seconds for sample time `ts` (s): with `t = k ts`,
    /// samples with `settle_s <= t < settle_s + length_s` are measured, each
    /// bound rounded to the nearest sample. CB-1: `from_seconds(6.0, None, 1e-3)`
    /// measures `t >= 6 s`, i.e. `settle = 6000`.
    pub fn from_seconds(settle_s: f64, length_s: Option<f64>, ts: f64) -> Result<Self, Error> {
        let ts = sample_time(ts)?;
        let settle = samples("settle_s", SETTLE_RANGE.check("settle_s", settle_s)? / ts)?;
        let length = match length_s {
            None => None,
            Some(l) => Some(samples(
                "length_s",
                LENGTH_RANGE.check("length_s", l)? / ts,
            )?),
        };
        Ok(IsolationParams { settle, length })
    }

    /// Validates the window.
    pub fn try_build(&self) -> Result<IsolationConfig, Error> {
        if self.length == Some(0) {
            return Err(zero_count("length", usize::MAX as f64));
        }
        Ok(IsolationConfig {
            settle: self.settle,
            length: self.length,
        })
    }
}

/// `x` (>= 0) rounded to the nearest whole number of samples.
fn samples(field: &'static str, x: f64) -> Result<usize, Error> {
    let x = finite(field, x)?;
    if x > MAX_SAMPLES {
        return Err(Error::OutOfRange {
            field,
            value: x,
            min: 0.0,
            max: MAX_SAMPLES,
            inclusive: true,
        });
    }
    // Truncation of a non-negative value: floor(x + 0.5).
    Ok((x + 0.5) as usize)
}

/// A validated measurement window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct IsolationConfig {
    settle: usize,
    length: Option<usize>,
}

impl IsolationConfig {
    /// Samples skipped before measuring.
    pub fn settle(&self) -> usize {
        self.settle
    }

    /// Samples measured (`None` = until the end).
    pub fn length(&self) -> Option<usize> {
        self.length
    }

    fn in_window(&self, k: usize) -> bool {
        k >= self.settle
            && match self.length {
                None => true,
                Some(n) => k - self.settle < n,
            }
    }
}

/// Running extrema and sums of a window.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct IsolationState {
    /// Samples offered so far (measured or not).
    seen: usize,
    /// Finite samples measured.
    samples: usize,
    /// Non-finite samples inside the window, skipped.
    rejected: usize,
    max_w1: f64,
    max_w: f64,
    sum_sq_w1: f64,
    sum_sq_w: f64,
}

/// The result of one measurement: Eq. (1) with the window it used.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Isolation {
    /// Isolation `phi = |w1|_max / |w|_max`, a fraction (not %).
    pub phi: f64,
    /// `rms(w1) / rms(w)` over the same samples, if finite.
    pub rms_ratio: Option<f64>,
    /// `|w1|_max`, in the unit of the inputs.
    pub max_w1: f64,
    /// `|w|_max`, in the unit of the inputs.
    pub max_w: f64,
    /// Samples measured.
    pub samples: usize,
    /// Non-finite samples skipped inside the window.
    pub rejected: usize,
    /// Samples skipped before the window.
    pub settle: usize,
    /// Configured window length (`None` = until the end).
    pub length: Option<usize>,
}

impl Isolation {
    /// `phi` in percent, as the paper's tables give it.
    pub fn percent(&self) -> f64 {
        100.0 * self.phi
    }
}

/// Streaming meter of Eq. (1) over one window of a run.
///
/// ```
/// use ispkit_core::isolation::{IsolationMeter, IsolationParams};
///
/// let mut m = IsolationMeter::new(IsolationParams { settle: 1, length: None }.try_build()?);
/// for (w1, w) in [(9.0, 1.0), (0.1, 2.0), (-0.3, -3.0)] {
///     m.update(w1, w);
/// }
/// assert!((m.isolation().unwrap() - 0.1).abs() < 1e-15); // 0.3 / 3, first sample skipped
/// # Ok::<(), ispkit_core::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsolationMeter {
    config: IsolationConfig,
    state: IsolationState,
    status: Status,
}

impl IsolationMeter {
    /// A meter that has seen nothing.
    pub fn new(config: IsolationConfig) -> Self {
        IsolationMeter {
            config,
            state: IsolationState::default(),
            status: Status::OK,
        }
    }

    /// Offers one sample: `w1` the platform's inertial rate, `w` the carrier's
    /// turbulence, same unit. Outside the window the sample is only counted.
    /// Inside it, a pair with a non-finite value is skipped and counted in
    /// [`rejected`](Self::rejected) ([`Status::NON_FINITE_INPUT`]); should a sum
    /// of squares overflow, [`Status::NON_FINITE_RESULT`] is raised and
    /// [`rms_ratio`](Self::rms_ratio) becomes `None` (the maxima stay valid).
    #[inline]
    pub fn update(&mut self, w1: f64, w: f64) {
        let s = &mut self.state;
        let k = s.seen;
        s.seen = s.seen.saturating_add(1);
        self.status = Status::OK;
        if !self.config.in_window(k) {
            return;
        }
        if !(w1.is_finite() && w.is_finite()) {
            s.rejected = s.rejected.saturating_add(1);
            self.status = Status::NON_FINITE_INPUT;
            return;
        }
        s.samples = s.samples.saturating_add(1);
        s.max_w1 = s.max_w1.max(w1.abs());
        s.max_w = s.max_w.max(w.abs());
        s.sum_sq_w1 += w1 * w1;
        s.sum_sq_w += w * w;
        if !(s.sum_sq_w1.is_finite() && s.sum_sq_w.is_finite()) {
            self.status = Status::NON_FINITE_RESULT;
        }
    }

    /// Eq. (1) as a fraction; `None` before any sample is measured or while `|w|_max = 0`.
    pub fn isolation(&self) -> Option<f64> {
        ratio(self.state.samples, self.state.max_w1, self.state.max_w)
    }

    /// Eq. (1) in percent.
    pub fn isolation_percent(&self) -> Option<f64> {
        self.isolation().map(|phi| 100.0 * phi)
    }

    /// `rms(w1) / rms(w)` over the same samples; `None` as for
    /// [`isolation`](Self::isolation) or when a sum overflowed.
    pub fn rms_ratio(&self) -> Option<f64> {
        let s = &self.state;
        if s.samples == 0 {
            return None;
        }
        finite_positive_ratio(sqrt(s.sum_sq_w1), sqrt(s.sum_sq_w))
    }

    /// Eq. (1) with the window and extrema it used, or `None` as for
    /// [`isolation`](Self::isolation).
    pub fn report(&self) -> Option<Isolation> {
        Some(Isolation {
            phi: self.isolation()?,
            rms_ratio: self.rms_ratio(),
            max_w1: self.state.max_w1,
            max_w: self.state.max_w,
            samples: self.state.samples,
            rejected: self.state.rejected,
            settle: self.config.settle,
            length: self.config.length,
        })
    }

    /// Finite samples measured.
    pub fn samples(&self) -> usize {
        self.state.samples
    }

    /// Non-finite samples skipped inside the window.
    pub fn rejected(&self) -> usize {
        self.state.rejected
    }

    /// Samples offered so far, measured or not.
    pub fn seen(&self) -> usize {
        self.state.seen
    }

    /// Whether a window of fixed length has been passed completely.
    pub fn is_complete(&self) -> bool {
        match self.config.length {
            None => false,
            Some(n) => self.state.seen >= self.config.settle.saturating_add(n),
        }
    }

    /// `|w1|_max` so far (0 before any sample).
    pub fn max_w1(&self) -> f64 {
        self.state.max_w1
    }

    /// `|w|_max` so far (0 before any sample).
    pub fn max_w(&self) -> f64 {
        self.state.max_w
    }

    wrapper_accessors!(
        IsolationConfig,
        "Forgets everything measured.",
        "The window."
    );
}

fn ratio(samples: usize, max_w1: f64, max_w: f64) -> Option<f64> {
    if samples == 0 {
        None
    } else {
        finite_positive_ratio(max_w1, max_w)
    }
}

/// `a / b` when `b > 0` and the quotient is finite.
fn finite_positive_ratio(a: f64, b: f64) -> Option<f64> {
    if b > 0.0 {
        Some(a / b).filter(|r| r.is_finite())
    } else {
        None
    }
}

/// Running maximum over the last `N` sample indices: a monotonic deque in a
/// ring buffer, values decreasing from front to back (amortized O(1) per sample).
#[derive(Debug, Clone, Copy, PartialEq)]
struct WindowMax<const N: usize> {
    index: [u64; N],
    value: [f64; N],
    head: usize,
    len: usize,
}

impl<const N: usize> WindowMax<N> {
    const fn new() -> Self {
        WindowMax {
            index: [0; N],
            value: [0.0; N],
            head: 0,
            len: 0,
        }
    }

    /// Ring position `i` places after the head (`N = 0` never stores anything).
    #[inline]
    fn slot(&self, i: usize) -> usize {
        self.head.wrapping_add(i).checked_rem(N).unwrap_or(0)
    }

    /// Drops entries older than the window ending at `now`.
    #[inline]
    fn expire(&mut self, now: u64) {
        while self.len > 0 {
            match self.index.get(self.head) {
                Some(&k) if now.wrapping_sub(k) >= N as u64 => {
                    self.head = self.slot(1);
                    self.len -= 1;
                }
                _ => break,
            }
        }
    }

    /// Adds `v` at index `now`; call [`expire`](Self::expire)`(now)` first.
    #[inline]
    fn push(&mut self, now: u64, v: f64) {
        while self.len > 0 {
            match self.value.get(self.slot(self.len - 1)) {
                Some(&back) if back <= v => self.len -= 1,
                _ => break,
            }
        }
        if self.len >= N {
            return; // only for N = 0: expire leaves at most N - 1 entries
        }
        let at = self.slot(self.len);
        if let (Some(k), Some(x)) = (self.index.get_mut(at), self.value.get_mut(at)) {
            *k = now;
            *x = v;
            self.len += 1;
        }
    }

    #[inline]
    fn max(&self) -> Option<f64> {
        if self.len == 0 {
            None
        } else {
            self.value.get(self.head).copied()
        }
    }
}

/// Eq. (1) over the last `N` samples, for online monitoring (e.g. by a supervisor).
///
/// Keeps `max|w1|` and `max|w|` over a sliding window of `N` sample periods
/// with two monotonic deques in fixed arrays: amortized O(1) per sample, no
/// allocation, `32 N` bytes. A non-finite pair is skipped but its period still
/// slides the window, so the window always spans the last `N` periods; `N = 0`
/// never holds a sample. For a meaningful figure `N` should cover at least one
/// turbulence period (6000 at 1 ms and 1/6 Hz).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlidingIsolation<const N: usize> {
    w1: WindowMax<N>,
    w: WindowMax<N>,
    next: u64,
    rejected: u64,
    status: Status,
}

impl<const N: usize> Default for SlidingIsolation<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> SlidingIsolation<N> {
    /// An empty window.
    pub const fn new() -> Self {
        SlidingIsolation {
            w1: WindowMax::new(),
            w: WindowMax::new(),
            next: 0,
            rejected: 0,
            status: Status::OK,
        }
    }

    /// Offers one sample (`w1`, `w` in one unit) and returns Eq. (1) over the
    /// last `N` periods, as [`isolation`](Self::isolation).
    #[inline]
    pub fn update(&mut self, w1: f64, w: f64) -> Option<f64> {
        let now = self.next;
        self.next = self.next.wrapping_add(1);
        self.w1.expire(now);
        self.w.expire(now);
        if w1.is_finite() && w.is_finite() {
            self.w1.push(now, w1.abs());
            self.w.push(now, w.abs());
            self.status = Status::OK;
        } else {
            self.rejected = self.rejected.saturating_add(1);
            self.status = Status::NON_FINITE_INPUT;
        }
        self.isolation()
    }

    /// Eq. (1) over the window as a fraction; `None` if it holds no finite
    /// sample or `|w|_max = 0`.
    pub fn isolation(&self) -> Option<f64> {
        finite_positive_ratio(self.w1.max()?, self.w.max()?)
    }

    /// Eq. (1) over the window in percent.
    pub fn isolation_percent(&self) -> Option<f64> {
        self.isolation().map(|phi| 100.0 * phi)
    }

    /// `|w1|_max` over the window (`None` if it holds no finite sample).
    pub fn max_w1(&self) -> Option<f64> {
        self.w1.max()
    }

    /// `|w|_max` over the window (`None` if it holds no finite sample).
    pub fn max_w(&self) -> Option<f64> {
        self.w.max()
    }

    /// Periods the window spans so far, at most `N`.
    pub fn len(&self) -> usize {
        usize::try_from(self.next).map_or(N, |n| n.min(N))
    }

    /// Whether no sample has been offered yet.
    pub fn is_empty(&self) -> bool {
        self.next == 0
    }

    /// Whether the window spans a full `N` periods.
    pub fn is_full(&self) -> bool {
        self.next >= N as u64
    }

    /// Non-finite samples skipped since the start (or reset).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Back to an empty window.
    pub fn reset(&mut self) {
        *self = Self::new();
    }

    /// Flags of the last update.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::f64::consts::PI;
    use std::vec::Vec;

    const TS: f64 = 1e-3;

    fn sine(amplitude: f64, hz: f64, phase: f64, k: usize) -> f64 {
        amplitude * (2.0 * PI * hz * k as f64 * TS + phase).sin()
    }

    #[test]
    fn eq1_sinusoid_ratio() {
        // CB-1 turbulence, pi deg/s at 1/6 Hz; a residual of a tenth of it, phase shifted.
        let a = PI;
        let mut m = IsolationMeter::new(IsolationParams::default().try_build().unwrap());
        for k in 0..12_000 {
            m.update(sine(0.1 * a, 1.0 / 6.0, 0.7, k), sine(a, 1.0 / 6.0, 0.0, k));
        }
        // Peaks of a 1 kHz-sampled sine are within (1 - cos(2 pi f ts / 2)) of the amplitude.
        let phi = m.isolation().unwrap();
        assert!((phi - 0.1).abs() < 1e-7, "{phi}");
        assert!((m.isolation_percent().unwrap() - 10.0).abs() < 1e-5);
        assert!((m.max_w() - a).abs() < 1e-6);
        assert_eq!(m.samples(), 12_000);
        let r = m.report().unwrap();
        assert_eq!(r.phi.to_bits(), phi.to_bits());
        assert!((r.percent() - 10.0).abs() < 1e-5);
    }

    #[test]
    fn eq1_settle_window_excludes_the_transient() {
        // A large start-up transient in w1 over the first second.
        let p = IsolationParams::from_seconds(6.0, Some(6.0), TS).unwrap();
        assert_eq!(
            p,
            IsolationParams {
                settle: 6000,
                length: Some(6000)
            }
        );
        let mut skip = IsolationMeter::new(p.try_build().unwrap());
        let mut all = IsolationMeter::new(IsolationParams::default().try_build().unwrap());
        for k in 0..13_000 {
            let w = sine(PI, 1.0 / 6.0, 0.0, k);
            let transient = if k < 1000 { 5.0 } else { 0.0 };
            // After the window (k >= 12000) another burst that must not count.
            let burst = if k >= 12_000 { 7.0 } else { 0.0 };
            let w1 = 0.05 * w + transient + burst;
            skip.update(w1, w);
            all.update(w1, w);
        }
        assert!(skip.is_complete());
        assert_eq!(skip.samples(), 6000);
        assert!((skip.isolation().unwrap() - 0.05).abs() < 1e-7);
        assert!(all.isolation().unwrap() > 2.0);
        // Exactly the samples settle <= k < settle + length count.
        let mut m = IsolationMeter::new(
            IsolationParams {
                settle: 2,
                length: Some(2),
            }
            .try_build()
            .unwrap(),
        );
        for (w1, w) in [
            (100.0, 1.0),
            (100.0, 1.0),
            (0.5, 2.0),
            (0.25, 4.0),
            (100.0, 1.0),
        ] {
            m.update(w1, w);
        }
        assert_eq!(m.samples(), 2);
        assert!((m.isolation().unwrap() - 0.125).abs() < 1e-15);
    }

    #[test]
    fn eq1_rms_ratio_of_two_sines() {
        // Over whole periods rms(A sin) = A / sqrt(2) whatever the phase and
        // frequency: ratio 0.2 for amplitudes 0.6 and 3, different frequencies.
        let mut m = IsolationMeter::new(
            IsolationParams {
                settle: 0,
                length: Some(6000),
            }
            .try_build()
            .unwrap(),
        );
        for k in 0..6000 {
            m.update(sine(0.6, 0.5, 0.3, k), sine(3.0, 1.0 / 6.0, 0.0, k));
        }
        let r = m.rms_ratio().unwrap();
        assert!((r - 0.2).abs() < 1e-12, "{r}");
    }

    #[test]
    fn empty_zero_and_non_finite_samples() {
        let mut m = IsolationMeter::new(IsolationParams::default().try_build().unwrap());
        assert_eq!(m.isolation(), None);
        assert_eq!(m.rms_ratio(), None);
        assert!(m.report().is_none());
        m.update(1.0, 0.0);
        assert_eq!(m.isolation(), None); // |w|_max = 0
        m.update(f64::NAN, 1.0);
        assert!(m.status().contains(Status::NON_FINITE_INPUT));
        m.update(0.5, f64::INFINITY);
        assert_eq!(m.rejected(), 2);
        assert_eq!(m.samples(), 1);
        m.update(0.5, 2.0);
        assert!(m.status().is_ok());
        assert!((m.isolation().unwrap() - 0.5).abs() < 1e-15);
        // Overflowing squares: the rms ratio is withdrawn, the maxima stay.
        m.update(1e200, 1e300);
        assert!(m.status().contains(Status::NON_FINITE_RESULT));
        assert_eq!(m.rms_ratio(), None);
        assert!((m.isolation().unwrap() - 1e-100).abs() < 1e-110);
        m.reset();
        assert_eq!(m.samples(), 0);
        assert!(
            IsolationParams {
                settle: 0,
                length: Some(0)
            }
            .try_build()
            .is_err()
        );
        assert!(IsolationParams::from_seconds(-1.0, None, TS).is_err());
        assert!(IsolationParams::from_seconds(1.0, Some(f64::NAN), TS).is_err());
        assert!(IsolationParams::from_seconds(1e300, None, TS).is_err());
        assert!(IsolationParams::from_seconds(1.0, None, 0.0).is_err());
    }

    #[test]
    fn eq1_sliding_window_hand_computed() {
        let mut s = SlidingIsolation::<3>::new();
        assert!(s.is_empty());
        assert_eq!(s.update(1.0, 10.0), Some(0.1));
        assert_eq!(s.update(-2.0, 5.0), Some(0.2));
        assert_eq!(s.update(0.5, -4.0), Some(0.2));
        assert!(s.is_full());
        // 10 leaves the window: max|w| = 5.
        assert_eq!(s.update(0.5, 1.0), Some(0.4));
        // -2 and 5 leave: maxima 0.5 and 4.
        assert_eq!(s.update(f64::NAN, 1.0), Some(0.125));
        assert_eq!(s.rejected(), 1);
        assert_eq!(s.len(), 3);
        s.reset();
        assert_eq!(s.isolation(), None);
        let mut z = SlidingIsolation::<0>::new();
        assert_eq!(z.update(1.0, 1.0), None);
        assert_eq!(z.len(), 0);
    }

    fn brute_force(history: &[(f64, f64)], n: usize) -> (Option<f64>, Option<f64>) {
        let start = history.len().saturating_sub(n);
        let window: Vec<_> = history[start..]
            .iter()
            .filter(|(a, b)| a.is_finite() && b.is_finite())
            .collect();
        let m1 = window.iter().map(|(a, _)| a.abs()).reduce(f64::max);
        let m = window.iter().map(|(_, b)| b.abs()).reduce(f64::max);
        (m1, m)
    }

    fn check_sliding<const N: usize>(xs: &[(f64, f64)]) -> Result<(), TestCaseError> {
        let mut s = SlidingIsolation::<N>::new();
        let mut history = Vec::new();
        for &(w1, w) in xs {
            let phi = s.update(w1, w);
            history.push((w1, w));
            let (m1, m) = brute_force(&history, N);
            prop_assert_eq!(s.max_w1().map(f64::to_bits), m1.map(f64::to_bits));
            prop_assert_eq!(s.max_w().map(f64::to_bits), m.map(f64::to_bits));
            if let Some(p) = phi {
                prop_assert!(p.is_finite() && p >= 0.0);
            }
        }
        Ok(())
    }

    fn any_value() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(0.0),
            -10.0..10.0f64,
            (-3i32..=3).prop_map(f64::from),
        ]
    }

    proptest! {
        #[test]
        fn sliding_window_equals_brute_force(
            xs in proptest::collection::vec((any_value(), any_value()), 0..200),
        ) {
            check_sliding::<1>(&xs)?;
            check_sliding::<2>(&xs)?;
            check_sliding::<7>(&xs)?;
            check_sliding::<32>(&xs)?;
        }

        #[test]
        fn meter_is_finite_for_any_input(
            xs in proptest::collection::vec((any_value(), any_value()), 0..200),
            settle in 0..50usize, length in proptest::option::of(1..100usize),
        ) {
            let mut m = IsolationMeter::new(IsolationParams { settle, length }.try_build().unwrap());
            for &(w1, w) in &xs {
                m.update(w1, w);
                if let Some(p) = m.isolation() { prop_assert!(p.is_finite() && p >= 0.0); }
                if let Some(r) = m.rms_ratio() { prop_assert!(r.is_finite() && r >= 0.0); }
                prop_assert!(m.max_w1().is_finite() && m.max_w().is_finite());
            }
            prop_assert_eq!(m.seen(), xs.len());
            let in_window = xs.len().saturating_sub(settle).min(length.unwrap_or(usize::MAX));
            prop_assert_eq!(m.samples() + m.rejected(), in_window);
        }
    }
}
