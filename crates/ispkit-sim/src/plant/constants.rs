//! The constants of the plant derived per lane from its environment draw
//! ([`PlantScales`](super::PlantScales)), as the integrator uses them.

use ispkit_core::friction::HalfPlane;

use super::{Friction, PlantConfig, PlantScales, SUB_MOVEMENTS};

/// The plant of `L` experiments, each under its own environment
/// ([`PlantScales`]), as the integrator uses it: torques divided by the shaft
/// inertia (rad/s^2), one lane per experiment. Built once per run (again
/// only when a scale drifts).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantLaneConstants<const L: usize> {
    /// Per sub-movement (tables in `SUB_MOVEMENTS` order) and lane: Coulomb level.
    pub(super) coulomb: [[f64; L]; 4],
    /// `Ts - Tc`.
    pub(super) drop: [[f64; L]; 4],
    /// The Stribeck exponent in base 2: `2^(shape q)` with `q = w^2`
    /// (`shape = -log2(e) / ws^2`) for exponent 2, else `q = (|w| / ws)^delta`
    /// (`shape = -log2(e)`).
    pub(super) shape: [[f64; L]; 4],
    /// `1 / ws`, s/rad (exponents other than 2).
    pub(super) inv_ws: [[f64; L]; 4],
    /// `delta`.
    pub(super) exponent: [[f64; L]; 4],
    /// Viscous coefficient, 1/s.
    pub(super) viscous: [[f64; L]; 4],
    /// Per half-plane (left, right): bias.
    pub(super) bias: [[f64; L]; 2],
    /// Shaft inertia, kg m^2 (LuGre's `g` in N m).
    pub(super) inertia: [f64; L],
    /// `1 / shaft inertia`, 1/(kg m^2).
    pub(super) inv_shaft: [f64; L],
    /// Motor and amplifier gain `Ke` under the environment, N m/V.
    pub(super) ke: [f64; L],
    /// `Ke / J`: acceleration per volt of the ideal motor.
    pub(super) drive_per_volt: [f64; L],
    pub(super) cable: [f64; L],
    pub(super) imbalance: [f64; L],
    pub(super) sigma0: [f64; L],
    pub(super) sigma1: [f64; L],
    /// `Jm / Jl`.
    pub(super) payload_ratio: [f64; L],
    pub(super) stiffness: [f64; L],
    pub(super) damping: [f64; L],
}

impl PlantConfig {
    /// The constants of `L` lanes under their environments `scales`.
    pub fn lane_constants<const L: usize>(
        &self,
        scales: &[PlantScales; L],
    ) -> PlantLaneConstants<L> {
        let z = [0.0; L];
        let mut c = PlantLaneConstants {
            coulomb: [z; 4],
            drop: [z; 4],
            shape: [z; 4],
            inv_ws: [z; 4],
            exponent: [z; 4],
            viscous: [z; 4],
            bias: [z; 2],
            inertia: z,
            inv_shaft: z,
            ke: z,
            drive_per_volt: z,
            cable: z,
            imbalance: z,
            sigma0: z,
            sigma1: z,
            payload_ratio: z,
            stiffness: z,
            damping: z,
        };
        for (l, s) in scales.iter().enumerate() {
            self.set_lane_constants(&mut c, l, s);
        }
        c
    }

    /// Sets lane `l` of `c` to the plant under `s` (nothing past the end).
    pub fn set_lane_constants<const L: usize>(
        &self,
        c: &mut PlantLaneConstants<L>,
        l: usize,
        s: &PlantScales,
    ) {
        if l >= L {
            return;
        }
        // Shaft inertia: all of J for a rigid gimbal, Jm with a structural mode.
        let (inv_j, payload_ratio, stiffness, damping) = match self.two_mass {
            None => (1.0 / (self.inertia * s.inertia), 0.0, 0.0, 0.0),
            Some([inv_jm, inv_jl, k, d]) => {
                let inv = inv_jm / s.inertia;
                (inv, inv_jl / inv_jm, k * inv, d * inv)
            }
        };
        let (curve, (sigma0, sigma1)) = match &self.friction {
            Friction::Static(c) => (c, (0.0, 0.0)),
            Friction::LuGre(c, b) => (c, (b.stiffness(), b.damping())),
        };
        for (i, sub) in SUB_MOVEMENTS.iter().enumerate() {
            let k = curve.stribeck(*sub);
            let square = k.exponent().to_bits() == 2.0f64.to_bits();
            let inv_ws = 1.0 / k.stribeck_velocity();
            c.coulomb[i][l] = s.friction * k.coulomb() * inv_j;
            c.drop[i][l] = s.friction * (k.static_friction() - k.coulomb()) * inv_j;
            c.shape[i][l] = if square {
                -(inv_ws * inv_ws) * std::f64::consts::LOG2_E
            } else {
                -std::f64::consts::LOG2_E
            };
            c.inv_ws[i][l] = inv_ws;
            c.exponent[i][l] = k.exponent();
            c.viscous[i][l] = s.viscous * k.viscous() * inv_j;
        }
        for (i, half) in [HalfPlane::Left, HalfPlane::Right].iter().enumerate() {
            c.bias[i][l] = s.friction * curve.bias(*half) * inv_j;
        }
        c.inertia[l] = 1.0 / inv_j;
        c.inv_shaft[l] = inv_j;
        c.ke[l] = self.ke * s.ke;
        c.drive_per_volt[l] = self.ke * s.ke * inv_j;
        c.cable[l] = self.cable * inv_j;
        c.imbalance[l] = self.imbalance * inv_j;
        c.sigma0[l] = sigma0 * inv_j;
        c.sigma1[l] = sigma1 * inv_j;
        c.payload_ratio[l] = payload_ratio;
        c.stiffness[l] = stiffness;
        c.damping[l] = damping;
    }
}
