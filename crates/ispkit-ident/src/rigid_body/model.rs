//! The model: its parameter sets ([`Friction`], [`ModelForm`]), its
//! parameters ([`RigidBodyParams`]) and a record of one axis
//! ([`RigidBodyData`]).

use serde::{Deserialize, Serialize};

use super::kernel::Coefs;
use crate::conditioning::{central_difference, zero_phase_lowpass};
use crate::error::{IdentError, check_finite, check_same_length, check_ts};

/// The parameter set of the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Friction {
    /// `inertia, coulomb, viscous`: `Tf = Tc sgn(w) + B w`.
    Coulomb,
    /// `inertia, coulomb_pos, coulomb_neg, viscous_pos, viscous_neg`.
    AsymmetricCoulomb,
    /// `inertia, coulomb, static, stribeck_velocity, exponent, viscous`
    /// (IDENT-1's model).
    #[default]
    Stribeck,
    /// `inertia, coulomb_pos, coulomb_neg, static_pos, static_neg,
    /// stribeck_velocity, exponent, viscous_pos, viscous_neg` (one Stribeck
    /// velocity and exponent for both directions).
    AsymmetricStribeck,
}

/// A model: the friction's parameter set, and whether a constant torque
/// `offset` (imbalance, amplifier offset) is identified too.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
pub struct ModelForm {
    /// Friction parameters.
    pub friction: Friction,
    /// Identify a constant torque offset (appended as `offset`).
    pub offset: bool,
}

impl ModelForm {
    /// The form without offset.
    pub fn new(friction: Friction) -> Self {
        ModelForm {
            friction,
            offset: false,
        }
    }

    /// The coordinates of the parameter vector, in order.
    fn slots(&self) -> Vec<Slot> {
        let mut v = self.friction.slots().to_vec();
        if self.offset {
            v.push(Slot::Offset);
        }
        v
    }

    /// Parameter names, in the order of the parameter vector.
    pub fn names(&self) -> Vec<&'static str> {
        self.slots().into_iter().map(Slot::name).collect()
    }

    /// Whether the levels depend on the direction of motion.
    pub fn is_asymmetric(&self) -> bool {
        matches!(
            self.friction,
            Friction::AsymmetricCoulomb | Friction::AsymmetricStribeck
        )
    }

    /// Refuses the forms the data cannot determine: a torque offset with
    /// direction-dependent Coulomb levels (while moving, only `Tc+ + offset`
    /// and `Tc- - offset` act, so the offset is their unobservable split).
    pub fn check_identifiable(&self) -> Result<(), IdentError> {
        if self.is_asymmetric() && self.offset {
            return Err(IdentError::unidentifiable(
                "a torque offset cannot be told apart from direction-dependent Coulomb levels (only Tc+ + offset and Tc- - offset act while moving): fit the asymmetric model without offset, or the symmetric model with offset",
            ));
        }
        Ok(())
    }

    /// Whether the Stribeck part is identified.
    pub fn has_stribeck(&self) -> bool {
        matches!(
            self.friction,
            Friction::Stribeck | Friction::AsymmetricStribeck
        )
    }
}

/// A coordinate of a parameter vector: the field, or the tied pair of
/// fields, it stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Slot {
    Inertia,
    /// Both Coulomb levels (and the static ones with them: without a
    /// Stribeck part, `Ts = Tc`; a `Static` slot later overrides them).
    Coulomb,
    CoulombPos,
    CoulombNeg,
    Static,
    StaticPos,
    StaticNeg,
    StribeckVelocity,
    Exponent,
    Viscous,
    ViscousPos,
    ViscousNeg,
    Offset,
}

impl Friction {
    /// The coordinates of the parameter vector, in order (without offset).
    fn slots(self) -> &'static [Slot] {
        use Slot::*;
        match self {
            Friction::Coulomb => &[Inertia, Coulomb, Viscous],
            Friction::AsymmetricCoulomb => {
                &[Inertia, CoulombPos, CoulombNeg, ViscousPos, ViscousNeg]
            }
            Friction::Stribeck => &[
                Inertia,
                Coulomb,
                Static,
                StribeckVelocity,
                Exponent,
                Viscous,
            ],
            Friction::AsymmetricStribeck => &[
                Inertia,
                CoulombPos,
                CoulombNeg,
                StaticPos,
                StaticNeg,
                StribeckVelocity,
                Exponent,
                ViscousPos,
                ViscousNeg,
            ],
        }
    }
}

