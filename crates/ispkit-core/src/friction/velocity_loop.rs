//! The 24-parameter nonlinear model of the velocity-stabilized loop
//! (Section II.A): a first-order linear part plus improved Stribeck friction,
//! in the controller's deg/s and deg.

use super::{
    HalfPlane, ImprovedStribeckConfig, ImprovedStribeckParams, StribeckParams, SubMovement,
    saturate,
};
use crate::error::{Error, finite, in_closed, positive};
use crate::math::deg_to_rad;
use macro_rules_attribute::apply;

/// Settings of the nonlinear model of the velocity-stabilized loop
/// (Section II.A): a first-order linear part plus improved Stribeck friction.
/// See [`VelocityLoopModel`].
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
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
        let f = &self.friction;
        let s = |sub: SubMovement| {
            let c = f.stribeck(sub);
            [
                c.coulomb(),
                c.static_friction(),
                c.stribeck_velocity(),
                c.exponent(),
                c.viscous(),
            ]
        };
        let [pl, pr, nl, nr] = SubMovement::ALL.map(s);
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
            f.bias(HalfPlane::Left),
            f.bias(HalfPlane::Right),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::fixtures::*;
    use crate::friction::stribeck::STRIBECK_FIELDS;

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
        crate::error::assert_out_of_range(
            VelocityLoopModel::from_array(&bad, 0.6),
            "pos_left.exponent",
        );
        let mut bad = p;
        bad[0] = 1.5;
        crate::error::assert_out_of_range(VelocityLoopModel::from_array(&bad, 0.6), "a");
        crate::error::assert_out_of_range(VelocityLoopModel::from_array(&p, 0.0), "ke");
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
}
