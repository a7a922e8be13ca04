//! The controller of the inner azimuth gimbal, composed from the blocks: the
//! three controller generations of the paper in one real-time step.
//!
//! ```text
//!   Pi       (Fig. 1):  e = u_ref - w1
//!   PiNffcs  (Fig. 1):  e = u_ref - w1,       ff = NFFCS(w2_hat, theta2_hat)
//!   Mrac     (Fig. 5):  w_obs = observer(...)                      (Eq. (18))
//!                       w2c = w2_hat + w2a_hat
//!                       u = MRAC(w2c, u_ref - w_obs)               (Eq. (21))
//!                       e = u - w2c,          ff = NFFCS(w2_hat, theta2_hat)
//!   all:                v = clamp(kp n + ki I + ff),  n = notch(e),  I += ts n
//! ```
//!
//! In the MRAC configuration the velocity loop is closed on the rate relative
//! to the carrier, `w2c`: the IAG resolver's rate `w2_hat` (relative to the
//! outer gimbal, whose bearing friction the NFFCS compensates) plus the OAG
//! resolver's `w2a_hat` (exact for a level platform, Eq. (17)), because that is the process `u -> w2` that
//! Eq. (19) identifies and the MRAC is designed for (DESIGN §2; on a still
//! carrier `w1 = w2`). With `b0 = 1`, `s0 = 0` and an ideal observer the
//! MRAC loop reduces to the PI + NFFCS loop. The MRAC may run at a multiple
//! of the velocity-loop period (`mrac_divider`); its output is held in
//! between. The notch acts on the error, ahead of the PI, so that the bound
//! and the anti-windup see the whole control voltage.

use crate::adaptive_law::{AdaptiveLaw, Law, LawParams};
use crate::error::{Error, zero_count};
use crate::feedforward::{Nffcs, NffcsParams};
use crate::filter::{Notch, NotchParams};
use crate::friction::FrictionModel;
use crate::mrac::{Mrac, MracParams, isolation_reference};
use crate::observer::{Observer, ObserverInput, ObserverParams};
use crate::pi::{Pi, PiParams};
use crate::status::Status;
use crate::supervisor::{Supervisor, SupervisorParams};
use macro_rules_attribute::apply;

/// Which of the paper's controllers runs.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Mode {
    /// The original PI control system (Fig. 1 without compensation).
    Pi,
    /// PI with the nonlinear friction feed-forward compensation (Fig. 1).
    #[default]
    PiNffcs,
    /// PI + NFFCS + discrete-time direct MRAC with the turbulence observer (Fig. 5).
    Mrac,
}

/// Settings of the whole controller.
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
pub struct ControllerParams {
    /// Which controller runs.
    pub mode: Mode,
    /// Velocity-loop reference `u_ref`, deg/s (0: hold the line of sight).
    pub u_ref: f64,
    /// The PI controller with its bound.
    pub pi: PiParams,
    /// The notch filter, if any.
    pub notch: Option<NotchParams>,
    /// The friction feed-forward (used by `PiNffcs` and `Mrac`).
    pub nffcs: NffcsParams,
    /// The MRAC control law (used by `Mrac`).
    pub mrac: MracParams,
    /// The adaptive law (used by `Mrac`).
    pub law: LawParams,
    /// The turbulence observer (used by `Mrac`).
    pub observer: ObserverParams,
    /// MRAC period in velocity-loop periods, `>= 1`.
    pub mrac_divider: u32,
    /// Fallback from MRAC to PI + NFFCS when the adaptive loop misbehaves
    /// (used by `Mrac`; off by default).
    pub supervisor: SupervisorParams,
}

impl Default for ControllerParams {
    /// CB-1's controller in `PiNffcs` mode, PA law, no notch, raw observer.
    fn default() -> Self {
        ControllerParams {
            mode: Mode::PiNffcs,
            u_ref: 0.0,
            pi: PiParams {
                anti_windup: crate::pi::AntiWindup::None,
                ..PiParams::default()
            },
            notch: None,
            nffcs: NffcsParams::default(),
            mrac: MracParams::default(),
            law: LawParams::Projection(crate::adaptive_law::ProjectionParams::cb1()),
            observer: ObserverParams::RAW,
            mrac_divider: 1,
            supervisor: SupervisorParams::default(),
        }
    }
}

