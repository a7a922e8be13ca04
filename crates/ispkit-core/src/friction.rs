//! Friction of the velocity-stabilized loop (Section II.A): the classic
//! Stribeck curve, the improved Stribeck model with four sub-movements, the
//! 24-parameter nonlinear model of the velocity loop built on it, and the
//! LuGre dynamic model that gives the simulated plant a well-posed friction
//! near zero velocity (DESIGN.md §2a).
//!
//! Units: torques in N m, rates in rad/s, angles in rad. Only
//! [`VelocityLoopModel`] speaks the controller's deg/s and deg, and converts at
//! its boundary.
//!
//! Sign convention: friction opposes motion and is subtracted from the drive
//! torque, `J dw/dt = Ke v - Tf(w, theta)`, so `Tf` has the sign of `w`.
//!
//! Section II does not number its equations; the classic curve is exactly the
//! one of the CB-1 benchmark (`docs/benchmarks/CB1.md`), and the tests name it so.

use crate::error::{Error, finite, in_closed, non_negative, positive};
use crate::math::{clamp, deg_to_rad, exp, powf, signum0};
use crate::status::Status;

/// Keeps a sum of finite terms finite: overflow saturates at `±f64::MAX`
/// (and a NaN, which finite terms cannot produce, maps to 0).
#[inline]
fn saturate(x: f64) -> f64 {
    clamp(x, -f64::MAX, f64::MAX)
}

/// Direction of motion of the sub-movements: negative iff `w < 0` (0 and NaN count as positive).
#[inline]
fn positive_direction(w: f64) -> bool {
    w >= 0.0 || w.is_nan()
}

/// A static friction map: torque (N m) at relative rate `w` (rad/s) and gimbal
/// position `theta` (rad).
///
/// Implementations are total: they return a finite torque for any input. A
/// non-finite `w` contributes no velocity-dependent torque (0); a
/// position-dependent part (a half-plane bias) still applies.
pub trait FrictionModel {
    /// Friction torque, N m, with the sign of `w` (it opposes the motion).
    fn torque(&self, w: f64, theta: f64) -> f64;
}

impl<M: FrictionModel + ?Sized> FrictionModel for &M {
    #[inline]
    fn torque(&self, w: f64, theta: f64) -> f64 {
        (**self).torque(w, theta)
    }
}

/// Field names of a plain [`StribeckParams`], as spelled in scenario files.
const STRIBECK_FIELDS: [&str; 5] = [
    "coulomb",
    "static",
    "stribeck_velocity",
    "exponent",
    "viscous",
];

/// Settings of the classic Stribeck curve
///
/// ```text
/// Tf(w) = [Tc + (Ts - Tc) exp(-(|w| / ws)^delta)] sgn(w) + B w,   sgn(0) = 0
/// ```
///
/// (Section II.A, "classic Stribeck model", the paper's ref. 8; exactly CB-1's friction).
/// `Ts < Tc` is accepted: the curve then rises from `Ts` at rest to `Tc` in
/// sliding (no Stribeck dip), which an identification may legitimately find.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct StribeckParams {
    /// Coulomb friction `Tc`, N m; `>= 0`.
    pub coulomb: f64,
    /// Static (breakaway) friction `Ts`, N m; `>= 0`. Spelled `static` in files
    /// and error messages.
    #[cfg_attr(feature = "serde", serde(rename = "static"))]
    pub static_friction: f64,
    /// Stribeck velocity `ws`, rad/s; `> 0`.
    pub stribeck_velocity: f64,
    /// Shape exponent `delta`, in `[0.1, 10]` (2: Gaussian, 1: exponential).
    pub exponent: f64,
    /// Viscous coefficient `B`, N m s/rad; `>= 0`.
    pub viscous: f64,
}

impl Default for StribeckParams {
    /// CB-1's friction: Tc = 0.04 N m, Ts = 0.06 N m, ws = 0.01 rad/s, delta = 2,
    /// B = 0.02 N m s/rad.
    fn default() -> Self {
        StribeckParams {
            coulomb: 0.04,
            static_friction: 0.06,
            stribeck_velocity: 0.01,
            exponent: 2.0,
            viscous: 0.02,
        }
    }
}

impl StribeckParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<StribeckConfig, Error> {
        self.build_named(&STRIBECK_FIELDS)
    }

    /// Validates with the field names `names` (so an improved model can report
    /// `neg_right.exponent` instead of `exponent`).
    fn build_named(&self, names: &[&'static str; 5]) -> Result<StribeckConfig, Error> {
        let [n_tc, n_ts, n_ws, n_delta, n_b] = *names;
        let coulomb = non_negative(n_tc, self.coulomb)?;
        let static_friction = non_negative(n_ts, self.static_friction)?;
        let ws = positive(n_ws, self.stribeck_velocity)?;
        if ws < f64::MIN_POSITIVE {
            // Subnormal: 1/ws would overflow.
            return Err(Error::OutOfRange {
                field: n_ws,
                value: ws,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
                inclusive: true,
            });
        }
        let exponent = in_closed(n_delta, self.exponent, 0.1, 10.0)?;
        let viscous = non_negative(n_b, self.viscous)?;
        let shape = if exponent.to_bits() == 2.0f64.to_bits() {
            Shape::Square
        } else if exponent.to_bits() == 1.0f64.to_bits() {
            Shape::Linear
        } else {
            Shape::Power(exponent)
        };
        Ok(StribeckConfig {
            coulomb,
            static_friction,
            stribeck_velocity: ws,
            exponent,
            viscous,
            drop: static_friction - coulomb,
            inv_ws: 1.0 / ws,
            shape,
        })
    }
}

/// How `(|w|/ws)^delta` is evaluated: the common exponents without `powf`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Linear,
    Square,
    Power(f64),
}

/// A validated classic Stribeck curve; see [`StribeckParams`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StribeckConfig {
    coulomb: f64,
    static_friction: f64,
    stribeck_velocity: f64,
    exponent: f64,
    viscous: f64,
    /// `Ts - Tc`.
    drop: f64,
    /// `1 / ws`.
    inv_ws: f64,
    shape: Shape,
}

impl Default for StribeckConfig {
    /// CB-1's friction.
    fn default() -> Self {
        StribeckConfig {
            coulomb: 0.04,
            static_friction: 0.06,
            stribeck_velocity: 0.01,
            exponent: 2.0,
            viscous: 0.02,
            drop: 0.06 - 0.04,
            inv_ws: 1.0 / 0.01,
            shape: Shape::Square,
        }
    }
}

impl StribeckConfig {
    /// `g` at `a = |w| >= 0` (finite or `+inf`).
    #[inline]
    fn g_abs(&self, a: f64) -> f64 {
        let x = a * self.inv_ws;
        let p = match self.shape {
            Shape::Square => x * x,
            Shape::Linear => x,
            Shape::Power(delta) => powf(x, delta),
        };
        self.coulomb + self.drop * exp(-p)
    }

    /// The Stribeck curve without sign and viscous part,
    /// `g(w) = Tc + (Ts - Tc) exp(-(|w|/ws)^delta)`, N m (LuGre's `g`).
    ///
    /// `g(0) = Ts`; a non-finite `w` gives `Tc`, the limit at large `|w|`.
    #[inline]
    pub fn magnitude(&self, w: f64) -> f64 {
        if w.is_finite() {
            self.g_abs(w.abs())
        } else {
            self.coulomb
        }
    }

