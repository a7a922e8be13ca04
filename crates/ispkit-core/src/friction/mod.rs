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

use crate::math::clamp;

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

mod improved;
mod lugre;
mod stribeck;
mod velocity_loop;

pub use improved::{
    BIAS_RANGE, HalfPlane, ImprovedStribeckConfig, ImprovedStribeckParams, SubMovement,
};
pub use lugre::{DAMPING_RANGE, LuGre, LuGreConfig, LuGreParams, STIFFNESS_RANGE, StribeckCurve};
pub use stribeck::{
    COULOMB_RANGE, EXPONENT_RANGE, STATIC_RANGE, STRIBECK_VELOCITY_RANGE, StribeckConfig,
    StribeckParams, VISCOUS_RANGE,
};
pub use velocity_loop::{VelocityLoopModel, VelocityLoopParams};

/// Curves and input strategies the tests of every family share.
#[cfg(test)]
mod fixtures {
    use super::*;
    use proptest::prelude::*;

    pub(crate) fn cb1() -> StribeckConfig {
        StribeckParams::default().try_build().unwrap()
    }

    pub(crate) fn curve(tc: f64, ts: f64, ws: f64, delta: f64, b: f64) -> StribeckParams {
        StribeckParams {
            coulomb: tc,
            static_friction: ts,
            stribeck_velocity: ws,
            exponent: delta,
            viscous: b,
        }
    }

    /// Four distinguishable sub-movements and two biases.
    pub(crate) fn quadrants() -> ImprovedStribeckParams {
        ImprovedStribeckParams {
            pos_left: curve(0.01, 0.02, 0.01, 2.0, 0.001),
            pos_right: curve(0.02, 0.03, 0.02, 1.0, 0.002),
            neg_left: curve(0.03, 0.05, 0.01, 1.5, 0.003),
            neg_right: curve(0.04, 0.07, 0.005, 3.0, 0.004),
            bias_left: 0.005,
            bias_right: -0.003,
        }
    }

    pub(crate) fn any_f64() -> impl Strategy<Value = f64> {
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

    pub(crate) fn any_curve() -> impl Strategy<Value = StribeckParams> {
        (
            0.0..1.0f64,
            0.0..1.0f64,
            1e-4..1.0f64,
            prop_oneof![Just(1.0), Just(2.0), 0.1..10.0f64],
            0.0..10.0f64,
        )
            .prop_map(|(tc, ts, ws, d, b)| curve(tc, ts, ws, d, b))
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;
    use proptest::prelude::*;

    proptest! {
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
    }
}