/// Accepted `u_ref`, V.
pub const U_REF_RANGE: crate::Range = crate::Range::FINITE;
/// Accepted `mrac_divider` (a `u32`).
pub const MRAC_DIVIDER_RANGE: crate::Range = crate::Range::integers(1.0, u32::MAX as f64);

impl ControllerParams {
    /// Validates every part for velocity-loop period `ts` (s) and builds the
    /// controller at rest, with `model` as the compensator's friction model
    /// (the identified one, never the plant's truth).
    pub fn try_build<M: FrictionModel>(&self, ts: f64, model: M) -> Result<Controller<M>, Error> {
        let u_ref = U_REF_RANGE.check("u_ref", self.u_ref)?;
        let pi = Pi::new(self.pi.try_build(ts)?);
        let notch = match &self.notch {
            Some(n) => Some(Notch::new(n.try_build(ts)?)),
            None => None,
        };
        let nffcs = Nffcs::new(self.nffcs.try_build(ts)?, model);
        let mrac = Mrac::new(self.mrac.try_build()?, self.law.try_build()?);
        let observer = Observer::new(self.observer.try_build(ts)?);
        let supervisor = Supervisor::new(self.supervisor.try_build(ts)?);
        if !MRAC_DIVIDER_RANGE.contains(f64::from(self.mrac_divider)) {
            return Err(zero_count("mrac_divider", u32::MAX as f64));
        }
        Ok(Controller {
            mode: self.mode,
            u_ref,
            pi,
            notch,
            nffcs,
            mrac,
            observer,
            supervisor,
            divider: self.mrac_divider,
            tick: 0,
            out: ControllerOutput::default(),
        })
    }
}

/// What the controller reads at one period, in the controller's units.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurements {
    /// Gyro rate of the IAG relative to inertial space, `w1`, deg/s.
    pub w1: f64,
    /// IAG rate relative to its carrier (resolver-based estimate), `w2_hat`, deg/s.
    pub w2: f64,
    /// IAG angle from its resolver, `theta2_hat`, deg.
    pub theta2: f64,
    /// Inner elevation gimbal angle `th_e`, deg.
    pub theta_e: f64,
    /// Outer elevation gimbal angle `th_E`, deg.
    pub theta_big_e: f64,
    /// OAG rate relative to the carrier, `w2A_hat`, deg/s.
    pub w2a: f64,
}

/// What the controller computed at one period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ControllerOutput {
    /// Control voltage to the amplifier, V (bounded).
    pub v: f64,
    /// MRAC output (the velocity-loop command), deg/s; `u_ref` in the other modes.
    pub u: f64,
    /// Friction feed-forward voltage, V (0 in `Pi` mode).
    pub ff: f64,
    /// Observed turbulence, deg/s (0 unless `Mrac`).
    pub w_obs: f64,
    /// Adaptive parameter `s0` (0 unless `Mrac`).
    pub s0: f64,
    /// Weight of the supervisor's fallback loop, in `[0, 1]` (0: MRAC drives).
    pub fallback: f64,
    /// Union of the flags of every block that ran.
    pub status: Status,
}

/// The controller: every block's configuration and state.
#[derive(Debug, Clone)]
pub struct Controller<M: FrictionModel, L: AdaptiveLaw = Law> {
    mode: Mode,
    u_ref: f64,
    pi: Pi,
    notch: Option<Notch>,
    nffcs: Nffcs<M>,
    mrac: Mrac<L>,
    observer: Observer,
    supervisor: Supervisor,
    divider: u32,
    tick: u32,
    out: ControllerOutput,
}