    /// Friction torque `Tf(w) = g(w) sgn(w) + B w`, N m, with `sgn(0) = 0`.
    ///
    /// A non-finite `w` gives 0; overflow of `B w` saturates at `±f64::MAX`.
    #[inline]
    pub fn torque(&self, w: f64) -> f64 {
        if !w.is_finite() {
            return 0.0;
        }
        saturate(signum0(w) * self.g_abs(w.abs()) + self.viscous * w)
    }

    /// Coulomb friction `Tc`, N m.
    pub fn coulomb(&self) -> f64 {
        self.coulomb
    }

    /// Static friction `Ts`, N m.
    pub fn static_friction(&self) -> f64 {
        self.static_friction
    }

    /// Stribeck velocity `ws`, rad/s.
    pub fn stribeck_velocity(&self) -> f64 {
        self.stribeck_velocity
    }

    /// Shape exponent `delta`.
    pub fn exponent(&self) -> f64 {
        self.exponent
    }

    /// Viscous coefficient `B`, N m s/rad.
    #[inline]
    pub fn viscous(&self) -> f64 {
        self.viscous
    }

    /// The largest value of `g`: `max(Tc, Ts)`, N m.
    pub fn max_magnitude(&self) -> f64 {
        self.coulomb.max(self.static_friction)
    }

    /// The settings this curve was built from.
    pub fn params(&self) -> StribeckParams {
        StribeckParams {
            coulomb: self.coulomb,
            static_friction: self.static_friction,
            stribeck_velocity: self.stribeck_velocity,
            exponent: self.exponent,
            viscous: self.viscous,
        }
    }
}

impl FrictionModel for StribeckConfig {
    /// The classic curve ignores the position.
    #[inline]
    fn torque(&self, w: f64, _theta: f64) -> f64 {
        StribeckConfig::torque(self, w)
    }
}

/// Half-plane of the gimbal position (Section IV.C): `theta <= 0` is the left
/// half-plane, `theta > 0` the right one. A NaN position counts as left.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub enum HalfPlane {
    /// `theta <= 0`.
    Left,
    /// `theta > 0`.
    Right,
}

impl HalfPlane {
    /// The half-plane of position `theta` (any angle unit: only its sign matters).
    #[inline]
    pub fn of(theta: f64) -> HalfPlane {
        if theta > 0.0 {
            HalfPlane::Right
        } else {
            HalfPlane::Left
        }
    }
}

/// One of the four sub-movements of the improved Stribeck model (Section II.A):
/// direction of motion × half-plane of gimbal position.
///
/// Direction: negative iff `w < 0`; `w = 0` (and NaN) counts as positive. At
/// `w = 0` the choice does not change any torque (the Stribeck part vanishes
/// there and the bias depends on the half-plane only), it only decides which
/// curve reports `g(0)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "snake_case")
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub enum SubMovement {
    /// Positive direction (left to right, `w >= 0`), left half-plane.
    PosLeft,
    /// Positive direction, right half-plane.
    PosRight,
    /// Negative direction (`w < 0`), left half-plane.
    NegLeft,
    /// Negative direction, right half-plane.
    NegRight,
}

impl SubMovement {
    /// All four, in the order of [`VelocityLoopModel::PARAMETER_NAMES`].
    pub const ALL: [SubMovement; 4] = [
        SubMovement::PosLeft,
        SubMovement::PosRight,
        SubMovement::NegLeft,
        SubMovement::NegRight,
    ];

    /// The sub-movement at rate `w` and position `theta` (any units: only signs matter).
    #[inline]
    pub fn of(w: f64, theta: f64) -> SubMovement {
        SubMovement::new(positive_direction(w), HalfPlane::of(theta))
    }

    /// The sub-movement of a direction (`positive`) and a half-plane.
    #[inline]
    pub fn new(positive: bool, half_plane: HalfPlane) -> SubMovement {
        match (positive, half_plane) {
            (true, HalfPlane::Left) => SubMovement::PosLeft,
            (true, HalfPlane::Right) => SubMovement::PosRight,
            (false, HalfPlane::Left) => SubMovement::NegLeft,
            (false, HalfPlane::Right) => SubMovement::NegRight,
        }
    }

    /// Whether the direction of motion is positive.
    pub fn is_positive(self) -> bool {
        matches!(self, SubMovement::PosLeft | SubMovement::PosRight)
    }

    /// The half-plane.
    pub fn half_plane(self) -> HalfPlane {
        match self {
            SubMovement::PosLeft | SubMovement::NegLeft => HalfPlane::Left,
            SubMovement::PosRight | SubMovement::NegRight => HalfPlane::Right,
        }
    }

    /// The name used in files and parameter names: `pos_left`, `pos_right`, `neg_left`, `neg_right`.
    pub fn name(self) -> &'static str {
        match self {
            SubMovement::PosLeft => "pos_left",
            SubMovement::PosRight => "pos_right",
            SubMovement::NegLeft => "neg_left",
            SubMovement::NegRight => "neg_right",
        }
    }

    /// Qualified field names of this sub-movement's Stribeck values.
    fn field_names(self) -> &'static [&'static str; 5] {
        match self {
            SubMovement::PosLeft => &POS_LEFT_FIELDS,
            SubMovement::PosRight => &POS_RIGHT_FIELDS,
            SubMovement::NegLeft => &NEG_LEFT_FIELDS,
            SubMovement::NegRight => &NEG_RIGHT_FIELDS,
        }
    }
}

const fn five(start: usize) -> [&'static str; 5] {
    let n = &VelocityLoopModel::PARAMETER_NAMES;
    [
        n[start],
        n[start + 1],
        n[start + 2],
        n[start + 3],
        n[start + 4],
    ]
}
const POS_LEFT_FIELDS: [&str; 5] = five(2);
const POS_RIGHT_FIELDS: [&str; 5] = five(7);
const NEG_LEFT_FIELDS: [&str; 5] = five(12);
const NEG_RIGHT_FIELDS: [&str; 5] = five(17);

/// Settings of the improved Stribeck model (Section II.A):
///
/// ```text
/// Tf(w, theta) = Tf_i(w) + bias_h(theta),   i = SubMovement::of(w, theta),  h = HalfPlane::of(theta)
/// ```
///
/// one classic Stribeck curve per sub-movement (direction of motion ×
/// half-plane of gimbal position) plus a torque bias per half-plane, which
/// stands for the cable restraint and mass imbalance that make the half-planes
/// differ (over ±4 deg they act as a bias whose sign flips at `theta = 0`,
/// DESIGN.md §2a). The bias is a torque opposing the drive like friction: a
/// positive bias pushes towards negative rates.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct ImprovedStribeckParams {
    /// Positive direction, left half-plane.
    pub pos_left: StribeckParams,
    /// Positive direction, right half-plane.
    pub pos_right: StribeckParams,
    /// Negative direction, left half-plane.
    pub neg_left: StribeckParams,
    /// Negative direction, right half-plane.
    pub neg_right: StribeckParams,
    /// Torque bias in the left half-plane (`theta <= 0`), N m; finite, any sign.
    pub bias_left: f64,
    /// Torque bias in the right half-plane (`theta > 0`), N m; finite, any sign.
    pub bias_right: f64,
}

impl ImprovedStribeckParams {
    /// The same curve for all four sub-movements and no bias: the classic model.
    pub fn uniform(curve: StribeckParams) -> Self {
        ImprovedStribeckParams {
            pos_left: curve,
            pos_right: curve,
            neg_left: curve,
            neg_right: curve,
            bias_left: 0.0,
            bias_right: 0.0,
        }
    }

