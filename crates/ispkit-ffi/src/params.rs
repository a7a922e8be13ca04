//! The parameter structs of the C interface: plain C structs mirroring the
//! core's `*Params` (and so a scenario's `[controller]` table and its
//! compensator model), field for field and in the same units.
//!
//! Where the core has a choice (an enum) the C struct has a selector field
//! (`kind`, `mode`, `anti_windup`) and the numbers of every alternative;
//! where it has an optional setting, the value that means "off" (an infinite
//! bound, a zero floor) or an `enabled` flag (non-zero: on).

use ispkit_core::adaptive_law::{LawParams, ProjectionParams, RlsParams, Safeguards};
use ispkit_core::controller::{ControllerParams, Mode};
use ispkit_core::feedforward::NffcsParams;
use ispkit_core::filter::{NotchParams, SmoothingParams};
use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_core::mrac::MracParams;
use ispkit_core::observer::ObserverParams;
use ispkit_core::pi::{AntiWindup, PiParams};
use ispkit_core::supervisor::SupervisorParams;

use crate::error::Failure;

/// Smoothing given by its factor `alpha` in `(0, 1]` (1: no smoothing).
pub const ISPKIT_SMOOTHING_ALPHA: u32 = 0;
/// Smoothing given by its cut-off frequency, Hz: `alpha = 1 - exp(-2 pi fc ts)`.
pub const ISPKIT_SMOOTHING_CUTOFF_HZ: u32 = 1;
/// Smoothing given by its time constant, s: `alpha = 1 - exp(-ts / tau)`.
pub const ISPKIT_SMOOTHING_TIME_CONSTANT: u32 = 2;

/// The integrator always integrates (the paper's plain PI).
pub const ISPKIT_ANTI_WINDUP_NONE: u32 = 0;
/// Conditional integration at the bound.
pub const ISPKIT_ANTI_WINDUP_CONDITIONAL: u32 = 1;
/// Back-calculation with time constant `tracking_time`.
pub const ISPKIT_ANTI_WINDUP_BACK_CALCULATION: u32 = 2;

/// The improved projection algorithm, Eqs. (10)-(11).
pub const ISPKIT_LAW_PROJECTION: u32 = 0;
/// The fading-memory RLS, Eq. (13).
pub const ISPKIT_LAW_RLS: u32 = 1;

/// The original PI control system (Fig. 1 without compensation).
pub const ISPKIT_MODE_PI: u32 = 0;
/// PI with the nonlinear friction feed-forward compensation (Fig. 1).
pub const ISPKIT_MODE_PI_NFFCS: u32 = 1;
/// PI + NFFCS + discrete-time direct MRAC with the turbulence observer (Fig. 5).
pub const ISPKIT_MODE_MRAC: u32 = 2;

/// The first-order smoothing filter `y(k) = y(k-1) + alpha (x(k) - y(k-1))`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_smoothing_params {
    /// `ISPKIT_SMOOTHING_ALPHA`, `_CUTOFF_HZ` or `_TIME_CONSTANT`.
    pub kind: u32,
    /// The factor (dimensionless), the cut-off (Hz) or the time constant (s).
    pub value: f64,
}

/// The PI controller with its bound of control quantity (Fig. 1):
/// `v = clamp(kp e + ki I + ff, v_min, v_max)`, `I += ts e`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_pi_params {
    /// Proportional gain, V/(deg/s); `>= 0`.
    pub kp: f64,
    /// Integral gain, V/deg; `>= 0`.
    pub ki: f64,
    /// Lower bound of the control voltage, V.
    pub v_min: f64,
    /// Upper bound of the control voltage, V; `> v_min`.
    pub v_max: f64,
    /// `ISPKIT_ANTI_WINDUP_NONE`, `_CONDITIONAL` or `_BACK_CALCULATION`.
    pub anti_windup: u32,
    /// Back-calculation's tracking time constant, s (used by it alone).
    pub tracking_time: f64,
}

/// The notch filter on the velocity error (Fig. 1).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_notch_params {
    /// Centre frequency, Hz; below the Nyquist frequency `1 / (2 ts)`.
    pub center_hz: f64,
    /// Width, Hz; in `(0, 2 center_hz]`.
    pub width_hz: f64,
    /// Attenuation at the centre, dB; in `[0, 120]`.
    pub depth_db: f64,
}

