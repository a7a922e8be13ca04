//! What the Eq. (20) record of step 1 does not identify, and the stated
//! values the 24-parameter fit holds it at, with their reasons.
//!
//! The identification signal of Eq. (20) moves the velocity loop at up to
//! about the Stribeck velocity of the platform's class and no faster, on a
//! still carrier: the record shows the breakaway and the start of the
//! Stribeck dip, but neither its end (the Coulomb level), nor the viscous
//! slope beyond, nor the dip's exact shape. Left free, those coordinates end
//! on their bounds or trade against one another from one record to the
//! next; held at stated values, the fit places the rest.

use ispkit_ident::velocity_loop::FixedCoordinates;
use serde::Serialize;

/// Exponent `delta_i` of Eq. (3) the fit holds every sub-movement at: the
/// Gaussian Stribeck curve, the usual shape of the class (Armstrong-Helouvry,
/// Dupont and Canudas de Wit's survey, Automatica 1994; the LuGre paper,
/// Canudas de Wit et al., IEEE TAC 1995, uses it too). The Eq. (20) record
/// stays below the breakaway's end, where a curve's exponent and its
/// Stribeck velocity trade against each other: the record does not place it.
pub const FIXED_EXPONENT: f64 = 2.0;

/// Viscous coefficient `B_i` of Eq. (3) the fit holds every sub-movement
/// at, N m s/rad. The Eq. (20) record reaches about 0.055 rad/s (3.2 deg/s),
/// where even 0.1 N m s/rad (a generous figure for a ball-bearing gimbal
/// with a brushless torque motor, whose damping is a few 1e-3 to 1e-2
/// N m s/rad) makes 0.0055 N m, a few % of the breakaway level and the same
/// shape over the record's rates as the Stribeck dip's far side: the record
/// does not place it (left free it ended at 3.0 in one sub-movement, on its
/// bound). 0 attributes to viscous friction nothing the record shows; the
/// compensator works at the record's rates, where the omission costs at most
/// `B wmax`.
pub const FIXED_VISCOUS: f64 = 0.0;

/// Reach of the Stribeck-velocity search over the record's largest rate.
/// A Stribeck velocity is seen while the record traverses an appreciable
/// part of the dip: at `ws = 2 wmax` a Gaussian curve has fallen
/// `1 - exp(-1/4)` = 22 % of the way to Coulomb at the record's largest
/// rate; beyond it the curve over the record is `Ts - (Ts - Tc) (w/ws)^2`
/// within 3 % of the dip (the next term, `(w/ws)^4 / 2`), whose `ws` and
/// `Ts - Tc` the record cannot split. The default 0.5 would exclude every
/// plant whose breakaway ends above the record's rates.
pub const STRIBECK_REACH: f64 = 2.0;

/// Stribeck velocity `ws_i` of Eq. (3) the fit holds every sub-movement
/// at, rad/s: the breakaway velocity of the public EO gimbal model the
/// platform's class is drawn from (breakaway 0.177 N m at 0.074 rad/s,
/// DESIGN 2a). The Eq. (20) record's rates reach about the Stribeck velocity
/// and no further, so the end of the dip, and with it the Coulomb level, is
/// not in the record: `ws` and `Tc` trade against each other. Left free
/// (measured on the 64X platform at its calibrated level), the fitted `ws`
/// jumped between 0.03 and 0.14 rad/s (its bound) for 0.5 % changes of the
/// friction level, the Coulomb levels between 0.004 and 0.03 N m, and the
/// PI + NFFCS row built on them between 9 and 20 %; held at the class's
/// value, the row moves by 0.5 points over the same range and no coordinate
/// ends on a bound.
pub const FIXED_STRIBECK_VELOCITY: f64 = 0.074;

/// A parameter family the fit holds at a stated value.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedParameter {
    /// The coordinate names (`pos_left.exponent`, ...).
    pub name: String,
    /// The value.
    pub value: f64,
    /// Why the record cannot place it, and why this value.
    pub reason: String,
}

/// The coordinates the Eq. (20) record cannot identify, held at stated
/// values (see [`FIXED_STRIBECK_VELOCITY`], [`FIXED_EXPONENT`],
/// [`FIXED_VISCOUS`]).
pub fn fixed_coordinates() -> FixedCoordinates {
    FixedCoordinates {
        stribeck_velocity: Some(FIXED_STRIBECK_VELOCITY),
        exponent: Some(FIXED_EXPONENT),
        viscous: Some(FIXED_VISCOUS),
    }
}

/// The fixed coordinates of `names` (as the fit lists them) with their
/// values (those of `fixed`) and reasons.
pub(crate) fn fixed_parameters(names: &[String], fixed: &FixedCoordinates) -> Vec<FixedParameter> {
    let stated = |v: Option<f64>, ours: f64, reason: &'static str| match v {
        Some(v) if v.to_bits() == ours.to_bits() => Some((v, reason)),
        Some(v) => Some((v, "set by the plan")),
        None => None,
    };
    names
        .iter()
        .filter_map(|n| {
            let (value, reason) = if n.ends_with(".stribeck_velocity") {
                stated(
                    fixed.stribeck_velocity,
                    FIXED_STRIBECK_VELOCITY,
                    "the breakaway velocity of the public EO gimbal model of the platform's class (0.074 rad/s); the record's rates reach about the Stribeck velocity and no further, so the end of the dip and the Coulomb level are not in it and trade against the Stribeck velocity (left free, the fit jumped between 0.03 and 0.14 rad/s for 0.5 % changes of the friction level)",
                )?
            } else if n.ends_with(".exponent") {
                stated(
                    fixed.exponent,
                    FIXED_EXPONENT,
                    "the Gaussian Stribeck curve, the class's usual shape (Armstrong-Helouvry et al., Automatica 1994); the record stays below the breakaway's end, where the exponent trades against the Stribeck velocity",
                )?
            } else if n.ends_with(".viscous") {
                stated(
                    fixed.viscous,
                    FIXED_VISCOUS,
                    "the record's rates (<= 0.055 rad/s) make any plausible viscous torque a few % of the breakaway level, in the shape of the Stribeck dip's far side: not placed by the record; 0 attributes to it nothing the record shows",
                )?
            } else {
                return None;
            };
            Some(FixedParameter {
                name: n.clone(),
                value,
                reason: reason.to_owned(),
            })
        })
        .collect()
}
