//! Validation of the plant settings: [`PlantParams::try_build`].

use ispkit_core::friction::HalfPlane;

use super::{Friction, FrictionTruthParams, PlantConfig, PlantParams, SUB_MOVEMENTS};
use crate::error::{SimError, finite, in_range, non_negative, positive};

impl PlantParams {
    /// Validates the settings for control period `ts` (s) and `substeps`
    /// integration steps per period; errors name `prefix.field`.
    pub fn try_build(&self, prefix: &str, ts: f64, substeps: u32) -> Result<PlantConfig, SimError> {
        let key = |f: &str| format!("{prefix}.{f}");
        // The period and its substeps are the scenario's `[timing]`.
        let ts = positive("timing.ts", ts)?;
        if substeps == 0 || substeps > 1000 {
            return Err(SimError::invalid(
                "timing.substeps",
                format!("{substeps} is outside the accepted range [1, 1000]"),
            ));
        }
        let h = ts / f64::from(substeps);
        let inertia = positive(&key("inertia"), self.inertia)?;
        let ke = positive(&key("ke"), self.ke)?;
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
        let cable = non_negative(&key("cable_stiffness"), self.cable_stiffness)?;
        let imbalance = non_negative(&key("imbalance_torque"), self.imbalance_torque)?;
        let imbalance_phase =
            finite(&key("imbalance_phase_deg"), self.imbalance_phase_deg)?.to_radians();
        let two_mass = match &self.structural_mode {
            None => None,
            Some(m) => {
                let f = positive(&key("structural_mode.frequency_hz"), m.frequency_hz)?;
                if f * ts >= 0.5 * f64::from(substeps) / 4.0 {
                    return Err(SimError::invalid(
                        key("structural_mode.frequency_hz"),
                        format!(
                            "{f} Hz is too fast for {substeps} substeps of {h} s: use at most {} Hz or more substeps",
                            0.125 / h
                        ),
                    ));
                }
                let zeta = in_range(&key("structural_mode.damping"), m.damping, 0.0, 1.0)?;
                let frac = m.payload_fraction;
                if !(frac.is_finite() && frac > 0.0 && frac < 1.0) {
                    return Err(SimError::invalid(
                        key("structural_mode.payload_fraction"),
                        format!("{frac} is outside the accepted range (0, 1)"),
                    ));
                }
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
                    * positive(&key("current_loop.bandwidth_hz"), c.bandwidth_hz)?,
            ),
        };
        let motor = match &self.motor {
            None => None,
            Some(m) => Some([
                positive(&key("motor.torque_constant"), m.torque_constant)?,
                positive(&key("motor.resistance"), m.resistance)?,
                positive(&key("motor.supply_voltage"), m.supply_voltage)?,
            ]),
        };
        let follow_up =
            2.0 * std::f64::consts::PI * non_negative(&key("follow_up_hz"), self.follow_up_hz)?;
        if follow_up * ts > 0.5 {
            return Err(SimError::invalid(
                key("follow_up_hz"),
                "must be far below the control rate (2 pi f ts <= 0.5)",
            ));
        }
        let initial_angle = in_range(
            &key("initial_angle_deg"),
            self.initial_angle_deg,
            -180.0,
            180.0,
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