/// One classic Stribeck curve (Section II.A):
/// `Tf(w) = [Tc + (Ts - Tc) exp(-(|w| / ws)^delta)] sgn(w) + B w`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_stribeck_params {
    /// Coulomb friction `Tc`, N m; `>= 0`.
    pub coulomb: f64,
    /// Static (breakaway) friction `Ts`, N m; `>= 0` (`static` in files).
    pub static_friction: f64,
    /// Stribeck velocity `ws`, rad/s; `> 0`.
    pub stribeck_velocity: f64,
    /// Shape exponent `delta`, in `[0.1, 10]`.
    pub exponent: f64,
    /// Viscous coefficient `B`, N m s/rad; `>= 0`.
    pub viscous: f64,
}

/// The compensator's friction model: the improved Stribeck model of Section
/// II.A, one curve per sub-movement (direction of motion x half-plane of the
/// gimbal angle) and a torque bias per half-plane, SI units. It has a fixed
/// size (22 numbers): any model a scenario can name fits.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_compensator_params {
    /// Positive direction, left half-plane (`theta <= 0`).
    pub pos_left: ispkit_stribeck_params,
    /// Positive direction, right half-plane.
    pub pos_right: ispkit_stribeck_params,
    /// Negative direction, left half-plane.
    pub neg_left: ispkit_stribeck_params,
    /// Negative direction, right half-plane.
    pub neg_right: ispkit_stribeck_params,
    /// Torque bias in the left half-plane, N m; finite.
    pub bias_left: f64,
    /// Torque bias in the right half-plane, N m; finite.
    pub bias_right: f64,
}

/// The NFFCS (Section II.B): `ff = smooth(gamma Tf(w2_hat, theta2_hat) / Ke)`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_nffcs_params {
    /// Attenuation `gamma`, in `(0, 1]`.
    pub gamma: f64,
    /// Torque constant of motor and amplifier `Ke`, N m/V; `> 0`.
    pub ke: f64,
    /// Smoothing of the compensation voltage.
    pub smoothing: ispkit_smoothing_params,
}

/// The MRAC control law, Eq. (7)/(21): `u(k) = -(1/b0) [s0(k) w2(k) - r(k)]`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_mrac_params {
    /// Input gain `b0 = r0`, (deg/s)/(deg/s); `|b0| >= 1e-6`.
    pub b0: f64,
    /// Bound on `|u|`, deg/s; positive, `INFINITY` for none.
    pub u_bound: f64,
}

/// Protections of the adaptive laws against their known failure modes.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_safeguards {
    /// Non-zero: exactly the paper's recursion, every other field ignored.
    pub pure_law: u32,
    /// Projection of `s0` onto `[s0_min, s0_max]`; `-INFINITY, INFINITY`: none.
    pub s0_min: f64,
    /// Upper end of the projection set.
    pub s0_max: f64,
    /// RLS: bound on `P`, (deg/s)^-2; `INFINITY`: none.
    pub p_max: f64,
    /// PA: floor on `rho`, (deg/s)^2; `0`: none.
    pub rho_min: f64,
    /// Dead zone on the prediction error, deg/s; `0`: none.
    pub dead_zone: f64,
}

/// The adaptive law of `s0`: PA, Eqs. (10)-(11), or RLS, Eq. (13).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_law_params {
    /// `ISPKIT_LAW_PROJECTION` or `ISPKIT_LAW_RLS`.
    pub kind: u32,
    /// Forgetting factor `lambda_PA` or `lambda_RLS`, in `(0, 1]`.
    pub lambda: f64,
    /// PA: `rho(0)`, (deg/s)^2, positive.
    pub rho0: f64,
    /// RLS: `P(0)`, (deg/s)^-2, positive.
    pub p0: f64,
    /// Initial estimate `s0(0)`.
    pub s0_init: f64,
    /// Safeguards.
    pub safeguards: ispkit_safeguards,
}

