//! Discrete-time direct model reference adaptive control by model matching
//! (Section III.A, Eqs. (2)-(7); Section IV.B, Eq. (21)).
//!
//! # Model matching
//!
//! The velocity loop closed by PI + NFFCS is taken as a first-order process
//! from the MRAC output `u` to the rate `w2` (deg/s), and the reference model
//! is a one-step delay, Eq. (2):
//!
//! ```text
//! B(z) / A(z) = b0 / (z + a1),        B_r(z) / A_r(z) = 1 / z
//! ```
//!
//! With the feed-forward regulator `T/R`, the feedback controller `S/R` and
//! `T = B_r = 1`, matching the closed loop to the model, Eq. (3), reduces to
//! the Diophantine equation `A R + B S = A_r B`, Eq. (4). With the polynomials
//! of Eq. (5) its solution is `S = s0 = -a1`, `R = r0 = b0`, so, Eq. (6),
//! `T/R = 1/b0` and `S/R = -a1/b0`. The control law is Eq. (7) (tracking
//! system, Fig. 3) or Eq. (21) (isolation system, Fig. 5):
//!
//! ```text
//! u(k) = -(1/b0) [s0(k) w2(k) - r(k)]
//! r(k) = -w(k)                  (Eq. (7): tracking the reversed turbulence)
//! r(k) = u_ref - w_obs(k)       (Eq. (21): u_ref = 0, observed turbulence)
//! ```
//!
//! Substituting into `w2(k+1) = -a1 w2(k) + b0 u(k)` with `s0 = -a1` gives
//! `w2(k+1) = r(k)`: the loop is the reference model `1/z`. `b0` is known
//! (identified, Eq. (19)); `s0` is estimated by an [`AdaptiveLaw`] from
//! `y(k) = w2(k) - b0 u(k-1) = s0 w2(k-1)`.
//!
//! # Order of operations
//!
//! At each period, exactly as in the CB-1 benchmark: for `k > 0` the adaptive
//! update with `x = w2(k-1)`, `y = w2(k) - b0 u(k-1)`; then the control law
//! with the new `s0(k)`; then `w2(k-1) <- w2(k)`, `u(k-1) <- u(k)`. With a
//! pure law ([`crate::adaptive_law::Safeguards::pure`]) a CB-1 run is
//! reproduced bit for bit.

use crate::adaptive_law::AdaptiveLaw;
use crate::error::{Error, finite};
use crate::status::Status;
use macro_rules_attribute::apply;

/// Smallest accepted `|b0|`: the control law divides by `b0`.
pub const B0_MIN: f64 = 1e-6;

/// Reference of the tracking system, Eq. (7): `r(k) = -w(k)` (deg/s).
#[inline]
pub fn tracking_reference(w: f64) -> f64 {
    -w
}

/// Reference of the isolation system, Eq. (21): `r(k) = u_ref - w_obs(k)`
/// (deg/s). `isolation_reference(0.0, omega)` is CB-1's `(0 - omega)`.
#[inline]
pub fn isolation_reference(u_ref: f64, w_obs: f64) -> f64 {
    u_ref - w_obs
}

/// Settings of the MRAC.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct MracParams {
    /// Input gain `b0 = r0` of the first-order process, (deg/s)/(deg/s);
    /// finite, `|b0| >= B0_MIN`. The paper identifies 0.9827; CB-1 uses 1.
    pub b0: f64,
    /// Bound on `|u|`, deg/s; positive. `None` (a missing field) or infinity
    /// means no bound.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub u_bound: Option<f64>,
}

impl Default for MracParams {
    /// CB-1's settings: `b0 = 1`, no bound.
    fn default() -> Self {
        MracParams {
            b0: 1.0,
            u_bound: None,
        }
    }
}

/// What `b0` (finite) must satisfy.
pub const B0_RULE: &str = "|b0| must be at least B0_MIN = 1e-6 (the control law divides by b0)";
/// Accepted `u_bound` (infinity: no bound).
pub const U_BOUND_RANGE: crate::Range = crate::Range::POSITIVE;