impl Slot {
    fn name(self) -> &'static str {
        match self {
            Slot::Inertia => "inertia",
            Slot::Coulomb => "coulomb",
            Slot::CoulombPos => "coulomb_pos",
            Slot::CoulombNeg => "coulomb_neg",
            Slot::Static => "static",
            Slot::StaticPos => "static_pos",
            Slot::StaticNeg => "static_neg",
            Slot::StribeckVelocity => "stribeck_velocity",
            Slot::Exponent => "exponent",
            Slot::Viscous => "viscous",
            Slot::ViscousPos => "viscous_pos",
            Slot::ViscousNeg => "viscous_neg",
            Slot::Offset => "offset",
        }
    }

    /// The value (the positive-direction one of a tied pair).
    fn get(self, p: &RigidBodyParams) -> f64 {
        match self {
            Slot::Inertia => p.inertia,
            Slot::Coulomb | Slot::CoulombPos => p.coulomb_pos,
            Slot::CoulombNeg => p.coulomb_neg,
            Slot::Static | Slot::StaticPos => p.static_pos,
            Slot::StaticNeg => p.static_neg,
            Slot::StribeckVelocity => p.stribeck_velocity,
            Slot::Exponent => p.exponent,
            Slot::Viscous | Slot::ViscousPos => p.viscous_pos,
            Slot::ViscousNeg => p.viscous_neg,
            Slot::Offset => p.offset,
        }
    }

    fn set(self, p: &mut RigidBodyParams, v: f64) {
        match self {
            Slot::Inertia => p.inertia = v,
            Slot::Coulomb => {
                p.coulomb_pos = v;
                p.coulomb_neg = v;
                p.static_pos = v;
                p.static_neg = v;
            }
            Slot::CoulombPos => {
                p.coulomb_pos = v;
                p.static_pos = v;
            }
            Slot::CoulombNeg => {
                p.coulomb_neg = v;
                p.static_neg = v;
            }
            Slot::Static => {
                p.static_pos = v;
                p.static_neg = v;
            }
            Slot::StaticPos => p.static_pos = v,
            Slot::StaticNeg => p.static_neg = v,
            Slot::StribeckVelocity => p.stribeck_velocity = v,
            Slot::Exponent => p.exponent = v,
            Slot::Viscous => {
                p.viscous_pos = v;
                p.viscous_neg = v;
            }
            Slot::ViscousPos => p.viscous_pos = v,
            Slot::ViscousNeg => p.viscous_neg = v,
            Slot::Offset => p.offset = v,
        }
    }
}

/// All parameters of the rigid body, in the units of the data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RigidBodyParams {
    /// Inertia `J`, torque unit / (rate unit / s); `> 0`.
    pub inertia: f64,
    /// Coulomb level `Tc+` in the positive direction, torque unit.
    pub coulomb_pos: f64,
    /// Coulomb level `Tc-` in the negative direction (a magnitude).
    pub coulomb_neg: f64,
    /// Static (breakaway) level `Ts+`.
    pub static_pos: f64,
    /// Static level `Ts-` (a magnitude).
    pub static_neg: f64,
    /// Stribeck velocity `ws`, rate unit; `> 0`.
    pub stribeck_velocity: f64,
    /// Stribeck exponent `δ`.
    pub exponent: f64,
    /// Viscous coefficient `B+`, torque unit / rate unit.
    pub viscous_pos: f64,
    /// Viscous coefficient `B-`.
    pub viscous_neg: f64,
    /// Constant torque offset.
    pub offset: f64,
}

impl RigidBodyParams {
    /// The parameters of `form` from its parameter vector `x`; the rest from
    /// `base` (tied pairs get the same value).
    pub fn from_vector(form: ModelForm, x: &[f64], base: &RigidBodyParams) -> RigidBodyParams {
        let mut p = *base;
        for (i, slot) in form.slots().into_iter().enumerate() {
            slot.set(&mut p, x.get(i).copied().unwrap_or(0.0));
        }
        p
    }

    /// The parameter vector of `form` (positive-direction values for tied pairs).
    pub fn to_vector(&self, form: ModelForm) -> Vec<f64> {
        form.slots().into_iter().map(|s| s.get(self)).collect()
    }

    /// The friction torque `Tf(w)` (without the offset).
    pub fn friction(&self, w: f64) -> f64 {
        let (tc, ts, bv, s) = if w > 0.0 {
            (self.coulomb_pos, self.static_pos, self.viscous_pos, 1.0)
        } else if w < 0.0 {
            (self.coulomb_neg, self.static_neg, self.viscous_neg, -1.0)
        } else {
            return 0.0;
        };
        let phi = (-(w.abs() / self.stribeck_velocity).powf(self.exponent)).exp();
        s * (tc + (ts - tc) * phi) + bv * w
    }