/// The turbulence observer, Eq. (18), with its filters on the measured values.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_observer_params {
    /// Filter on the gyro rate `w1`.
    pub w1_filter: ispkit_smoothing_params,
    /// Filter on the IAG resolver rate `w2_hat`.
    pub w2_filter: ispkit_smoothing_params,
    /// Filter on the OAG resolver rate `w2A_hat`.
    pub w2a_filter: ispkit_smoothing_params,
    /// Filter on the IEG angle `th_e`.
    pub theta_e_filter: ispkit_smoothing_params,
    /// Filter on the OEG angle `th_E`.
    pub theta_big_e_filter: ispkit_smoothing_params,
    /// Smallest `|cos(th_e + th_E)|` divided by, in `(0, 1]`.
    pub min_denominator: f64,
    /// Bound of `|w_obs|`, deg/s; positive.
    pub output_bound: f64,
}

/// The supervisor's fallback from MRAC to PI + NFFCS.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_supervisor_params {
    /// Non-zero: the supervisor acts.
    pub enabled: u32,
    /// Prediction error counted as bad, deg/s; positive.
    pub error_threshold: f64,
    /// How long a bad prediction error is tolerated, s; `>= 0`.
    pub error_time: f64,
    /// How long `s0` may sit at its bound, s; `>= 0`.
    pub bound_time: f64,
    /// Fault-free time before returning to MRAC, s; `>= 0`.
    pub recovery_time: f64,
    /// Duration of the bumpless transfer, s; `>= 0`.
    pub blend_time: f64,
}

/// Every field of a scenario's `[controller]` table and its compensator
/// model, in the scenario's units.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ispkit_controller_params {
    /// `ISPKIT_MODE_PI`, `_PI_NFFCS` or `_MRAC`.
    pub mode: u32,
    /// Velocity-loop reference `u_ref`, deg/s.
    pub u_ref: f64,
    /// The PI controller with its bound.
    pub pi: ispkit_pi_params,
    /// Non-zero: the notch filter runs.
    pub notch_enabled: u32,
    /// The notch filter (used when `notch_enabled`).
    pub notch: ispkit_notch_params,
    /// The friction feed-forward.
    pub nffcs: ispkit_nffcs_params,
    /// The MRAC control law.
    pub mrac: ispkit_mrac_params,
    /// The adaptive law.
    pub law: ispkit_law_params,
    /// The turbulence observer.
    pub observer: ispkit_observer_params,
    /// MRAC period in velocity-loop periods, `>= 1`.
    pub mrac_divider: u32,
    /// The supervisor.
    pub supervisor: ispkit_supervisor_params,
    /// The compensator's friction model (`[compensator]`), SI.
    pub compensator: ispkit_compensator_params,
    /// The sample time these settings were written for (a scenario's
    /// `timing.ts`), s: informative, `ispkit_controller_init` takes its own.
    pub ts_s: f64,
}

// ---------------------------------------------------------------------------
// Rust -> C

impl From<SmoothingParams> for ispkit_smoothing_params {
    fn from(s: SmoothingParams) -> Self {
        let (kind, value) = match s {
            SmoothingParams::Alpha(a) => (ISPKIT_SMOOTHING_ALPHA, a),
            SmoothingParams::CutoffHz(f) => (ISPKIT_SMOOTHING_CUTOFF_HZ, f),
            SmoothingParams::TimeConstant(t) => (ISPKIT_SMOOTHING_TIME_CONSTANT, t),
        };
        ispkit_smoothing_params { kind, value }
    }
}

impl From<PiParams> for ispkit_pi_params {
    fn from(p: PiParams) -> Self {
        let (anti_windup, tracking_time) = match p.anti_windup {
            AntiWindup::None => (ISPKIT_ANTI_WINDUP_NONE, 0.0),
            AntiWindup::Conditional => (ISPKIT_ANTI_WINDUP_CONDITIONAL, 0.0),
            AntiWindup::BackCalculation { tracking_time } => {
                (ISPKIT_ANTI_WINDUP_BACK_CALCULATION, tracking_time)
            }
        };
        ispkit_pi_params {
            kp: p.kp,
            ki: p.ki,
            v_min: p.v_min,
            v_max: p.v_max,
            anti_windup,
            tracking_time,
        }
    }
}

impl From<NotchParams> for ispkit_notch_params {
    fn from(n: NotchParams) -> Self {
        ispkit_notch_params {
            center_hz: n.center_hz,
            width_hz: n.width_hz,
            depth_db: n.depth_db,
        }
    }
}

