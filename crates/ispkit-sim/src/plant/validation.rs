//! Validation of the plant settings: [`PlantParams::try_build`].

use ispkit_core::friction::HalfPlane;

use super::{Friction, FrictionTruthParams, PlantConfig, PlantParams, SUB_MOVEMENTS};
use ispkit_core::Range;

use crate::error::{SimError, check};

/// Accepted `inertia`, kg m^2.
pub const INERTIA_RANGE: Range = Range::POSITIVE;
/// Accepted `ke`.
pub const KE_RANGE: Range = Range::POSITIVE;
/// Accepted `cable_stiffness`.
pub const CABLE_STIFFNESS_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `imbalance_torque`.
pub const IMBALANCE_TORQUE_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `imbalance_phase_deg`.
pub const IMBALANCE_PHASE_DEG_RANGE: Range = Range::FINITE;
/// Accepted `structural_mode.frequency_hz` (and below the substeps' limit).
pub const MODE_FREQUENCY_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted `structural_mode.damping`.
pub const MODE_DAMPING_RANGE: Range = Range::closed(0.0, 1.0);
/// Accepted `structural_mode.payload_fraction`.
pub const PAYLOAD_FRACTION_RANGE: Range = Range::open(0.0, 1.0);
/// Accepted `current_loop.bandwidth_hz`.
pub const CURRENT_LOOP_BANDWIDTH_HZ_RANGE: Range = Range::POSITIVE;
/// Accepted `motor.torque_constant`, `motor.resistance`, `motor.supply_voltage`.
pub const MOTOR_RANGE: Range = Range::POSITIVE;
/// Accepted `follow_up_hz` (and `2 pi f ts <= 0.5`).
pub const FOLLOW_UP_HZ_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `initial_angle_deg`.
pub const INITIAL_ANGLE_DEG_RANGE: Range = Range::closed(-180.0, 180.0);

impl PlantParams {
    /// Validates the settings for control period `ts` (s) and `substeps`
    /// integration steps per period; errors name `prefix.field`.
    pub fn try_build(&self, prefix: &str, ts: f64, substeps: u32) -> Result<PlantConfig, SimError> {
        let key = |f: &str| format!("{prefix}.{f}");
        // The period and its substeps are the scenario's `[timing]`.
        let ts = check("timing.ts", ts, crate::timing::TS_RANGE)?;
        check(
            "timing.substeps",
            f64::from(substeps),
            crate::timing::SUBSTEPS_RANGE,
        )?;
        let h = ts / f64::from(substeps);
        let inertia = check(&key("inertia"), self.inertia, INERTIA_RANGE)?;
        let ke = check(&key("ke"), self.ke, KE_RANGE)?;
        let friction = match &self.friction {
            FrictionTruthParams::Static { curve } => Friction::Static(
                curve
                    .try_build()
                    .map_err(|e| SimError::core(&key("friction.curve"), e))?,
            ),
            FrictionTruthParams::LuGre { curve, bristles } => Friction::LuGre(
                curve
                    .try_build()
                    .map_err(|e| SimError::core(&key("friction.curve"), e))?,
                bristles
                    .try_build()
                    .map_err(|e| SimError::core(&key("friction.bristles"), e))?,
            ),
        };
        let cable = check(
            &key("cable_stiffness"),
            self.cable_stiffness,
            CABLE_STIFFNESS_RANGE,
        )?;
        let imbalance = check(
            &key("imbalance_torque"),
            self.imbalance_torque,
            IMBALANCE_TORQUE_RANGE,
        )?;
        let imbalance_phase = check(
            &key("imbalance_phase_deg"),
            self.imbalance_phase_deg,
            IMBALANCE_PHASE_DEG_RANGE,
        )?
        .to_radians();
        let two_mass = match &self.structural_mode {
            None => None,
            Some(m) => {
                let f = check(
                    &key("structural_mode.frequency_hz"),
                    m.frequency_hz,
                    MODE_FREQUENCY_HZ_RANGE,
                )?;
                if f * ts >= 0.5 * f64::from(substeps) / 4.0 {
                    return Err(SimError::invalid(
                        key("structural_mode.frequency_hz"),
                        format!(
                            "{f} Hz is too fast for {substeps} substeps of {h} s: use at most {} Hz or more substeps",
                            0.125 / h
                        ),
                    ));
                }
                let zeta = check(
                    &key("structural_mode.damping"),
                    m.damping,
                    MODE_DAMPING_RANGE,
                )?;
                let frac = check(
                    &key("structural_mode.payload_fraction"),
                    m.payload_fraction,
                    PAYLOAD_FRACTION_RANGE,
                )?;
                let (jl, jm) = (inertia * frac, inertia * (1.0 - frac));
                // Free-free mode of two inertias on a shaft: w^2 = k (1/Jm + 1/Jl).
                let wn = 2.0 * std::f64::consts::PI * f;
                let jr = jm * jl / (jm + jl);
                let k = jr * wn * wn;
                let c = 2.0 * zeta * jr * wn;
                Some([1.0 / jm, 1.0 / jl, k, c])
            }
        };
        let current_bw = match &self.current_loop {
            None => None,
            Some(c) => Some(
                2.0 * std::f64::consts::PI
                    * check(
                        &key("current_loop.bandwidth_hz"),
                        c.bandwidth_hz,
                        CURRENT_LOOP_BANDWIDTH_HZ_RANGE,
                    )?,
            ),
        };
        let motor = match &self.motor {
            None => None,
            Some(m) => Some([
                check(
                    &key("motor.torque_constant"),
                    m.torque_constant,
                    MOTOR_RANGE,
                )?,
                check(&key("motor.resistance"), m.resistance, MOTOR_RANGE)?,
                check(&key("motor.supply_voltage"), m.supply_voltage, MOTOR_RANGE)?,
            ]),
        };
        let follow_up = 2.0
            * std::f64::consts::PI
            * check(&key("follow_up_hz"), self.follow_up_hz, FOLLOW_UP_HZ_RANGE)?;
        if follow_up * ts > 0.5 {
            return Err(SimError::invalid(
                key("follow_up_hz"),
                "must be far below the control rate (2 pi f ts <= 0.5)",
            ));
        }
        let initial_angle = check(
            &key("initial_angle_deg"),
            self.initial_angle_deg,
            INITIAL_ANGLE_DEG_RANGE,
        )?
        .to_radians();
        let curve = match &friction {
            Friction::Static(c) | Friction::LuGre(c, _) => c,
        };
        let subs = SUB_MOVEMENTS.map(|sub| *curve.stribeck(sub));
        let uniform_curve = subs.iter().all(|c| *c == subs[0])
            && curve.bias(HalfPlane::Left).to_bits() == curve.bias(HalfPlane::Right).to_bits();
        let power_law = subs
            .iter()
            .any(|c| c.exponent().to_bits() != 2.0f64.to_bits());
        let current_decay = match current_bw {
            Some(wc) => {
                let decay = (-wc * h).exp();
                [decay, (1.0 - decay) / (wc * h)]
            }
            None => [0.0, 1.0],
        };
        Ok(PlantConfig {
            ts,
            substeps,
            h,
            inertia,
            ke,
            friction,
            cable,
            imbalance,
            imbalance_phase,
            two_mass,
            current_bw,
            motor,
            follow_up,
            initial_angle,
            current_decay,
            uniform_curve,
            power_law,
        })
    }
}