    /// The settings of one sub-movement.
    pub fn stribeck(&self, sub: SubMovement) -> &StribeckParams {
        match sub {
            SubMovement::PosLeft => &self.pos_left,
            SubMovement::PosRight => &self.pos_right,
            SubMovement::NegLeft => &self.neg_left,
            SubMovement::NegRight => &self.neg_right,
        }
    }

    /// Validates every curve and bias; errors name the field as
    /// `pos_left.coulomb`, ..., `bias_right`.
    pub fn try_build(&self) -> Result<ImprovedStribeckConfig, Error> {
        let build = |s: SubMovement| self.stribeck(s).build_named(s.field_names());
        Ok(ImprovedStribeckConfig {
            pos_left: build(SubMovement::PosLeft)?,
            pos_right: build(SubMovement::PosRight)?,
            neg_left: build(SubMovement::NegLeft)?,
            neg_right: build(SubMovement::NegRight)?,
            bias_left: finite("bias_left", self.bias_left)?,
            bias_right: finite("bias_right", self.bias_right)?,
        })
    }
}

/// A validated improved Stribeck model; see [`ImprovedStribeckParams`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ImprovedStribeckConfig {
    pos_left: StribeckConfig,
    pos_right: StribeckConfig,
    neg_left: StribeckConfig,
    neg_right: StribeckConfig,
    bias_left: f64,
    bias_right: f64,
}

impl ImprovedStribeckConfig {
    /// The classic curve for every sub-movement, no bias.
    pub fn uniform(curve: StribeckConfig) -> Self {
        ImprovedStribeckConfig {
            pos_left: curve,
            pos_right: curve,
            neg_left: curve,
            neg_right: curve,
            bias_left: 0.0,
            bias_right: 0.0,
        }
    }

    /// The curve of one sub-movement.
    #[inline]
    pub fn stribeck(&self, sub: SubMovement) -> &StribeckConfig {
        match sub {
            SubMovement::PosLeft => &self.pos_left,
            SubMovement::PosRight => &self.pos_right,
            SubMovement::NegLeft => &self.neg_left,
            SubMovement::NegRight => &self.neg_right,
        }
    }

    /// The curve in force at rate `w` and position `theta`.
    #[inline]
    pub fn select(&self, w: f64, theta: f64) -> &StribeckConfig {
        self.stribeck(SubMovement::of(w, theta))
    }

    /// The torque bias of a half-plane, N m.
    #[inline]
    pub fn bias(&self, half_plane: HalfPlane) -> f64 {
        match half_plane {
            HalfPlane::Left => self.bias_left,
            HalfPlane::Right => self.bias_right,
        }
    }

    /// `Tf(w, theta) = Tf_i(w) + bias_h(theta)`, N m; see [`ImprovedStribeckParams`].
    ///
    /// A non-finite `w` gives the bias alone; a NaN `theta` counts as left.
    #[inline]
    pub fn torque(&self, w: f64, theta: f64) -> f64 {
        let half = HalfPlane::of(theta);
        let curve = self.stribeck(SubMovement::new(positive_direction(w), half));
        saturate(curve.torque(w) + self.bias(half))
    }

    /// The settings this model was built from.
    pub fn params(&self) -> ImprovedStribeckParams {
        ImprovedStribeckParams {
            pos_left: self.pos_left.params(),
            pos_right: self.pos_right.params(),
            neg_left: self.neg_left.params(),
            neg_right: self.neg_right.params(),
            bias_left: self.bias_left,
            bias_right: self.bias_right,
        }
    }
}

impl FrictionModel for ImprovedStribeckConfig {
    #[inline]
    fn torque(&self, w: f64, theta: f64) -> f64 {
        ImprovedStribeckConfig::torque(self, w, theta)
    }
}

/// A steady-state friction curve as [`LuGre`] needs it: at rate `w` (rad/s)
/// and position `theta` (rad), the Stribeck curve in force and an additive
/// torque bias (N m).
pub trait StribeckCurve {
    /// The curve in force and the bias at `(w, theta)`.
    fn select(&self, w: f64, theta: f64) -> (&StribeckConfig, f64);
}

impl StribeckCurve for StribeckConfig {
    #[inline]
    fn select(&self, _w: f64, _theta: f64) -> (&StribeckConfig, f64) {
        (self, 0.0)
    }
}

impl StribeckCurve for ImprovedStribeckConfig {
    #[inline]
    fn select(&self, w: f64, theta: f64) -> (&StribeckConfig, f64) {
        let half = HalfPlane::of(theta);
        (
            self.stribeck(SubMovement::new(positive_direction(w), half)),
            self.bias(half),
        )
    }
}

/// Settings of the nonlinear model of the velocity-stabilized loop
/// (Section II.A): a first-order linear part plus improved Stribeck friction.
/// See [`VelocityLoopModel`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct VelocityLoopParams {
    /// Pole of the linear part, in `[-1, 1]` (1: a pure integrator).
    pub a: f64,
    /// Input gain of the linear part, (deg/s)/V; finite.
    pub b: f64,
    /// Torque constant of motor and amplifier `Ke`, N m/V; `> 0`. Known, not identified.
    pub ke: f64,
    /// The friction, in SI units.
    pub friction: ImprovedStribeckParams,
}

impl Default for VelocityLoopParams {
    /// CB-1's plant discretized by explicit Euler at 1 ms: `J = 0.05 kg m^2`,
    /// `Ke = 0.6 N m/V`, so `a = 1`, `b = Ke Ts / J = 0.012 rad/s/V` (in deg/s/V),
    /// with CB-1's friction in every sub-movement and no bias.
    fn default() -> Self {
        VelocityLoopParams {
            a: 1.0,
            b: crate::math::rad_to_deg(0.6 * 1e-3 / 0.05),
            ke: 0.6,
            friction: ImprovedStribeckParams::default(),
        }
    }
}

impl VelocityLoopParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<VelocityLoopModel, Error> {
        Ok(VelocityLoopModel {
            a: in_closed("a", self.a, -1.0, 1.0)?,
            b: finite("b", self.b)?,
            ke: positive("ke", self.ke)?,
            friction: self.friction.try_build()?,
        })
    }
}

/// The nonlinear model of the velocity-stabilized loop (Section II.A): a
/// first-order linear part and the improved Stribeck friction, at the control
/// period:
///
/// ```text
/// w(k) = a w(k-1) + b [v(k-1) - Tf(w(k-1), theta(k-1)) / Ke]
/// ```
///
/// with `w` in deg/s, `v` in V, `theta` in deg, `b` in (deg/s)/V, `Tf` in N m
/// (evaluated in rad/s and rad) and `Ke` in N m/V.
///
/// The paper's parametrization is unpublished (its ref. 23); this one
/// has its 24 parameters: `a`, `b`, four sub-movements × five Stribeck values
/// (`coulomb`, `static`, `stribeck_velocity`, `exponent`, `viscous`) and two
/// half-plane biases (DESIGN.md §2a). The linear part is shared by the four
/// sub-movements because it is the motor and current loop, which do not depend
/// on direction or position; what does depend on position (cable restraint,
/// imbalance) is a torque, so it enters as a bias. Friction is written as a
/// torque divided by `Ke` so that its parameters come out in physical units
/// and the NFFCS can use the identified model as it is. `Ke` is not one of
/// the 24: scaling `Tf` and `Ke` together leaves the model unchanged, so the
/// two cannot be identified separately; `Ke` comes from the data sheet.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VelocityLoopModel {
    a: f64,
    b: f64,
    ke: f64,
    friction: ImprovedStribeckConfig,
}