impl From<StribeckParams> for ispkit_stribeck_params {
    fn from(s: StribeckParams) -> Self {
        ispkit_stribeck_params {
            coulomb: s.coulomb,
            static_friction: s.static_friction,
            stribeck_velocity: s.stribeck_velocity,
            exponent: s.exponent,
            viscous: s.viscous,
        }
    }
}

impl From<ImprovedStribeckParams> for ispkit_compensator_params {
    fn from(m: ImprovedStribeckParams) -> Self {
        ispkit_compensator_params {
            pos_left: m.pos_left.into(),
            pos_right: m.pos_right.into(),
            neg_left: m.neg_left.into(),
            neg_right: m.neg_right.into(),
            bias_left: m.bias_left,
            bias_right: m.bias_right,
        }
    }
}

impl From<NffcsParams> for ispkit_nffcs_params {
    fn from(n: NffcsParams) -> Self {
        ispkit_nffcs_params {
            gamma: n.gamma,
            ke: n.ke,
            smoothing: n.smoothing.into(),
        }
    }
}

impl From<MracParams> for ispkit_mrac_params {
    fn from(m: MracParams) -> Self {
        ispkit_mrac_params {
            b0: m.b0,
            u_bound: m.u_bound.unwrap_or(f64::INFINITY),
        }
    }
}

impl From<Safeguards> for ispkit_safeguards {
    fn from(s: Safeguards) -> Self {
        let [s0_min, s0_max] = s.s0_bounds.unwrap_or([f64::NEG_INFINITY, f64::INFINITY]);
        ispkit_safeguards {
            pure_law: u32::from(s.pure),
            s0_min,
            s0_max,
            p_max: s.p_max.unwrap_or(f64::INFINITY),
            rho_min: s.rho_min.unwrap_or(0.0),
            dead_zone: s.dead_zone,
        }
    }
}

impl From<LawParams> for ispkit_law_params {
    fn from(l: LawParams) -> Self {
        match l {
            LawParams::Projection(p) => ispkit_law_params {
                kind: ISPKIT_LAW_PROJECTION,
                lambda: p.lambda,
                rho0: p.rho0,
                p0: RlsParams::default().p0,
                s0_init: p.s0_init,
                safeguards: p.safeguards.into(),
            },
            LawParams::Rls(r) => ispkit_law_params {
                kind: ISPKIT_LAW_RLS,
                lambda: r.lambda,
                rho0: ProjectionParams::default().rho0,
                p0: r.p0,
                s0_init: r.s0_init,
                safeguards: r.safeguards.into(),
            },
        }
    }
}

impl From<ObserverParams> for ispkit_observer_params {
    fn from(o: ObserverParams) -> Self {
        ispkit_observer_params {
            w1_filter: o.w1_filter.into(),
            w2_filter: o.w2_filter.into(),
            w2a_filter: o.w2a_filter.into(),
            theta_e_filter: o.theta_e_filter.into(),
            theta_big_e_filter: o.theta_big_e_filter.into(),
            min_denominator: o.min_denominator,
            output_bound: o.output_bound,
        }
    }
}

impl From<SupervisorParams> for ispkit_supervisor_params {
    fn from(s: SupervisorParams) -> Self {
        ispkit_supervisor_params {
            enabled: u32::from(s.enabled),
            error_threshold: s.error_threshold,
            error_time: s.error_time,
            bound_time: s.bound_time,
            recovery_time: s.recovery_time,
            blend_time: s.blend_time,
        }
    }
}

impl ispkit_controller_params {
    /// The C form of a controller, its compensator model and sample time.
    pub fn new(c: &ControllerParams, compensator: &ImprovedStribeckParams, ts_s: f64) -> Self {
        ispkit_controller_params {
            mode: match c.mode {
                Mode::Pi => ISPKIT_MODE_PI,
                Mode::PiNffcs => ISPKIT_MODE_PI_NFFCS,
                Mode::Mrac => ISPKIT_MODE_MRAC,
            },
            u_ref: c.u_ref,
            pi: c.pi.into(),
            notch_enabled: u32::from(c.notch.is_some()),
            notch: c
                .notch
                .unwrap_or(NotchParams {
                    center_hz: 0.0,
                    width_hz: 0.0,
                    depth_db: 0.0,
                })
                .into(),
            nffcs: c.nffcs.into(),
            mrac: c.mrac.into(),
            law: c.law.into(),
            observer: c.observer.into(),
            mrac_divider: c.mrac_divider,
            supervisor: c.supervisor.into(),
            compensator: (*compensator).into(),
            ts_s,
        }
    }
}