impl MracParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<MracConfig, Error> {
        let b0 = finite("b0", self.b0)?;
        if b0.abs() < B0_MIN {
            return Err(Error::Inconsistent {
                field: "b0",
                rule: B0_RULE,
            });
        }
        let u_bound = match self.u_bound {
            None => f64::INFINITY,
            Some(b) if b == f64::INFINITY => b,
            Some(b) => U_BOUND_RANGE.check("u_bound", b)?,
        };
        Ok(MracConfig {
            b0,
            inv_b0: 1.0 / b0,
            u_bound,
        })
    }
}

/// Validated MRAC settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MracConfig {
    b0: f64,
    inv_b0: f64,
    u_bound: f64,
}

impl MracConfig {
    /// Input gain `b0`.
    pub fn b0(&self) -> f64 {
        self.b0
    }

    /// Bound on `|u|`, deg/s, if any.
    pub fn u_bound(&self) -> Option<f64> {
        self.u_bound.is_finite().then_some(self.u_bound)
    }
}

/// Mutable state of the MRAC (besides its adaptive law's).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MracState {
    /// `w2(k-1)`, deg/s.
    pub w2_prev: f64,
    /// `u(k-1)`, deg/s: the last output.
    pub u_prev: f64,
    /// Whether a period has been run (`k > 0`): the adaptive law needs `w2(k-1)`.
    pub started: bool,
}

/// The discrete-time direct MRAC: configuration, adaptive law and state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mrac<L> {
    config: MracConfig,
    law: L,
    state: MracState,
    status: Status,
}

impl<L: AdaptiveLaw> Mrac<L> {
    /// An MRAC at `k = 0`; the law is used as given (its `s0` is `s0(0)`).
    pub fn new(config: MracConfig, law: L) -> Self {
        Mrac {
            config,
            law,
            state: MracState::default(),
            status: Status::OK,
        }
    }

    /// One control period, Eq. (7)/(21): the measured rate `w2(k)` and the
    /// reference `r(k)` (deg/s; see [`tracking_reference`],
    /// [`isolation_reference`]) to the command `u(k)` (deg/s).
    ///
    /// A non-finite `w2` or `r` holds everything (the period does not count)
    /// and repeats the last `u`, flagged [`Status::NON_FINITE_INPUT`]. A
    /// non-finite `u` (overflow) is replaced by the last `u`, flagged
    /// [`Status::NON_FINITE_RESULT`]; since that is the command applied, it is
    /// what the next adaptive step sees as `u(k-1)`. [`Mrac::status`] also
    /// carries the law's flags.
    #[inline]
    pub fn update(&mut self, w2: f64, r: f64) -> f64 {
        if !(w2.is_finite() && r.is_finite()) {
            self.status = Status::NON_FINITE_INPUT;
            return self.state.u_prev;
        }
        let mut status = Status::OK;
        if self.state.started {
            let y = w2 - self.config.b0 * self.state.u_prev;
            self.law.update(self.state.w2_prev, y);
            status |= self.law.status();
        }
        let mut u = -(self.config.inv_b0 * (self.law.s0() * w2 - r));
        if !u.is_finite() {
            u = self.state.u_prev;
            status |= Status::NON_FINITE_RESULT;
        } else if u > self.config.u_bound {
            u = self.config.u_bound;
            status |= Status::SATURATED;
        } else if u < -self.config.u_bound {
            u = -self.config.u_bound;
            status |= Status::SATURATED;
        }
        self.state = MracState {
            w2_prev: w2,
            u_prev: u,
            started: true,
        };
        self.status = status;
        u
    }

    /// Tells the MRAC which command `u(k)` was actually applied this period
    /// (deg/s), when a supervisor blended it with another loop's: the next
    /// adaptive step then regresses on the truth. Non-finite values are ignored.
    pub fn set_applied_command(&mut self, u: f64) {
        if u.is_finite() && self.state.started {
            self.state.u_prev = u;
        }
    }

    /// Back to `k = 0`, the law included.
    pub fn reset(&mut self) {
        self.law.reset();
        self.state = MracState::default();
        self.status = Status::OK;
    }

    /// The current estimate `s0(k)`.
    pub fn s0(&self) -> f64 {
        self.law.s0()
    }

    /// The last command `u(k)`, deg/s (0 before the first period).
    pub fn output(&self) -> f64 {
        self.state.u_prev
    }

    /// The prediction error `e = y - x s0(k-1)` of the last adaptive step, deg/s.
    pub fn prediction_error(&self) -> f64 {
        self.law.prediction_error()
    }