impl<M: FrictionModel, L: AdaptiveLaw> Controller<M, L> {
    /// One velocity-loop period. `w_obs` replaces the observer's estimate when
    /// given (an ideal observer, as in the CB-1 benchmark and simulations).
    // Always inlined: in a simulation's loop over lanes the output is then
    // built in place, not copied out once a period.
    #[inline(always)]
    pub fn update(&mut self, m: &Measurements, w_obs: Option<f64>) -> ControllerOutput {
        let mut status = Status::OK;
        let (e, ff) = match self.mode {
            Mode::Pi => (self.u_ref - m.w1, 0.0),
            Mode::PiNffcs => {
                let ff = self.nffcs.update(m.w2, m.theta2);
                status |= self.nffcs.status();
                (self.u_ref - m.w1, ff)
            }
            Mode::Mrac => {
                // An ideal observer's value replaces the estimate; the observer
                // then does not run (its filters resume from where they were
                // if the replacement stops).
                let w_obs = match w_obs {
                    Some(w) if w.is_finite() => w,
                    _ => {
                        let observed = self.observer.update(&ObserverInput {
                            w1: m.w1,
                            w2: m.w2,
                            theta_e: m.theta_e,
                            theta_big_e: m.theta_big_e,
                            w2a: m.w2a,
                        });
                        status |= self.observer.status();
                        observed
                    }
                };
                self.out.w_obs = w_obs;
                // The process of Eq. (19) is u -> the IAG's rate relative to
                // the carrier: the resolver's rate relative to the outer
                // gimbal plus the outer gimbal's own (Eq. (17) at a level
                // platform), which on a still carrier is w1.
                let w2c = m.w2 + m.w2a;
                if self.tick == 0 {
                    self.mrac
                        .update(w2c, isolation_reference(self.u_ref, w_obs));
                    status |= self.mrac.status();
                }
                self.tick += 1;
                if self.tick >= self.divider {
                    self.tick = 0;
                }
                self.out.u = self.mrac.output();
                self.out.s0 = self.mrac.s0();
                let ff = self.nffcs.update(m.w2, m.theta2);
                status |= self.nffcs.status();
                let e_mrac = self.out.u - w2c;
                let beta = self.supervisor.update(self.mrac.prediction_error(), status);
                self.out.fallback = beta;
                let e = if beta > 0.0 {
                    let e_fallback = self.u_ref - m.w1;
                    let e = e_mrac + beta * (e_fallback - e_mrac);
                    // The command equivalent to what the velocity loop is given.
                    self.mrac.set_applied_command(e + w2c);
                    e
                } else {
                    e_mrac
                };
                (e, ff)
            }
        };
        let n = match &mut self.notch {
            Some(notch) => {
                let n = notch.update(e);
                status |= notch.status();
                n
            }
            None => e,
        };
        self.out.v = self.pi.update(n, ff);
        status |= self.pi.status();
        self.out.ff = ff;
        if self.mode != Mode::Mrac {
            self.out.u = self.u_ref;
        }
        self.out.status = status;
        self.out
    }

    /// Changes the velocity-loop reference `u_ref` (deg/s) from this period
    /// on, e.g. to apply an identification signal (Eq. (20)); a non-finite value
    /// is ignored.
    pub fn set_reference(&mut self, u_ref: f64) {
        if u_ref.is_finite() {
            self.u_ref = u_ref;
        }
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.pi.reset();
        if let Some(n) = &mut self.notch {
            n.reset();
        }
        self.nffcs.reset();
        self.mrac.reset();
        self.observer.reset();
        self.supervisor.reset();
        self.tick = 0;
        self.out = ControllerOutput::default();
    }

    /// Which controller runs.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// The last output.
    pub fn output(&self) -> &ControllerOutput {
        &self.out
    }

    /// The MRAC block.
    pub fn mrac(&self) -> &Mrac<L> {
        &self.mrac
    }

    /// The PI block.
    pub fn pi(&self) -> &Pi {
        &self.pi
    }

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adaptive_law::{ProjectionParams, RlsParams};
    use crate::friction::StribeckParams;
    use crate::math::RAD_PER_DEG;
    use proptest::prelude::*;

    fn cb1(mode: Mode, law: LawParams) -> Controller<crate::friction::StribeckConfig> {
        let params = ControllerParams {
            mode,
            law,
            ..ControllerParams::default()
        };
        params
            .try_build(1e-3, StribeckParams::default().try_build().unwrap())
            .unwrap()
    }

    const B0: f64 = 1.0;

    /// CB-1's controller, literally as CB1.md writes it.
    struct Literal {
        i: f64,
        ff: f64,
        s0: f64,
        rho: f64,
        p: f64,
        w2_prev: f64,
        u_prev: f64,
        k: usize,
    }

    fn tf(w: f64) -> f64 {
        let s = crate::math::signum0(w);
        (0.04 + (0.06 - 0.04) * (-(w.abs() / 0.01).powi(2)).exp()) * s + 0.02 * w
    }