// ---------------------------------------------------------------------------
// C -> Rust

/// Names of the fields of a smoothing filter under its path, for messages.
pub(crate) struct SmoothingField {
    /// The path of the selector, e.g. `controller.nffcs.smoothing.kind`.
    pub kind: &'static str,
}

impl ispkit_smoothing_params {
    pub(crate) fn to_core(self, field: SmoothingField) -> Result<SmoothingParams, Failure> {
        match self.kind {
            ISPKIT_SMOOTHING_ALPHA => Ok(SmoothingParams::Alpha(self.value)),
            ISPKIT_SMOOTHING_CUTOFF_HZ => Ok(SmoothingParams::CutoffHz(self.value)),
            ISPKIT_SMOOTHING_TIME_CONSTANT => Ok(SmoothingParams::TimeConstant(self.value)),
            value => Err(Failure::Choice {
                field: field.kind,
                value,
                accepted: "0 (ISPKIT_SMOOTHING_ALPHA), 1 (ISPKIT_SMOOTHING_CUTOFF_HZ), 2 (ISPKIT_SMOOTHING_TIME_CONSTANT)",
            }),
        }
    }
}

impl ispkit_pi_params {
    pub(crate) fn to_core(self, anti_windup_field: &'static str) -> Result<PiParams, Failure> {
        let anti_windup = match self.anti_windup {
            ISPKIT_ANTI_WINDUP_NONE => AntiWindup::None,
            ISPKIT_ANTI_WINDUP_CONDITIONAL => AntiWindup::Conditional,
            ISPKIT_ANTI_WINDUP_BACK_CALCULATION => AntiWindup::BackCalculation {
                tracking_time: self.tracking_time,
            },
            value => {
                return Err(Failure::Choice {
                    field: anti_windup_field,
                    value,
                    accepted: "0 (ISPKIT_ANTI_WINDUP_NONE), 1 (ISPKIT_ANTI_WINDUP_CONDITIONAL), 2 (ISPKIT_ANTI_WINDUP_BACK_CALCULATION)",
                });
            }
        };
        Ok(PiParams {
            kp: self.kp,
            ki: self.ki,
            v_min: self.v_min,
            v_max: self.v_max,
            anti_windup,
        })
    }
}

impl ispkit_notch_params {
    pub(crate) fn to_core(self) -> NotchParams {
        NotchParams {
            center_hz: self.center_hz,
            width_hz: self.width_hz,
            depth_db: self.depth_db,
        }
    }
}

impl ispkit_stribeck_params {
    fn to_core(self) -> StribeckParams {
        StribeckParams {
            coulomb: self.coulomb,
            static_friction: self.static_friction,
            stribeck_velocity: self.stribeck_velocity,
            exponent: self.exponent,
            viscous: self.viscous,
        }
    }
}

impl ispkit_compensator_params {
    pub(crate) fn to_core(self) -> ImprovedStribeckParams {
        ImprovedStribeckParams {
            pos_left: self.pos_left.to_core(),
            pos_right: self.pos_right.to_core(),
            neg_left: self.neg_left.to_core(),
            neg_right: self.neg_right.to_core(),
            bias_left: self.bias_left,
            bias_right: self.bias_right,
        }
    }
}

impl ispkit_nffcs_params {
    pub(crate) fn to_core(self, smoothing_kind: &'static str) -> Result<NffcsParams, Failure> {
        Ok(NffcsParams {
            gamma: self.gamma,
            ke: self.ke,
            smoothing: self.smoothing.to_core(SmoothingField {
                kind: smoothing_kind,
            })?,
        })
    }
}

impl ispkit_mrac_params {
    pub(crate) fn to_core(self) -> MracParams {
        MracParams {
            b0: self.b0,
            // An infinite bound is the core's "none" as well.
            u_bound: Some(self.u_bound),
        }
    }
}