    /// The adaptive law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The adaptive law, mutably (e.g. for [`AdaptiveLaw::set_s0`]).
    pub fn law_mut(&mut self) -> &mut L {
        &mut self.law
    }

    /// The configuration.
    pub fn config(&self) -> &MracConfig {
        &self.config
    }

    /// The state.
    pub fn state(&self) -> &MracState {
        &self.state
    }

    /// Flags of the last update: the MRAC's own and its law's.
    pub fn status(&self) -> Status {
        self.status
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adaptive_law::tests::{Cb1Literal, Rng, pa, rls};
    use crate::adaptive_law::{Law, Projection, ProjectionParams, Rls, RlsParams, Safeguards};
    use proptest::prelude::*;

    /// A law that never adapts: `s0` fixed.
    #[derive(Debug, Clone, Copy)]
    struct Fixed(f64);
    impl AdaptiveLaw for Fixed {
        fn update(&mut self, _x: f64, _y: f64) -> f64 {
            self.0
        }
        fn s0(&self) -> f64 {
            self.0
        }
        fn gain(&self) -> f64 {
            0.0
        }
        fn prediction_error(&self) -> f64 {
            0.0
        }
        fn set_s0(&mut self, s0: f64) {
            self.0 = s0;
        }
        fn reset(&mut self) {}
        fn status(&self) -> Status {
            Status::OK
        }
    }

    fn mrac<L: AdaptiveLaw>(b0: f64, u_bound: Option<f64>, law: L) -> Mrac<L> {
        Mrac::new(MracParams { b0, u_bound }.try_build().unwrap(), law)
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn eq7_control_law_hand_computed_steps() {
        let mut m = mrac(0.5, None, Fixed(0.2));
        // u = -(1/0.5) (0.2 * 1 - (-0.3)) = -1.
        assert!(close(m.update(1.0, tracking_reference(0.3)), -1.0, 1e-15));
        // u = -2 (0.2 * (-0.5) - (-0.1)) = 0; then -2 (0.2 * 2 - 1.4) = 2.
        assert!(m.update(-0.5, tracking_reference(0.1)).abs() < 1e-16);
        assert!(close(m.update(2.0, 1.4), 2.0, 1e-15));
        assert!(m.status().is_ok());
    }

    #[test]
    fn eq21_isolation_law_with_eq10_eq11_adaptation_hand_computed() {
        // The paper's experiment settings: b0 = 0.9827, s0(0) = 7.07e-7, lambda_PA = 0.99.
        let law = Projection::new(
            ProjectionParams {
                s0_init: 7.07e-7,
                ..ProjectionParams::cb1()
            }
            .try_build()
            .unwrap(),
        );
        let mut m = mrac(0.9827, None, law);
        // k = 0: no adaptation; u = -(1/b0) (7.07e-7 * 0.8 + 0.5).
        let u0 = m.update(0.8, isolation_reference(0.0, 0.5));
        assert!(close(u0, -(7.07e-7 * 0.8 + 0.5) / 0.9827, 1e-15));
        // k = 1: y = 0.3 - b0 u0 = 0.8000005656, e = y - 0.8 s0(0) = 0.8,
        // rho = 0.99 + 0.64, s0 = 7.07e-7 + (0.8 / 1.63) 0.8.
        let u1 = m.update(0.3, isolation_reference(0.0, 0.6));
        let s0 = 7.07e-7 + 0.64 / 1.63;
        assert!(close(m.prediction_error(), 0.8, 1e-14));
        assert!(close(m.law().gain(), 1.63, 1e-15));
        assert!(close(m.s0(), s0, 1e-14));
        assert!(close(u1, -(s0 * 0.3 + 0.6) / 0.9827, 1e-14));
    }

    /// The process of Eq. (2): `w2(k) = -a1 w2(k-1) + b0 u(k-1)`.
    fn plant(a1: f64, b0: f64, w2: f64, u: f64) -> f64 {
        -a1 * w2 + b0 * u
    }

    #[test]
    fn eq2_eq6_model_matching_gives_the_reference_model() {
        // s0 = -a1 fixed: w2(k) = r(k-1), the model 1/z.
        let (a1, b0) = (-0.3, 0.9827);
        let mut m = mrac(b0, None, Fixed(-a1));
        let mut rng = Rng(3);
        let mut w2 = 0.0;
        for _ in 0..1000 {
            let r = rng.next();
            let u = m.update(w2, r);
            // The next sample of the plant's output, w2(k+1), is r(k).
            w2 = plant(a1, b0, w2, u);
            assert!((w2 - r).abs() < 1e-15, "{w2} {r}");
        }
        // With numbers that floating point represents exactly, it is exact.
        let (a1, b0) = (-0.25, 0.5);
        let mut m = mrac(b0, None, Fixed(-a1));
        let mut w2 = 0.0;
        for k in 0..200 {
            let r = ((k * 7) % 41 - 20) as f64 / 8.0;
            let u = m.update(w2, r);
            w2 = plant(a1, b0, w2, u);
            assert_eq!(w2.to_bits(), r.to_bits());
        }
    }

    #[test]
    fn eq7_adaptation_converges_to_the_matching_controller() {
        let (a1, b0) = (-0.6, 0.9827);
        let laws = [
            Law::Projection(pa(ProjectionParams::cb1())),
            Law::Projection(pa(ProjectionParams::default())),
            Law::Rls(rls(RlsParams::cb1())),
            Law::Rls(rls(RlsParams::default())),
        ];
        for law in laws {
            let mut m = mrac(b0, None, law);
            let mut w2 = 0.0;
            let mut error = 0.0;
            for k in 0..6000 {
                // -w(k) of a 1/6 Hz turbulence sampled at 1 ms, in deg/s.
                let r = tracking_reference(
                    -core::f64::consts::PI
                        * crate::math::sin(2.0 * core::f64::consts::PI * k as f64 / 6000.0),
                );
                let u = m.update(w2, r);
                w2 = plant(a1, b0, w2, u);
                error = w2 - r;
            }
            assert!(error.abs() < 1e-9, "{error}");
            assert!((m.s0() + a1).abs() < 1e-9, "{}", m.s0());
        }
    }

    #[test]
    fn cb1_order_literal_loop_bit_for_bit() {
        for b0 in [1.0, 0.9827] {
            let mut pa = mrac(b0, None, pa(ProjectionParams::cb1()));
            let mut rls = mrac(b0, None, rls(RlsParams::cb1()));
            // CB-1's MRAC, literally.
            let mut cb1 = Cb1Literal::new();
            let (mut w2_prev_pa, mut u_prev_pa) = (0.0f64, 0.0f64);
            let (mut w2_prev_rls, mut u_prev_rls) = (0.0f64, 0.0f64);
            // A synthetic loop: a nonlinear first-order "velocity loop" driven by u.
            let mut rng = Rng(11);
            let (mut w2m_pa, mut w2m_rls) = (0.0f64, 0.0f64);
            for k in 0..12_000 {
                let omega = core::f64::consts::PI
                    * crate::math::sin(2.0 * core::f64::consts::PI * k as f64 * 1e-3 / 6.0);
                if k > 0 {
                    cb1.pa_step(w2m_pa, b0, u_prev_pa, w2_prev_pa);
                    cb1.rls_step(w2m_rls, b0, u_prev_rls, w2_prev_rls);
                }
                let (s0_pa, s0_rls, p) = (cb1.s_pa, cb1.s_rls, cb1.p);
                let u_pa = -(1.0 / b0) * (s0_pa * w2m_pa - (0.0 - omega));
                let u_rls = -(1.0 / b0) * (s0_rls * w2m_rls - (0.0 - omega));

                let out_pa = pa.update(w2m_pa, isolation_reference(0.0, omega));
                let out_rls = rls.update(w2m_rls, isolation_reference(0.0, omega));
                assert_eq!(out_pa.to_bits(), u_pa.to_bits(), "PA, k = {k}");
                assert_eq!(pa.s0().to_bits(), s0_pa.to_bits());
                assert_eq!(out_rls.to_bits(), u_rls.to_bits(), "RLS, k = {k}");
                assert_eq!(rls.s0().to_bits(), s0_rls.to_bits());
                assert_eq!(rls.law().gain().to_bits(), p.to_bits());

                w2_prev_pa = w2m_pa;
                u_prev_pa = u_pa;
                w2_prev_rls = w2m_rls;
                u_prev_rls = u_rls;
                let step = |w2: f64, u: f64, n: f64| {
                    0.2 * w2 + 0.75 * u - 0.05 * crate::math::signum0(w2) + 0.01 * n
                };
                let n = rng.next();
                w2m_pa = step(w2m_pa, u_pa, n);
                w2m_rls = step(w2m_rls, u_rls, n);
            }
        }
    }

    #[test]
    fn non_finite_inputs_hold_and_bound_saturates() {
        let law = pa(ProjectionParams::default());
        let mut m = mrac(1.0, Some(2.0), law);
        assert!(close(m.update(0.5, 1.0), 1.0, 1e-15));
        let before = *m.state();
        let law_before = *m.law();
        assert_eq!(m.update(f64::NAN, 1.0).to_bits(), 1.0f64.to_bits());
        assert_eq!(m.status(), Status::NON_FINITE_INPUT);
        assert_eq!(m.update(0.1, f64::NEG_INFINITY).to_bits(), 1.0f64.to_bits());
        assert_eq!(m.state(), &before);
        assert_eq!(m.law(), &law_before);
        assert_eq!(m.update(0.0, 5.0).to_bits(), 2.0f64.to_bits());
        assert!(m.status().contains(Status::SATURATED));
        assert_eq!(m.update(0.0, -5.0).to_bits(), (-2.0f64).to_bits());
        // Overflow of s0 w2 - r: the last command is held.
        let mut m = mrac(1.0, None, Fixed(0.9));
        m.update(0.0, 1.0);
        assert_eq!(m.update(1e308, -1.7e308).to_bits(), 1.0f64.to_bits());
        assert!(m.status().contains(Status::NON_FINITE_RESULT));
        // The law's flags come through.
        let law = rls(RlsParams::default());
        let mut m = mrac(1.0, None, law);
        m.update(1.0, 0.0);
        m.update(3.0, 0.0); // e = 3: s0 = 3000 / 1000.95 projected onto 1
        assert!(m.status().contains(Status::PARAMETER_AT_BOUND));
        m.law_mut().set_s0(0.25);
        assert!(close(m.s0(), 0.25, 0.0));
        m.reset();
        assert_eq!(m.state(), &MracState::default());
        assert_eq!(m.s0().to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn try_build_names_the_field() {
        let bad = |b0, u_bound| MracParams { b0, u_bound }.try_build();
        assert_eq!(bad(f64::NAN, None), Err(Error::NonFinite("b0")));
        crate::error::assert_inconsistent(bad(1e-9, None), "b0");
        assert!(bad(-0.9, None).is_ok());
        crate::error::assert_out_of_range(bad(1.0, Some(0.0)), "u_bound");
        assert_eq!(bad(1.0, Some(f64::INFINITY)).unwrap().u_bound(), None);
        assert_eq!(bad(1.0, Some(3.0)).unwrap().u_bound(), Some(3.0));
    }

    fn any_input() -> impl Strategy<Value = f64> {
        prop_oneof![
            4 => -10.0..10.0f64,
            1 => any::<f64>(),
            1 => Just(f64::NAN),
            1 => Just(f64::INFINITY),
            1 => Just(f64::NEG_INFINITY),
            1 => -1e200..1e200f64,
        ]
    }

    proptest! {
        #[test]
        fn command_is_finite_and_bounded_for_any_input(
            inputs in proptest::collection::vec((any_input(), any_input()), 1..200),
            b0 in prop_oneof![0.01..10.0f64, -10.0..-0.01f64],
            u_bound in prop_oneof![Just(None), (0.1..100.0f64).prop_map(Some)],
            kind in 0..4usize,
        ) {
            let law = match kind {
                0 => Law::Projection(pa(ProjectionParams::cb1())),
                1 => Law::Projection(pa(ProjectionParams::default())),
                2 => Law::Rls(rls(RlsParams::cb1())),
                _ => Law::Rls(Rls::new(RlsParams {
                    safeguards: Safeguards { dead_zone: 0.01, ..Safeguards::default() },
                    ..RlsParams::default()
                }.try_build().unwrap())),
            };
            let mut m = mrac(b0, u_bound, law);
            let bound = u_bound.unwrap_or(f64::INFINITY);
            for (w2, r) in inputs {
                let u = m.update(w2, r);
                prop_assert!(u.is_finite() && u.abs() <= bound);
                prop_assert!(m.s0().is_finite() && m.prediction_error().is_finite());
            }
        }
    }
}