    impl Literal {
        fn step(&mut self, mode: &str, w1m: f64, w2m: f64, omega: f64) -> f64 {
            let e;
            let mut ff_on = mode != "pi";
            if mode == "pa" || mode == "rls" {
                if self.k > 0 {
                    let err = w2m - B0 * self.u_prev - self.w2_prev * self.s0;
                    if mode == "pa" {
                        self.rho = 0.99 * self.rho + self.w2_prev * self.w2_prev;
                        self.s0 += (self.w2_prev / self.rho) * err;
                    } else {
                        let den = 0.95 + self.p * self.w2_prev * self.w2_prev;
                        self.s0 += self.p * self.w2_prev / den * err;
                        self.p =
                            (self.p - self.p * self.p * self.w2_prev * self.w2_prev / den) / 0.95;
                    }
                }
                let u = -(1.0 / B0) * (self.s0 * w2m - (0.0 - omega));
                e = u - w2m;
                self.w2_prev = w2m;
                self.u_prev = u;
            } else {
                e = 0.0 - w1m;
                ff_on = mode == "nffcs";
            }
            self.i += e * 1e-3;
            let mut v = 0.5 * e + 20.0 * self.i;
            if ff_on {
                self.ff += 0.2 * (0.9 * tf(w2m * RAD_PER_DEG) / 0.6 - self.ff);
                v += self.ff;
            }
            self.k += 1;
            v.clamp(-10.0, 10.0)
        }
    }

    #[test]
    fn cb1_controller_step_matches_the_literal_specification() {
        let modes = [
            (
                "pi",
                Mode::Pi,
                LawParams::Projection(ProjectionParams::cb1()),
            ),
            (
                "nffcs",
                Mode::PiNffcs,
                LawParams::Projection(ProjectionParams::cb1()),
            ),
            (
                "pa",
                Mode::Mrac,
                LawParams::Projection(ProjectionParams::cb1()),
            ),
            ("rls", Mode::Mrac, LawParams::Rls(RlsParams::cb1())),
        ];
        for (name, mode, law) in modes {
            let mut c = cb1(mode, law);
            let mut lit = Literal {
                i: 0.0,
                ff: 0.0,
                s0: 0.0,
                rho: 1.0,
                p: 1000.0,
                w2_prev: 0.0,
                u_prev: 0.0,
                k: 0,
            };
            for k in 0..3000 {
                let t = k as f64 * 1e-3;
                let omega = core::f64::consts::PI * (2.0 * core::f64::consts::PI * t / 6.0).sin();
                let w1m = 0.3 * (7.0 * t).sin() + 0.05 * (31.0 * t).cos();
                let w2m = w1m - omega;
                let m = Measurements {
                    w1: w1m,
                    w2: w2m,
                    ..Measurements::default()
                };
                let v = c.update(&m, Some(omega)).v;
                let expected = lit.step(name, w1m, w2m, omega);
                // The friction model multiplies by a precomputed 1/ws where CB-1
                // divides by ws: at most an ulp or so, amplified by nothing.
                assert!(
                    (v - expected).abs() <= 1e-12 * expected.abs().max(1.0),
                    "{name} at k = {k}: {v} vs {expected}"
                );
                if name == "pi" {
                    assert_eq!(v.to_bits(), expected.to_bits(), "{name} at k = {k}");
                }
            }
        }
    }

    #[test]
    fn mrac_with_unit_gain_and_zero_s0_reduces_to_the_velocity_loop_on_w2() {
        // b0 = 1, s0 frozen at 0 (lambda = 1, dead zone huge): u = -w_obs, e = -w_obs - w2.
        let law = LawParams::Projection(ProjectionParams {
            safeguards: crate::adaptive_law::Safeguards {
                dead_zone: 1e300,
                ..Default::default()
            },
            ..ProjectionParams::default()
        });
        let mut c = cb1(Mode::Mrac, law);
        let mut p = cb1(Mode::PiNffcs, law);
        for k in 0..500 {
            let omega = (k as f64 * 0.01).sin();
            let w1 = 0.1 * (k as f64 * 0.03).cos();
            let m = Measurements {
                w1,
                w2: w1 - omega,
                ..Measurements::default()
            };
            let a = c.update(&m, Some(omega)).v;
            let b = p.update(&m, None).v;
            assert!((a - b).abs() < 1e-12, "k = {k}");
        }
    }