impl VelocityLoopModel {
    /// Number of identified parameters.
    pub const PARAMETER_COUNT: usize = 24;

    /// Parameter names, in the order of [`to_array`](Self::to_array).
    pub const PARAMETER_NAMES: [&'static str; 24] = [
        "a",
        "b",
        "pos_left.coulomb",
        "pos_left.static",
        "pos_left.stribeck_velocity",
        "pos_left.exponent",
        "pos_left.viscous",
        "pos_right.coulomb",
        "pos_right.static",
        "pos_right.stribeck_velocity",
        "pos_right.exponent",
        "pos_right.viscous",
        "neg_left.coulomb",
        "neg_left.static",
        "neg_left.stribeck_velocity",
        "neg_left.exponent",
        "neg_left.viscous",
        "neg_right.coulomb",
        "neg_right.static",
        "neg_right.stribeck_velocity",
        "neg_right.exponent",
        "neg_right.viscous",
        "bias_left",
        "bias_right",
    ];

    /// The 24 parameters, named by [`PARAMETER_NAMES`](Self::PARAMETER_NAMES).
    pub fn to_array(&self) -> [f64; 24] {
        let s = |c: &StribeckConfig| {
            [
                c.coulomb,
                c.static_friction,
                c.stribeck_velocity,
                c.exponent,
                c.viscous,
            ]
        };
        let f = &self.friction;
        let [pl, pr, nl, nr] = [
            s(&f.pos_left),
            s(&f.pos_right),
            s(&f.neg_left),
            s(&f.neg_right),
        ];
        [
            self.a,
            self.b,
            pl[0],
            pl[1],
            pl[2],
            pl[3],
            pl[4],
            pr[0],
            pr[1],
            pr[2],
            pr[3],
            pr[4],
            nl[0],
            nl[1],
            nl[2],
            nl[3],
            nl[4],
            nr[0],
            nr[1],
            nr[2],
            nr[3],
            nr[4],
            f.bias_left,
            f.bias_right,
        ]
    }

    /// The model from its 24 parameters (order of
    /// [`PARAMETER_NAMES`](Self::PARAMETER_NAMES)) and the known `ke` (N m/V).
    /// Errors name the parameter as in `PARAMETER_NAMES`.
    pub fn from_array(p: &[f64; 24], ke: f64) -> Result<Self, Error> {
        let [
            a,
            b,
            c0,
            s0,
            w0,
            d0,
            v0,
            c1,
            s1,
            w1,
            d1,
            v1,
            c2,
            s2,
            w2,
            d2,
            v2,
            c3,
            s3,
            w3,
            d3,
            v3,
            bias_left,
            bias_right,
        ] = *p;
        let st = |coulomb, static_friction, stribeck_velocity, exponent, viscous| StribeckParams {
            coulomb,
            static_friction,
            stribeck_velocity,
            exponent,
            viscous,
        };
        VelocityLoopParams {
            a,
            b,
            ke,
            friction: ImprovedStribeckParams {
                pos_left: st(c0, s0, w0, d0, v0),
                pos_right: st(c1, s1, w1, d1, v1),
                neg_left: st(c2, s2, w2, d2, v2),
                neg_right: st(c3, s3, w3, d3, v3),
                bias_left,
                bias_right,
            },
        }
        .try_build()
    }

    /// One control period: `w(k)` (deg/s) from `w(k-1)` (deg/s), `v(k-1)` (V)
    /// and `theta(k-1)` (deg).
    ///
    /// Total: the result is finite for any input; overflow saturates at
    /// `±f64::MAX` and a NaN (which only a NaN input can cause) gives 0, so
    /// callers that care should check their data first.
    #[inline]
    pub fn step(&self, w_deg_s: f64, v: f64, theta_deg: f64) -> f64 {
        let tf = self
            .friction
            .torque(deg_to_rad(w_deg_s), deg_to_rad(theta_deg));
        saturate(self.a * w_deg_s + self.b * (v - tf / self.ke))
    }

    /// One period of the same model integrated so that it can stick: the
    /// literal [`step`](Self::step) evaluates `sgn(w)` at the start of the
    /// period only, so near zero velocity it chatters across zero by
    /// `b Ts / Ke` every period instead of stopping (a bare sign function;
    /// at 1 kHz on a realistic gimbal that is a few tenths of a deg/s).
    /// Here, when the literal step would cross zero (or the gimbal is at
    /// rest), the gimbal stops at zero and stays there while the drive
    /// `Ke v` less the half-plane's bias is within the static level `Ts` of
    /// its direction; beyond it the gimbal breaks away against `Ts`:
    ///
    /// ```text
    /// literal  w' = a w + b [v - Tf(w, theta) / Ke]          if w' w > 0
    /// net      T  = Ke v - bias_h(theta)                     otherwise
    /// stick    w' = 0                                        if |T| <= Ts_i(sgn T, theta)
    /// break    w' = (b / Ke) (T - Ts_i sgn T)                else
    /// ```
    ///
    /// It equals [`step`](Self::step) away from zero velocity.
    pub fn step_with_stiction(&self, w_deg_s: f64, v: f64, theta_deg: f64) -> f64 {
        let literal = self.step(w_deg_s, v, theta_deg);
        if literal * w_deg_s > 0.0 || !literal.is_finite() || !w_deg_s.is_finite() {
            return literal;
        }
        let theta = deg_to_rad(theta_deg);
        let half = HalfPlane::of(theta);
        let net = saturate(self.ke * v - self.friction.bias(half));
        if !net.is_finite() {
            return literal;
        }
        let positive = net > 0.0;
        let ts = self
            .friction
            .stribeck(SubMovement::new(positive, half))
            .static_friction();
        if net.abs() <= ts {
            0.0
        } else {
            let excess = if positive { net - ts } else { net + ts };
            saturate(self.b * excess / self.ke)
        }
    }

    /// Pole `a` of the linear part.
    pub fn a(&self) -> f64 {
        self.a
    }

    /// Input gain `b`, (deg/s)/V.
    pub fn b(&self) -> f64 {
        self.b
    }

    /// Torque constant `Ke`, N m/V.
    pub fn ke(&self) -> f64 {
        self.ke
    }

    /// The friction model (SI units), e.g. for the NFFCS.
    pub fn friction(&self) -> &ImprovedStribeckConfig {
        &self.friction
    }

    /// The settings this model was built from.
    pub fn params(&self) -> VelocityLoopParams {
        VelocityLoopParams {
            a: self.a,
            b: self.b,
            ke: self.ke,
            friction: self.friction.params(),
        }
    }
}

/// Settings of the LuGre dynamic friction model (Canudas de Wit et al. 1995;
/// Astrom & Canudas de Wit 2008), with bristle deflection `z` (rad):
///
/// ```text
/// dz/dt = w - sigma0 |w| z / g(w)
/// T     = sigma0 z + sigma1 dz/dt + sigma2 w
/// ```
///
/// `g` and `sigma2` come from a Stribeck curve (its [`magnitude`](StribeckConfig::magnitude)
/// and [`viscous`](StribeckConfig::viscous) coefficient), so in steady sliding,
/// `z = g(w) sgn(w) / sigma0`, the torque equals the Stribeck curve exactly.
///
/// `g / sigma0` is the presliding displacement: the elastic travel before
/// breakaway, typically 1e-5 to 1e-4 rad (DESIGN.md §2a), so choose
/// `sigma0 ≈ Ts / (1e-5..1e-4 rad)`. The bristle state is stiff (time constant
/// `g / (sigma0 |w|)`); [`LuGreConfig::z_step`] is exact for `w` held and
/// stable at any step size.
///
/// Passivity caveat: the map from `w` to `T` is dissipative only if the
/// micro-damping `sigma1` is small enough against `sigma2` and the Stribeck
/// drop `Ts - Tc` (Barabanov & Ortega 2000; Astrom & Canudas de Wit 2008);
/// a large `sigma1` can make the model generate energy and cause spurious
/// oscillations. `sigma1 = 0` is always safe.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(default, deny_unknown_fields)
)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
pub struct LuGreParams {
    /// Bristle stiffness `sigma0`, N m/rad; `> 0`.
    pub stiffness: f64,
    /// Bristle (micro-)damping `sigma1`, N m s/rad; `>= 0`.
    pub damping: f64,
}