    pub(crate) fn coefs(&self) -> Coefs {
        let drop_pos = self.static_pos - self.coulomb_pos;
        let drop_neg = self.static_neg - self.coulomb_neg;
        Coefs {
            inv_j: 1.0 / self.inertia,
            offset: self.offset,
            tc_pos: self.coulomb_pos,
            drop_pos,
            bv_pos: self.viscous_pos,
            tc_neg: self.coulomb_neg,
            drop_neg,
            bv_neg: self.viscous_neg,
            inv_ws: 1.0 / self.stribeck_velocity,
            exponent: self.exponent,
            stribeck: drop_pos != 0.0 || drop_neg != 0.0,
        }
    }
}

impl Default for RigidBodyParams {
    /// Unit inertia, no friction, Stribeck velocity 1, exponent 2.
    fn default() -> Self {
        RigidBodyParams {
            inertia: 1.0,
            coulomb_pos: 0.0,
            coulomb_neg: 0.0,
            static_pos: 0.0,
            static_neg: 0.0,
            stribeck_velocity: 1.0,
            exponent: 2.0,
            viscous_pos: 0.0,
            viscous_neg: 0.0,
            offset: 0.0,
        }
    }
}

/// What the output column measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OutputKind {
    /// A rate (e.g. a gyro, deg/s).
    #[default]
    Velocity,
    /// A position (e.g. an encoder, deg): differentiated after a zero-phase
    /// low-pass.
    Position,
}

/// A record of one axis: torque per period (held), rate per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidBodyData {
    pub(super) torque: Vec<f64>,
    pub(super) velocity: Vec<f64>,
    pub(super) ts: f64,
}

/// Fewest samples a fit accepts.
pub const MIN_SAMPLES: usize = 20;

impl RigidBodyData {
    /// A record from a torque (held over each period `ts`, s) and the rate
    /// at the start of each period. Errors on NaN/inf rows (naming the
    /// signal and sample), different lengths, fewer than [`MIN_SAMPLES`].
    pub fn new(torque: Vec<f64>, velocity: Vec<f64>, ts: f64) -> Result<Self, IdentError> {
        let ts = check_ts(ts)?;
        check_same_length(("torque", &torque), ("velocity", &velocity))?;
        check_finite("torque", &torque)?;
        check_finite("velocity", &velocity)?;
        if torque.len() < MIN_SAMPLES {
            return Err(IdentError::TooFewSamples {
                what: "rigid-body record".to_owned(),
                found: torque.len(),
                needed: MIN_SAMPLES,
            });
        }
        Ok(RigidBodyData {
            torque,
            velocity,
            ts,
        })
    }

    /// A record from a torque and a position: the rate is the central
    /// difference of the position low-passed at `cutoff_hz` without phase.
    pub fn from_position(
        torque: Vec<f64>,
        position: Vec<f64>,
        ts: f64,
        cutoff_hz: f64,
    ) -> Result<Self, IdentError> {
        check_finite("position", &position)?;
        let ts = check_ts(ts)?;
        let filtered = zero_phase_lowpass(&position, cutoff_hz, ts)?;
        Self::new(torque, central_difference(&filtered, ts), ts)
    }

    /// A record from table columns: `torque = gain × input`, the output a
    /// velocity or a position (low-passed at `position_cutoff_hz` before
    /// differentiating).
    pub fn from_columns(
        input: &[f64],
        input_gain: f64,
        output: &[f64],
        kind: OutputKind,
        ts: f64,
        position_cutoff_hz: f64,
    ) -> Result<Self, IdentError> {
        if !input_gain.is_finite() || input_gain == 0.0 {
            return Err(IdentError::setting(
                "input_gain",
                crate::error::Num(input_gain),
                "must be a finite, nonzero number",
            ));
        }
        check_finite("input", input)?;
        let torque: Vec<f64> = input.iter().map(|v| v * input_gain).collect();
        match kind {
            OutputKind::Velocity => Self::new(torque, output.to_vec(), ts),
            OutputKind::Position => {
                Self::from_position(torque, output.to_vec(), ts, position_cutoff_hz)
            }
        }
    }

    /// Torque per period.
    pub fn torque(&self) -> &[f64] {
        &self.torque
    }

