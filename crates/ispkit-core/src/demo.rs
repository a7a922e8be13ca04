//! Canonical demonstration settings shared by docs, tests and benches: the
//! CB-1 plant's friction split into four sub-movements, and a controller with
//! every block on.

use crate::adaptive_law::{LawParams, ProjectionParams};
use crate::controller::{ControllerParams, Mode};
use crate::filter::{NotchParams, SmoothingParams};
use crate::friction::{ImprovedStribeckParams, StribeckParams};
use crate::observer::ObserverParams;
use crate::pi::{AntiWindup, PiParams};

/// An improved Stribeck model around CB-1's friction: each sub-movement a
/// few percent apart, and the half-plane biases of a small cable restraint.
pub fn friction() -> ImprovedStribeckParams {
    let base = StribeckParams::default();
    let scaled = |k: f64, d: f64| StribeckParams {
        coulomb: base.coulomb * k,
        static_friction: base.static_friction * k,
        exponent: d,
        ..base
    };
    ImprovedStribeckParams {
        pos_left: scaled(1.0, 2.0),
        pos_right: scaled(1.05, 2.0),
        neg_left: scaled(0.95, 1.5),
        neg_right: scaled(1.1, 2.0),
        bias_left: -0.004,
        bias_right: 0.004,
    }
}

/// The controller with every block on: PI with anti-windup and bound, a notch
/// at 150 Hz, NFFCS, PA-MRAC with the deployment safeguards, and the observer
/// with 100 Hz filters on each measured value.
pub fn full_controller() -> ControllerParams {
    ControllerParams {
        mode: Mode::Mrac,
        u_ref: 0.0,
        pi: PiParams {
            anti_windup: AntiWindup::Conditional,
            ..PiParams::default()
        },
        notch: Some(NotchParams {
            center_hz: 150.0,
            width_hz: 40.0,
            depth_db: 20.0,
        }),
        law: LawParams::Projection(ProjectionParams {
            s0_init: 7.07e-7,
            ..ProjectionParams::default()
        }),
        observer: ObserverParams::uniform(SmoothingParams::CutoffHz(100.0)),
        ..ControllerParams::default()
    }
}

/// Any rate a faulty sensor may deliver, deg/s: any `f64`, NaN, infinity or
/// a value within 1000 deg/s (the blocks' property tests feed it).
#[cfg(test)]
pub(crate) fn any_rate() -> impl proptest::strategy::Strategy<Value = f64> {
    use proptest::prelude::*;
    prop_oneof![
        any::<f64>(),
        Just(f64::NAN),
        Just(f64::INFINITY),
        -1e3..1e3f64
    ]
}