impl Default for LuGreParams {
    /// `sigma0 = 1000 N m/rad` (presliding 4e-5 to 6e-5 rad with CB-1's
    /// friction), `sigma1 = 0`.
    fn default() -> Self {
        LuGreParams {
            stiffness: 1000.0,
            damping: 0.0,
        }
    }
}

impl LuGreParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<LuGreConfig, Error> {
        let sigma0 = positive("stiffness", self.stiffness)?;
        if sigma0 < f64::MIN_POSITIVE {
            // Subnormal: 1/sigma0 would overflow.
            return Err(Error::OutOfRange {
                field: "stiffness",
                value: sigma0,
                min: f64::MIN_POSITIVE,
                max: f64::MAX,
                inclusive: true,
            });
        }
        Ok(LuGreConfig {
            sigma0,
            sigma1: non_negative("damping", self.damping)?,
            inv_sigma0: 1.0 / sigma0,
        })
    }
}

/// Validated LuGre coefficients and the primitives a simulator needs, generic
/// over the curve `g`; see [`LuGreParams`].
///
/// Guard: a `g` that is not strictly positive and finite (for example
/// `Tc = Ts = 0`) means bristles that carry no load: [`z_rate`](Self::z_rate)
/// is 0, [`z_step`](Self::z_step) returns `z = 0` and
/// [`torque`](Self::torque) is the viscous part `sigma2 w` alone, the limit
/// `g -> 0+` of steady sliding. No division by zero happens.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGreConfig {
    sigma0: f64,
    sigma1: f64,
    inv_sigma0: f64,
}

/// Whether `g` is a usable bristle strength.
#[inline]
fn load_bearing(g: f64) -> bool {
    g > 0.0 && g <= f64::MAX
}

impl LuGreConfig {
    /// Bristle stiffness `sigma0`, N m/rad.
    pub fn stiffness(&self) -> f64 {
        self.sigma0
    }

    /// Bristle damping `sigma1`, N m s/rad.
    pub fn damping(&self) -> f64 {
        self.sigma1
    }

    /// Presliding displacement `g / sigma0`, rad.
    pub fn presliding(&self, g: f64) -> f64 {
        g * self.inv_sigma0
    }

    /// Steady-state deflection `z_ss = g sgn(w) / sigma0`, rad (0 at `w = 0`).
    #[inline]
    pub fn steady_state(&self, g: f64, w: f64) -> f64 {
        if load_bearing(g) {
            signum0(w) * g * self.inv_sigma0
        } else {
            0.0
        }
    }

    /// `dz/dt = w - sigma0 |w| z / g`, rad/s, for curve value `g` (N m),
    /// deflection `z` (rad) and rate `w` (rad/s).
    #[inline]
    pub fn z_rate(&self, g: f64, z: f64, w: f64) -> f64 {
        if !load_bearing(g) {
            return 0.0;
        }
        // sigma0 z / g is O(1) on the reachable set: no overflow for large w.
        w - w.abs() * (self.sigma0 * z / g)
    }

    /// `T = sigma0 z + sigma1 dz/dt + viscous w`, N m.
    #[inline]
    pub fn torque(&self, g: f64, viscous: f64, z: f64, w: f64) -> f64 {
        if !load_bearing(g) {
            return viscous * w;
        }
        self.sigma0 * z + self.sigma1 * self.z_rate(g, z, w) + viscous * w
    }

    /// Deflection after `h` seconds at constant rate `w`, exactly:
    ///
    /// ```text
    /// z(h) = z_ss + (z - z_ss) exp(-sigma0 |w| h / g),   z_ss = g sgn(w) / sigma0
    /// ```
    ///
    /// Stable at any `h`: the result lies between `z` and `z_ss`, so `|z|`
    /// never grows beyond `max(|z|, g / sigma0)`. At `w = 0`, for a non-finite
    /// `w` and for `h <= 0` (or NaN) `z` stays; a non-finite `z` is taken as 0.
    #[inline]
    pub fn z_step(&self, g: f64, z: f64, w: f64, h: f64) -> f64 {
        if !load_bearing(g) {
            return 0.0;
        }
        let z = if z.is_finite() { z } else { 0.0 };
        if h.is_nan() || h <= 0.0 || !w.is_finite() || w == 0.0 {
            return z;
        }
        let z_ss = signum0(w) * g * self.inv_sigma0;
        z_ss + (z - z_ss) * exp(-(self.sigma0 * w.abs() * h / g))
    }
}

/// LuGre friction with its bristle state, over a curve `C` (a
/// [`StribeckConfig`], or an [`ImprovedStribeckConfig`] that uses the
/// position): `update(w, theta, h)` advances `z` exactly over `h` seconds at
/// rate `w` and returns the torque `T + bias(theta)` at the end.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LuGre<C: StribeckCurve = StribeckConfig> {
    config: LuGreConfig,
    curve: C,
    z: f64,
    torque: f64,
    status: Status,
}

impl<C: StribeckCurve> LuGre<C> {
    /// Bristles at rest (`z = 0`).
    pub fn new(config: LuGreConfig, curve: C) -> Self {
        LuGre {
            config,
            curve,
            z: 0.0,
            torque: 0.0,
            status: Status::OK,
        }
    }

    /// Advances over `h` s at rate `w` (rad/s) and position `theta` (rad);
    /// returns the friction torque, N m.
    ///
    /// A non-finite `w`, `theta` or `h` holds `z` and returns the last torque
    /// with [`Status::NON_FINITE_INPUT`]; a torque that would not be finite
    /// does the same with [`Status::NON_FINITE_RESULT`]. `h <= 0` leaves `z`
    /// where it is.
    #[inline]
    pub fn update(&mut self, w: f64, theta: f64, h: f64) -> f64 {
        if !(w.is_finite() && theta.is_finite() && h.is_finite()) {
            self.status = Status::NON_FINITE_INPUT;
            return self.torque;
        }
        let (curve, bias) = self.curve.select(w, theta);
        let g = curve.magnitude(w);
        let z = self.config.z_step(g, self.z, w, h);
        let t = self.config.torque(g, curve.viscous(), z, w) + bias;
        if !t.is_finite() {
            self.status = Status::NON_FINITE_RESULT;
            return self.torque;
        }
        self.z = z;
        self.torque = t;
        self.status = Status::OK;
        t
    }

    /// Bristles back to rest.
    pub fn reset(&mut self) {
        self.z = 0.0;
        self.torque = 0.0;
        self.status = Status::OK;
    }

    /// Bristle deflection `z`, rad.
    pub fn z(&self) -> f64 {
        self.z
    }

    /// The last torque, N m.
    pub fn output(&self) -> f64 {
        self.torque
    }

    /// The LuGre coefficients.
    pub fn config(&self) -> &LuGreConfig {
        &self.config
    }