    /// Rate per sample.
    pub fn velocity(&self) -> &[f64] {
        &self.velocity
    }

    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.torque.len()
    }

    /// Whether the record is empty (never, once built).
    pub fn is_empty(&self) -> bool {
        self.torque.is_empty()
    }

    /// Checks that the record can identify a rigid body: the torque and
    /// the rate vary (see [`crate::excitation`]), naming what is missing.
    ///
    /// # Errors
    ///
    /// [`IdentError::Unidentifiable`] for a constant (or all-zero) torque
    /// or rate, [`IdentError::TooLarge`] for overflowing values.
    pub fn check_excitation(&self) -> Result<(), IdentError> {
        use crate::excitation::{Role, check_varies};
        check_varies("torque", Role::Input, &self.torque)?;
        check_varies("velocity", Role::Output, &self.velocity)
    }

    /// Checks that the rate moves in both directions (for asymmetric
    /// models), naming the direction that is missing.
    pub(crate) fn check_directions(&self, deadband: f64, needed: usize) -> Result<(), IdentError> {
        let pos = self.velocity.iter().filter(|w| **w > deadband).count();
        let neg = self.velocity.iter().filter(|w| **w < -deadband).count();
        for (count, dir) in [(pos, "positive"), (neg, "negative")] {
            if count < needed {
                return Err(IdentError::Unidentifiable {
                    reason: format!(
                        "the rate exceeds the dead band {deadband} in the {dir} direction in only {count} samples (at least {needed} needed): excite motion in both directions"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// The dead band of an equation-error fit: the rate at or below which a
/// sample counts as rest. A stated one must be finite and non-negative;
/// without one, `estimate` gives it from the record.
pub(crate) fn stated_deadband(
    deadband: Option<f64>,
    estimate: impl FnOnce() -> f64,
) -> Result<f64, IdentError> {
    match deadband {
        Some(d) if d.is_finite() && d >= 0.0 => Ok(d),
        Some(d) => Err(IdentError::setting(
            "deadband",
            crate::error::Num(d),
            "must be a finite number >= 0",
        )),
        None => Ok(estimate()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_vectors_round_trip_for_every_form() {
        let p = RigidBodyParams {
            inertia: 1.0,
            coulomb_pos: 2.0,
            coulomb_neg: 3.0,
            static_pos: 4.0,
            static_neg: 5.0,
            stribeck_velocity: 6.0,
            exponent: 7.0,
            viscous_pos: 8.0,
            viscous_neg: 9.0,
            offset: 10.0,
        };
        let form = ModelForm {
            friction: Friction::AsymmetricStribeck,
            offset: true,
        };
        let v = p.to_vector(form);
        assert!(
            v.iter()
                .zip(1..=10)
                .all(|(a, b)| a.to_bits() == f64::from(b).to_bits())
        );
        assert_eq!(
            RigidBodyParams::from_vector(form, &v, &RigidBodyParams::default()),
            p
        );
        let s = ModelForm::new(Friction::Stribeck);
        assert_eq!(
            s.names(),
            [
                "inertia",
                "coulomb",
                "static",
                "stribeck_velocity",
                "exponent",
                "viscous"
            ]
        );
        let q = RigidBodyParams::from_vector(
            s,
            &[1.0, 2.0, 4.0, 6.0, 7.0, 8.0],
            &RigidBodyParams::default(),
        );
        assert_eq!(
            (q.coulomb_neg, q.static_neg, q.viscous_neg),
            (2.0, 4.0, 8.0)
        );
        assert_eq!(q.friction(0.0).to_bits(), 0.0f64.to_bits());
        assert!(
            (q.friction(-1.0) - (-(2.0 + 2.0 * (-(1.0f64 / 6.0).powf(7.0)).exp()) - 8.0)).abs()
                < 1e-12
        );
    }

    #[test]
    fn bad_records_are_refused_with_the_place() {
        let e = RigidBodyData::new(vec![0.0; 30], vec![0.0; 29], 1e-3).unwrap_err();
        assert!(matches!(e, IdentError::LengthMismatch { .. }), "{e}");
        let mut w = vec![0.1; 30];
        w[7] = f64::NAN;
        let e = RigidBodyData::new(vec![0.0; 30], w, 1e-3).unwrap_err();
        assert!(e.to_string().contains("sample 7"), "{e}");
        let e = RigidBodyData::new(vec![0.0; 5], vec![0.0; 5], 1e-3).unwrap_err();
        assert!(matches!(e, IdentError::TooFewSamples { .. }), "{e}");
    }
}
