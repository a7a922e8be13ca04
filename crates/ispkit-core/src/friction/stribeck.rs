//! The classic Stribeck curve (Section II.A): Coulomb, static and viscous
//! friction with the Stribeck dip between them; the CB-1 benchmark's curve.

use super::{FrictionModel, saturate};
use crate::error::{Error, Range};
use crate::math::{exp, powf, signum0};
use macro_rules_attribute::apply;

/// Field names of a plain [`StribeckParams`], as spelled in scenario files.
pub(super) const STRIBECK_FIELDS: [&str; 5] = [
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
#[apply(settings!)]
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", serde(default))]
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

/// Accepted Coulomb level `coulomb`, N m.
pub const COULOMB_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted static level `static`, N m.
pub const STATIC_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted Stribeck velocity `stribeck_velocity`.
pub const STRIBECK_VELOCITY_RANGE: Range = Range::POSITIVE;
/// Accepted shape exponent `exponent`.
pub const EXPONENT_RANGE: Range = Range::closed(0.1, 10.0);
/// Accepted viscous coefficient `viscous`.
pub const VISCOUS_RANGE: Range = Range::NON_NEGATIVE;

impl StribeckParams {
    /// Validates the settings.
    pub fn try_build(&self) -> Result<StribeckConfig, Error> {
        self.build_named(&STRIBECK_FIELDS)
    }

    /// Validates with the field names `names` (so an improved model can report
    /// `neg_right.exponent` instead of `exponent`).
    pub(super) fn build_named(&self, names: &[&'static str; 5]) -> Result<StribeckConfig, Error> {
        let [n_tc, n_ts, n_ws, n_delta, n_b] = *names;
        let coulomb = COULOMB_RANGE.check(n_tc, self.coulomb)?;
        let static_friction = STATIC_RANGE.check(n_ts, self.static_friction)?;
        // An open 0 refuses subnormals too: 1/ws would overflow.
        let ws = STRIBECK_VELOCITY_RANGE.check(n_ws, self.stribeck_velocity)?;
        let exponent = EXPONENT_RANGE.check(n_delta, self.exponent)?;
        let viscous = VISCOUS_RANGE.check(n_b, self.viscous)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::friction::fixtures::*;
    use proptest::prelude::*;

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
        crate::error::assert_out_of_range(q.try_build(), "neg_right.exponent");
        let mut q = quadrants();
        q.bias_right = f64::INFINITY;
        assert_eq!(q.try_build(), Err(Error::NonFinite("bias_right")));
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
    }
}