    /// The steady-state curve.
    pub fn curve(&self) -> &C {
        &self.curve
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

    fn cb1() -> StribeckConfig {
        StribeckParams::default().try_build().unwrap()
    }

    fn curve(tc: f64, ts: f64, ws: f64, delta: f64, b: f64) -> StribeckParams {
        StribeckParams {
            coulomb: tc,
            static_friction: ts,
            stribeck_velocity: ws,
            exponent: delta,
            viscous: b,
        }
    }

    /// Four distinguishable sub-movements and two biases.
    fn quadrants() -> ImprovedStribeckParams {
        ImprovedStribeckParams {
            pos_left: curve(0.01, 0.02, 0.01, 2.0, 0.001),
            pos_right: curve(0.02, 0.03, 0.02, 1.0, 0.002),
            neg_left: curve(0.03, 0.05, 0.01, 1.5, 0.003),
            neg_right: curve(0.04, 0.07, 0.005, 3.0, 0.004),
            bias_left: 0.005,
            bias_right: -0.003,
        }
    }

    #[test]
    fn cb1_stribeck_hand_computed_points() {
        let f = cb1();
        // w = ws: 0.04 + 0.02 e^-1 + 0.02 * 0.01.
        let t = 0.04 + 0.02 * (-1.0f64).exp() + 0.0002;
        assert!((f.torque(0.01) - t).abs() < 1e-16);
        assert!((f.torque(0.01) - 0.047557588823428844).abs() < 1e-16);
        assert!((f.torque(-0.01) + 0.047557588823428844).abs() < 1e-16);
        // w = 1e-3: exp(-0.01).
        assert!((f.torque(1e-3) - 0.059820996674983355).abs() < 1e-16);
        // Large w: the Stribeck term vanishes, Tc + B w.
        assert!((f.torque(1.0) - 0.06).abs() < 1e-16);
        assert!((f.torque(-10.0) + 0.24).abs() < 1e-15);
        // magnitude: g(0) = Ts, g(ws) = Tc + (Ts - Tc)/e, g(inf) = Tc.
        assert_eq!(f.magnitude(0.0).to_bits(), 0.06f64.to_bits());
        assert!((f.magnitude(-0.01) - (0.04 + 0.02 * (-1.0f64).exp())).abs() < 1e-16);
        assert_eq!(f.magnitude(f64::NAN).to_bits(), 0.04f64.to_bits());
        assert!((f.magnitude(1e3) - 0.04).abs() < 1e-18);
    }

    #[test]
    fn cb1_stribeck_sign_of_zero_is_zero() {
        let f = cb1();
        assert_eq!(f.torque(0.0).to_bits(), 0.0f64.to_bits());
        assert!(f.torque(-0.0) == 0.0);
        // Just off zero the full static friction acts.
        assert!((f.torque(1e-12) - 0.06).abs() < 1e-12);
        assert!((f.torque(-1e-12) + 0.06).abs() < 1e-12);
        for w in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(f.torque(w).to_bits(), 0.0f64.to_bits());
        }
    }

    #[test]
    fn exponent_paths_agree_with_the_formula() {
        // Exponent 1 and a general exponent, against values computed with pow.
        let one = curve(0.04, 0.06, 0.01, 1.0, 0.02).try_build().unwrap();
        assert!((one.torque(0.02) - 0.04310670566473225).abs() < 1e-16);
        let general = curve(0.04, 0.06, 0.01, 1.5, 0.02).try_build().unwrap();
        assert!((general.torque(-0.02) + 0.041582114931239124).abs() < 1e-16);
        // 2.0 as a square equals the powf form to rounding.
        let sq = cb1();
        for w in [1e-4, 3e-3, 0.01, 0.025] {
            let x: f64 = w / 0.01;
            let t = 0.04 + 0.02 * (-x.powf(2.0)).exp() + 0.02 * w;
            assert!((sq.torque(w) - t).abs() < 1e-16);
        }
    }

    #[test]
    fn ts_below_tc_is_accepted_and_rises() {
        let f = curve(0.05, 0.03, 0.01, 2.0, 0.0).try_build().unwrap();
        assert!(f.magnitude(0.0) < f.magnitude(0.1));
        assert!((f.max_magnitude() - 0.05).abs() < 1e-18);
    }

    #[test]
    fn validation_names_the_field() {
        let bad = |p: StribeckParams| p.try_build().unwrap_err();
        let d = StribeckParams::default();
        assert_eq!(
            bad(StribeckParams {
                coulomb: f64::NAN,
                ..d
            }),
            Error::NonFinite("coulomb")
        );
        assert!(matches!(
            bad(StribeckParams {
                static_friction: -1.0,
                ..d
            }),
            Error::OutOfRange {
                field: "static",
                ..
            }
        ));
        for ws in [0.0, -1.0, 1e-310] {
            assert!(matches!(
                bad(StribeckParams {
                    stribeck_velocity: ws,
                    ..d
                }),
                Error::OutOfRange {
                    field: "stribeck_velocity",
                    ..
                }
            ));
        }
        for delta in [0.05, 10.5] {
            assert!(matches!(
                bad(StribeckParams {
                    exponent: delta,
                    ..d
                }),
                Error::OutOfRange {
                    field: "exponent",
                    ..
                }
            ));
        }
        assert!(matches!(
            bad(StribeckParams { viscous: -0.1, ..d }),
            Error::OutOfRange {
                field: "viscous",
                ..
            }
        ));
        assert!(StribeckParams { exponent: 0.1, ..d }.try_build().is_ok());
        let mut q = quadrants();
        q.neg_right.exponent = 20.0;
        assert!(matches!(
            q.try_build(),
            Err(Error::OutOfRange {
                field: "neg_right.exponent",
                ..
            })
        ));
        let mut q = quadrants();
        q.bias_right = f64::INFINITY;
        assert_eq!(q.try_build(), Err(Error::NonFinite("bias_right")));
    }

    #[test]
    fn section2a_improved_stribeck_picks_the_sub_movement_of_each_quadrant() {
        let p = quadrants();
        let f = p.try_build().unwrap();
        // (w, theta) -> expected sub-movement; theta = 0 is left, w = 0 is positive.
        let cases = [
            (0.5, -0.01, SubMovement::PosLeft),
            (0.5, 0.0, SubMovement::PosLeft),
            (0.5, 0.02, SubMovement::PosRight),
            (-0.5, -0.03, SubMovement::NegLeft),
            (-0.5, 0.0, SubMovement::NegLeft),
            (-0.5, 0.01, SubMovement::NegRight),
            (0.0, 0.01, SubMovement::PosRight),
        ];
        for (w, theta, sub) in cases {
            assert_eq!(SubMovement::of(w, theta), sub);
            assert_eq!(SubMovement::new(sub.is_positive(), sub.half_plane()), sub);
            let c = f.stribeck(sub);
            assert_eq!(f.select(w, theta), c);
            let bias = if theta > 0.0 { -0.003 } else { 0.005 };
            let expected = c.torque(w) + bias;
            assert!((f.torque(w, theta) - expected).abs() < 1e-16, "{sub:?}");
            // At |w| = 0.5 every curve is at Tc + B w: check the quadrant's own Tc.
            if w != 0.0 {
                let sp = p.stribeck(sub);
                let tcbw = w.signum() * sp.coulomb + sp.viscous * w + bias;
                assert!((f.torque(w, theta) - tcbw).abs() < 1e-12, "{sub:?}");
            }
        }
        // Names and order.
        let names: Vec<&str> = SubMovement::ALL.iter().map(|s| s.name()).collect();
        assert_eq!(names, ["pos_left", "pos_right", "neg_left", "neg_right"]);
    }