impl ispkit_safeguards {
    fn to_core(self) -> Safeguards {
        let unbounded = self.s0_min == f64::NEG_INFINITY && self.s0_max == f64::INFINITY;
        Safeguards {
            pure: self.pure_law != 0,
            s0_bounds: (!unbounded).then_some([self.s0_min, self.s0_max]),
            // INFINITY and 0 are the core's "off" values as well.
            p_max: Some(self.p_max),
            rho_min: Some(self.rho_min),
            dead_zone: self.dead_zone,
        }
    }
}

impl ispkit_law_params {
    pub(crate) fn to_core(self, kind_field: &'static str) -> Result<LawParams, Failure> {
        let safeguards = self.safeguards.to_core();
        match self.kind {
            ISPKIT_LAW_PROJECTION => Ok(LawParams::Projection(ProjectionParams {
                lambda: self.lambda,
                rho0: self.rho0,
                s0_init: self.s0_init,
                safeguards,
            })),
            ISPKIT_LAW_RLS => Ok(LawParams::Rls(RlsParams {
                lambda: self.lambda,
                p0: self.p0,
                s0_init: self.s0_init,
                safeguards,
            })),
            value => Err(Failure::Choice {
                field: kind_field,
                value,
                accepted: "0 (ISPKIT_LAW_PROJECTION), 1 (ISPKIT_LAW_RLS)",
            }),
        }
    }
}

/// The selector paths of an observer's filters under a prefix.
pub(crate) struct ObserverFields {
    /// `w1_filter.kind`, ..., in the order of the struct.
    pub kinds: [&'static str; 5],
}

impl ispkit_observer_params {
    pub(crate) fn to_core(self, fields: &ObserverFields) -> Result<ObserverParams, Failure> {
        let [k1, k2, k2a, ke, kbe] = fields.kinds;
        let f = |s: ispkit_smoothing_params, kind| s.to_core(SmoothingField { kind });
        Ok(ObserverParams {
            w1_filter: f(self.w1_filter, k1)?,
            w2_filter: f(self.w2_filter, k2)?,
            w2a_filter: f(self.w2a_filter, k2a)?,
            theta_e_filter: f(self.theta_e_filter, ke)?,
            theta_big_e_filter: f(self.theta_big_e_filter, kbe)?,
            min_denominator: self.min_denominator,
            output_bound: self.output_bound,
        })
    }
}

impl ispkit_supervisor_params {
    fn to_core(self) -> SupervisorParams {
        SupervisorParams {
            enabled: self.enabled != 0,
            error_threshold: self.error_threshold,
            error_time: self.error_time,
            bound_time: self.bound_time,
            recovery_time: self.recovery_time,
            blend_time: self.blend_time,
        }
    }
}

impl ispkit_controller_params {
    /// The core's settings and compensator model.
    pub(crate) fn to_core(self) -> Result<(ControllerParams, ImprovedStribeckParams), Failure> {
        let mode = match self.mode {
            ISPKIT_MODE_PI => Mode::Pi,
            ISPKIT_MODE_PI_NFFCS => Mode::PiNffcs,
            ISPKIT_MODE_MRAC => Mode::Mrac,
            value => {
                return Err(Failure::Choice {
                    field: "controller.mode",
                    value,
                    accepted: "0 (ISPKIT_MODE_PI), 1 (ISPKIT_MODE_PI_NFFCS), 2 (ISPKIT_MODE_MRAC)",
                });
            }
        };
        let law_kind = "controller.law.kind";
        let controller = ControllerParams {
            mode,
            u_ref: self.u_ref,
            pi: self.pi.to_core("controller.pi.anti_windup")?,
            notch: (self.notch_enabled != 0).then(|| self.notch.to_core()),
            nffcs: self.nffcs.to_core("controller.nffcs.smoothing.kind")?,
            mrac: self.mrac.to_core(),
            law: self.law.to_core(law_kind)?,
            observer: self.observer.to_core(&ObserverFields {
                kinds: [
                    "controller.observer.w1_filter.kind",
                    "controller.observer.w2_filter.kind",
                    "controller.observer.w2a_filter.kind",
                    "controller.observer.theta_e_filter.kind",
                    "controller.observer.theta_big_e_filter.kind",
                ],
            })?,
            mrac_divider: self.mrac_divider,
            supervisor: self.supervisor.to_core(),
        };
        Ok((controller, self.compensator.to_core()))
    }
}
