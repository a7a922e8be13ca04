//! The compensator's model file from a rigid-body friction fit
//! (`ispkit identify --model rigid-body --out`, the Python package's
//! `identify(..., model_file=...)`).

use ispkit_core::friction::{ImprovedStribeckParams, StribeckParams};
use ispkit_ident::rigid_body::{Friction, RigidBodyParams};
use ispkit_sim::model::{ModelFile, ModelKind};

/// The model file of the fitted parameters `p` of a `friction` law, with
/// the fit's `rmse`: the curve in SI, the log's rate column taken as
/// deg/s (so the Stribeck velocity and the viscous coefficient are
/// converted from deg/s to rad/s); a Coulomb law's static level is its
/// Coulomb level.
pub fn model_file(p: &RigidBodyParams, friction: Friction, rmse: f64) -> ModelFile {
    let deg_per_rad = 180.0 / std::f64::consts::PI;
    let curve = |tc: f64, ts: f64, bv: f64| StribeckParams {
        coulomb: tc,
        static_friction: if matches!(friction, Friction::Coulomb | Friction::AsymmetricCoulomb) {
            tc
        } else {
            ts
        },
        stribeck_velocity: p.stribeck_velocity / deg_per_rad,
        exponent: p.exponent,
        viscous: bv * deg_per_rad,
    };
    let pos = curve(p.coulomb_pos, p.static_pos, p.viscous_pos);
    let neg = curve(p.coulomb_neg, p.static_neg, p.viscous_neg);
    ModelFile {
        kind: ModelKind::RigidBody,
        friction: ImprovedStribeckParams {
            pos_left: pos,
            pos_right: pos,
            neg_left: neg,
            neg_right: neg,
            bias_left: 0.0,
            bias_right: 0.0,
        },
        linear: None,
        rmse: Some(rmse),
    }
}