    #[test]
    fn section2a_bias_flips_with_the_half_plane() {
        let f = quadrants().try_build().unwrap();
        // At rest only the bias acts.
        assert!((f.torque(0.0, -0.05) - 0.005).abs() < 1e-18);
        assert!((f.torque(0.0, 0.0) - 0.005).abs() < 1e-18);
        assert!((f.torque(0.0, 1e-9) + 0.003).abs() < 1e-18);
        assert!((f.torque(f64::NAN, f64::NAN) - 0.005).abs() < 1e-18);
        assert!((f.bias(HalfPlane::of(0.1)) + 0.003).abs() < 1e-18);
        // Uniform model = classic model.
        let u = ImprovedStribeckParams::uniform(StribeckParams::default())
            .try_build()
            .unwrap();
        for (w, th) in [(0.003, -1.0), (-0.02, 1.0), (0.0, 0.0)] {
            assert_eq!(u.torque(w, th).to_bits(), cb1().torque(w).to_bits());
        }
        assert_eq!(u, ImprovedStribeckConfig::uniform(cb1()));
        assert_eq!(cb1(), StribeckConfig::default());
    }

    #[test]
    fn section2a_velocity_loop_has_24_unique_named_parameters() {
        assert_eq!(VelocityLoopModel::PARAMETER_COUNT, 24);
        let n = VelocityLoopModel::PARAMETER_NAMES;
        for i in 0..n.len() {
            for j in 0..i {
                assert_ne!(n[i], n[j]);
            }
        }
        for (k, s) in SubMovement::ALL.iter().enumerate() {
            for (f, name) in STRIBECK_FIELDS.iter().enumerate() {
                assert_eq!(n[2 + 5 * k + f], format!("{}.{}", s.name(), name));
                assert_eq!(s.field_names()[f], n[2 + 5 * k + f]);
            }
        }
    }

    #[test]
    fn section2a_velocity_loop_array_round_trip() {
        let m = VelocityLoopParams {
            a: 0.95,
            b: 0.7,
            ke: 0.6,
            friction: quadrants(),
        }
        .try_build()
        .unwrap();
        let p = m.to_array();
        let back = VelocityLoopModel::from_array(&p, 0.6).unwrap();
        assert_eq!(back, m);
        for (x, y) in p.iter().zip(back.to_array()) {
            assert_eq!(x.to_bits(), y.to_bits());
        }
        assert_eq!(m.params().try_build().unwrap(), m);
        // Errors use the array's names.
        let mut bad = p;
        bad[5] = 20.0;
        assert!(matches!(
            VelocityLoopModel::from_array(&bad, 0.6),
            Err(Error::OutOfRange {
                field: "pos_left.exponent",
                ..
            })
        ));
        let mut bad = p;
        bad[0] = 1.5;
        assert!(matches!(
            VelocityLoopModel::from_array(&bad, 0.6),
            Err(Error::OutOfRange { field: "a", .. })
        ));
        assert!(matches!(
            VelocityLoopModel::from_array(&p, 0.0),
            Err(Error::OutOfRange { field: "ke", .. })
        ));
        assert!(VelocityLoopParams::default().try_build().is_ok());
    }

    #[test]
    fn section2a_velocity_loop_hand_computed_step() {
        // a = 0.9, b = 2 (deg/s)/V, Ke = 0.5 N m/V; pos_left is CB-1's curve,
        // bias_left = 0.001 N m. w = 0.01 rad/s = 0.5729577951308232 deg/s,
        // theta = -1 deg (left), v = 1 V:
        // Tf = 0.047557588823428844 + 0.001; w' = 0.9 w + 2 (1 - Tf / 0.5).
        let mut f = quadrants();
        f.pos_left = StribeckParams::default();
        f.bias_left = 0.001;
        let m = VelocityLoopParams {
            a: 0.9,
            b: 2.0,
            ke: 0.5,
            friction: f,
        }
        .try_build()
        .unwrap();
        let w = m.step(0.5729577951308232, 1.0, -1.0);
        assert!((w - 2.3214316603240253).abs() < 1e-14, "{w}");
        // At rest, right half-plane: only bias_right acts.
        let w = m.step(0.0, 0.0, 2.0);
        assert!((w - 2.0 * 0.003 / 0.5).abs() < 1e-15);
    }

    #[test]
    fn section2a_velocity_loop_step_with_stiction_sticks_and_breaks_away() {
        // a = 1, b = 2 (deg/s)/V, Ke = 0.5 N m/V, the quadrants' curves:
        // right half-plane Ts(+) = 0.03, Ts(-) = 0.07, bias_right = -0.003 N m.
        let m = VelocityLoopParams {
            a: 1.0,
            b: 2.0,
            ke: 0.5,
            friction: quadrants(),
        }
        .try_build()
        .unwrap();
        // Away from zero velocity it is the literal step.
        let w = m.step(3.0, 0.2, 2.0);
        assert!(w > 0.0);
        assert_eq!(m.step_with_stiction(3.0, 0.2, 2.0).to_bits(), w.to_bits());
        // At rest, drive Ke v - bias = 0.5 * 0.05 + 0.003 = 0.028 <= Ts(+) = 0.03: stuck.
        assert_eq!(m.step_with_stiction(0.0, 0.05, 2.0).to_bits(), 0);
        // The literal step moves it by the bias alone (and chatters).
        assert!((m.step(0.0, 0.05, 2.0) - 2.0 * (0.05 + 0.003 / 0.5)).abs() < 1e-15);
        // At rest, drive 0.5 * 0.1 + 0.003 = 0.053 > 0.03: breaks away with
        // w' = (b / Ke)(0.053 - 0.03) = 0.092 deg/s.
        let w = m.step_with_stiction(0.0, 0.1, 2.0);
        assert!((w - 4.0 * (0.053 - 0.03)).abs() < 1e-15, "{w}");
        // Negative drive 0.5 * (-0.1) + 0.003 = -0.047 within Ts(-) = 0.07: stuck.
        assert_eq!(m.step_with_stiction(0.0, -0.1, 2.0).to_bits(), 0);
        // Moving slowly forward under a braking drive: the literal step would
        // cross zero (0.01 + 2 (-0.1 - Tf/0.5) < 0); it stops instead.
        assert!(m.step(0.01, -0.1, 2.0) < 0.0);
        assert_eq!(m.step_with_stiction(0.01, -0.1, 2.0).to_bits(), 0);
        // Non-finite input: the literal step's handling.
        assert_eq!(
            m.step_with_stiction(f64::NAN, 0.1, 2.0).is_nan(),
            m.step(f64::NAN, 0.1, 2.0).is_nan()
        );
    }

    fn lugre_cb1() -> LuGre {
        LuGre::new(
            LuGreParams {
                stiffness: 1000.0,
                damping: 0.05,
            }
            .try_build()
            .unwrap(),
            cb1(),
        )
    }