    #[test]
    fn mrac_divider_holds_the_command() {
        let mut params = ControllerParams {
            mode: Mode::Mrac,
            mrac_divider: 4,
            ..ControllerParams::default()
        };
        let model = StribeckParams::default().try_build().unwrap();
        let mut c = params.try_build(1e-3, model).unwrap();
        let mut us = [0.0; 8];
        for (k, u) in us.iter_mut().enumerate() {
            let m = Measurements {
                w2: k as f64,
                ..Measurements::default()
            };
            *u = c.update(&m, Some(1.0 + k as f64)).u;
        }
        assert_eq!(us[0].to_bits(), us[3].to_bits());
        assert_eq!(us[4].to_bits(), us[7].to_bits());
        assert!((us[0] - us[4]).abs() > 0.0);
        params.mrac_divider = 0;
        crate::error::assert_out_of_range(params.try_build(1e-3, model), "mrac_divider");
    }

    #[test]
    fn supervisor_falls_back_on_a_sensor_fault_and_returns_bumplessly() {
        let params = ControllerParams {
            mode: Mode::Mrac,
            law: LawParams::Rls(RlsParams::default()),
            supervisor: crate::supervisor::SupervisorParams {
                enabled: true,
                error_threshold: 0.5,
                recovery_time: 0.1,
                blend_time: 0.02,
                ..Default::default()
            },
            ..ControllerParams::default()
        };
        let model = StribeckParams::default().try_build().unwrap();
        let mut c = params.try_build(1e-3, model).unwrap();
        // The CB-1 gimbal without friction, one Euler step a period:
        // w2(k+1) = w2(k) + (Ke / J) ts v (deg/s), on a carrier turning at omega.
        let mut w2 = 0.0;
        let mut onsets = Vec::new();
        let mut prev_fallback = 0.0;
        let mut max_step: f64 = 0.0;
        let mut last_v = 0.0;
        let mut fell_back = false;
        for k in 0..1000 {
            let omega = (k as f64 * 0.003).sin();
            let faulty = (300..310).contains(&k);
            let m = Measurements {
                w1: if faulty { f64::NAN } else { w2 + omega },
                w2: if faulty { f64::NAN } else { w2 },
                ..Measurements::default()
            };
            let out = c.update(&m, Some(omega));
            fell_back |= out.fallback > 0.0;
            if out.fallback > 0.0 && prev_fallback <= 0.0 {
                onsets.push(k);
            }
            prev_fallback = out.fallback;
            if k > 10 {
                max_step = max_step.max((out.v - last_v).abs());
            }
            last_v = out.v;
            w2 += 0.6 / 0.05 * 1e-3 * out.v * crate::math::DEG_PER_RAD;
            assert!(out.v.is_finite() && (0.0..=1.0).contains(&out.fallback));
        }
        assert!(fell_back);
        assert_eq!(onsets, [300], "fallbacks at {onsets:?}");
        assert_eq!(
            c.output().fallback.to_bits(),
            0.0f64.to_bits(),
            "returned to MRAC"
        );
        assert!(max_step < 1.0, "a bump of {max_step} V");
    }

    proptest! {
        #[test]
        fn any_measurement_gives_a_bounded_voltage(
            xs in proptest::collection::vec(
                (prop_oneof![any::<f64>(), -100.0..100.0f64, Just(f64::NAN)],
                 prop_oneof![any::<f64>(), -100.0..100.0f64],
                 prop_oneof![any::<f64>(), -90.0..90.0f64]), 1..100),
            mode in 0..3usize,
        ) {
            let mode = [Mode::Pi, Mode::PiNffcs, Mode::Mrac][mode];
            let mut c = cb1(mode, LawParams::Rls(RlsParams::default()));
            for (a, b, th) in xs {
                let m = Measurements { w1: a, w2: b, theta2: th, theta_e: th, theta_big_e: -th, w2a: a };
                let out = c.update(&m, None);
                prop_assert!(out.v.is_finite() && out.v.abs() <= 10.0);
                prop_assert!(out.u.is_finite() && out.s0.is_finite() && out.w_obs.is_finite());
                prop_assert!((-1.0..=1.0).contains(&out.s0));
            }
        }
    }
}