    #[test]
    fn lugre_steady_state_equals_the_stribeck_curve() {
        for w in [1e-4, -1e-4, 3e-3, -3e-3, 0.01, -0.01, 0.2, -0.2, 5.0, -5.0] {
            let mut l = lugre_cb1();
            let mut t = 0.0;
            for _ in 0..20_000 {
                t = l.update(w, 0.0, 1e-3);
            }
            assert!((t - cb1().torque(w)).abs() < 1e-12, "w = {w}: {t}");
            let z_ss = cb1().magnitude(w) * w.signum() / 1000.0;
            assert!((l.z() - z_ss).abs() < 1e-15);
        }
        // Improved curve: steady state = improved Stribeck, bias included.
        let f = quadrants().try_build().unwrap();
        let cfg = LuGreParams::default().try_build().unwrap();
        for (w, th) in [(0.004, -0.01), (0.004, 0.01), (-0.03, -0.01), (-0.03, 0.02)] {
            let mut l = LuGre::new(cfg, f);
            let mut t = 0.0;
            for _ in 0..5_000 {
                t = l.update(w, th, 1e-2);
            }
            assert!((t - f.torque(w, th)).abs() < 1e-12, "({w}, {th})");
        }
    }

    #[test]
    fn lugre_exact_step_agrees_with_fine_euler() {
        let cfg = LuGreParams::default().try_build().unwrap();
        let g = cb1().magnitude(0.004);
        for (z0, w) in [(0.0, 0.004), (3e-5, -0.004), (-5e-5, 0.004)] {
            let h = 1e-3;
            let exact = cfg.z_step(g, z0, w, h);
            let n = 100_000;
            let mut z = z0;
            for _ in 0..n {
                z += h / n as f64 * cfg.z_rate(g, z, w);
            }
            // Euler's global error is about (rate h / 2n) |dz|, 1e-12 here.
            assert!((exact - z).abs() < 1e-6 * g / 1000.0, "{exact} vs {z}");
        }
        // w = 0: z stays; h <= 0: z stays.
        assert_eq!(cfg.z_step(g, 2e-5, 0.0, 1.0).to_bits(), 2e-5f64.to_bits());
        assert_eq!(cfg.z_step(g, 2e-5, 1.0, -1.0).to_bits(), 2e-5f64.to_bits());
        assert_eq!(
            cfg.z_step(g, 2e-5, 1.0, f64::NAN).to_bits(),
            2e-5f64.to_bits()
        );
    }

    #[test]
    fn lugre_presliding_is_a_spring() {
        // Short motion from rest: z ≈ w t, T ≈ sigma0 w t + (sigma1 + B) w.
        let mut l = lugre_cb1();
        let (w, t) = (1e-4, 1e-3);
        let tq = l.update(w, 0.0, t);
        let spring = 1000.0 * w * t + (0.05 + 0.02) * w;
        assert!((tq - spring).abs() < 2e-3 * spring, "{tq} vs {spring}");
        assert!(l.config().presliding(0.06) > 1e-5 && l.config().presliding(0.06) < 1e-4);
        l.reset();
        assert!(l.z() == 0.0 && l.output() == 0.0);
    }

    #[test]
    fn lugre_without_strength_is_viscous_only() {
        let f = curve(0.0, 0.0, 0.01, 2.0, 0.02).try_build().unwrap();
        let cfg = LuGreParams::default().try_build().unwrap();
        let mut l = LuGre::new(cfg, f);
        for w in [0.0, 0.1, -0.3] {
            let t = l.update(w, 0.0, 1e-3);
            assert!((t - 0.02 * w).abs() < 1e-18);
            assert!(l.z() == 0.0);
        }
        assert!(cfg.z_rate(0.0, 1.0, 1.0) == 0.0);
        assert!(cfg.z_rate(f64::NAN, 1.0, 1.0) == 0.0);
        assert!((cfg.torque(-1.0, 0.02, 1.0, 2.0) - 0.04).abs() < 1e-18);
        assert!(cfg.z_step(0.0, 1.0, 1.0, 1.0) == 0.0);
    }

    #[test]
    fn lugre_holds_on_non_finite_input() {
        let mut l = lugre_cb1();
        let t = l.update(0.01, 0.0, 1e-3);
        let z = l.z();
        for (w, th, h) in [
            (f64::NAN, 0.0, 1e-3),
            (0.1, f64::INFINITY, 1e-3),
            (0.1, 0.0, f64::NAN),
        ] {
            assert_eq!(l.update(w, th, h).to_bits(), t.to_bits());
            assert!(l.status().contains(Status::NON_FINITE_INPUT));
            assert_eq!(l.z().to_bits(), z.to_bits());
        }
        assert!(
            LuGreParams {
                stiffness: 0.0,
                damping: 0.0
            }
            .try_build()
            .is_err()
        );
        assert!(matches!(
            LuGreParams {
                stiffness: 1.0,
                damping: -1.0
            }
            .try_build(),
            Err(Error::OutOfRange {
                field: "damping",
                ..
            })
        ));
    }

    fn any_f64() -> impl Strategy<Value = f64> {
        prop_oneof![
            any::<f64>(),
            Just(f64::NAN),
            Just(f64::INFINITY),
            Just(f64::NEG_INFINITY),
            Just(0.0),
            -1e3..1e3f64,
            -0.05..0.05f64,
        ]
    }

    fn any_curve() -> impl Strategy<Value = StribeckParams> {
        (
            0.0..1.0f64,
            0.0..1.0f64,
            1e-4..1.0f64,
            prop_oneof![Just(1.0), Just(2.0), 0.1..10.0f64],
            0.0..10.0f64,
        )
            .prop_map(|(tc, ts, ws, d, b)| curve(tc, ts, ws, d, b))
    }

    proptest! {
        #[test]
        fn stribeck_is_odd_and_finite(p in any_curve(), w in any_f64()) {
            let f = p.try_build().unwrap();
            let (tp, tn) = (f.torque(w), f.torque(-w));
            prop_assert!(tp.is_finite() && f.magnitude(w).is_finite());
            prop_assert!(tp + tn == 0.0);
            // Opposes motion (B w and g share the sign of w).
            prop_assert!(tp * w >= 0.0 || !w.is_finite());
        }

        #[test]
        fn models_are_finite_for_any_input(
            inputs in proptest::collection::vec((any_f64(), any_f64(), any_f64()), 1..50),
            tl in -1.0..1.0f64, tr in -1.0..1.0f64,
        ) {
            let mut p = quadrants();
            p.bias_left = tl;
            p.bias_right = tr;
            let f = p.try_build().unwrap();
            let m = VelocityLoopParams { a: 1.0, b: 5.0, ke: 0.1, friction: p }.try_build().unwrap();
            let mut l = LuGre::new(LuGreParams { stiffness: 500.0, damping: 0.1 }.try_build().unwrap(), f);
            for (w, th, h) in inputs {
                prop_assert!(f.torque(w, th).is_finite());
                prop_assert!(m.step(w, th, h).is_finite());
                prop_assert!(l.update(w, th, h).is_finite());
                prop_assert!(l.z().is_finite());
            }
        }

        #[test]
        fn lugre_z_is_bounded_at_any_step_size(
            p in any_curve(),
            sigma0 in 1.0..1e6f64,
            steps in proptest::collection::vec((-10.0..10.0f64, prop_oneof![0.0..1e-3f64, 0.0..1e6f64]), 1..100),
        ) {
            let f = p.try_build().unwrap();
            let cfg = LuGreParams { stiffness: sigma0, damping: 0.0 }.try_build().unwrap();
            let mut l = LuGre::new(cfg, f);
            let bound = f.max_magnitude() / sigma0 * (1.0 + 1e-12);
            for (w, h) in steps {
                l.update(w, 0.0, h);
                prop_assert!(l.z().abs() <= bound, "z = {} > {}", l.z(), bound);
                // From rest at constant w: within this w's own g / sigma0.
                let z = cfg.z_step(f.magnitude(w), 0.0, w, h);
                prop_assert!(z.abs() <= f.magnitude(w) / sigma0 * (1.0 + 1e-12));
            }
        }
    }
}
