//! The inner azimuth gimbal (IAG) on its carrier: the plant the paper's
//! controllers are tested on.
//!
//! # Dynamics (SI units)
//!
//! The gimbal shaft (motor rotor, bearings, resolver) turns at the inertial
//! rate `wm`; the payload carrying the rate gyro at `wl`. Relative to the
//! inner elevation gimbal the shaft turns at `w2 = wm - w_ez`, where
//!
//! ```text
//! w_ez = (wBx cos thA + wBy sin thA) sin(th_e + th_E) + (wBz + dthA/dt) cos(th_e + th_E)
//! ```
//!
//! is the azimuth component of the IEG's inertial rate, Eq. (17) without the
//! IAG's own rate (the z row of Eq. (16) before the last rotation). With a
//! structural mode (two-mass model, shaft twist `d`):
//!
//! ```text
//! Jm dwm/dt = Tm - Tf(w2, th2) - Tpos(th2) - k d - c (wm - wl)
//! Jl dwl/dt = k d + c (wm - wl)
//! dd/dt     = wm - wl,      dth2/dt = w2,      dthA/dt = kf th2  (OAG follow-up)
//! ```
//!
//! and without it a rigid body (`wl = wm`, `J = Jm + Jl`). `Tpos = kc th2 +
//! Timb sin(th2 + phi)` is the cable restraint and mass imbalance. Gyroscopic
//! cross-coupling between the gimbals is neglected (rates of a few deg/s).
//!
//! The torque motor: `Tm = Kt i`. The amplifier commands `i_c = (Ke / Kt) v`
//! (so that `Tm = Ke v` at DC, the paper's equivalent gain `K_e`), limited by
//! the supply voltage against the back-EMF: `|R i + Kb wm| <= V_s`. The current
//! loop is first order, `di/dt = wc (i_c - i)`.
//!
//! # Integration
//!
//! The control voltage is held over the period (ZOH). Each period is split in
//! `substeps` steps of `h`; in each, the stiff parts are advanced exactly for
//! their held inputs — the current (exponential, and its average over the step
//! drives the mechanics) and the LuGre bristle state (exact exponential,
//! [`ispkit_core::friction::LuGreConfig::z_step`]) — and the mechanical states
//! by classic RK4, the carrier rate evaluated at every stage time. With
//! static friction, an ideal motor and a rigid body this is exactly the CB-1
//! scheme.
//!
//! # Lanes
//!
//! The integrator advances `L` plants in lock-step ([`PlantConfig::step_lanes`]),
//! one lane per experiment, each with its own environment
//! ([`PlantLaneConstants`]), voltage and carrier rates: a campaign, or a
//! population of simulations for identification. States are kept as
//! structure of arrays ([`PlantLanes`]); each RK4 stage is one loop over the
//! lanes whose body is a function of its lane alone, without branches (the
//! sub-movement is chosen by selects) or calls (the Stribeck exponential is
//! [`ispkit_core::math::exp2_decay`]), so the compiler vectorizes it.
//! A single run ([`PlantConfig::step_period`]) is one lane of the same code,
//! and a lane's result is bitwise independent of the other lanes and of `L`.
//! The terms that need `sin` or `powf` (imbalance, a tilted azimuth axis,
//! Stribeck exponents other than 2), or that vanish for most platforms
//! (cable, follow-up), are compiled in only where a platform has them.

use ispkit_core::friction::{
    ImprovedStribeckConfig, ImprovedStribeckParams, LuGreConfig, LuGreParams, StribeckParams,
    SubMovement,
};
use serde::{Deserialize, Serialize};

/// How the true friction behaves near zero velocity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum FrictionTruthParams {
    /// The static improved Stribeck curve with a bare sign function (CB-1). Not
    /// a faithful plant near zero velocity: stick-slip is not represented.
    Static {
        /// The curve (four sub-movements and half-plane biases), SI.
        curve: ImprovedStribeckParams,
    },
    /// LuGre: dynamic, with presliding; its steady state is `curve`.
    LuGre {
        /// The steady-state curve, SI.
        curve: ImprovedStribeckParams,
        /// Bristle stiffness and damping.
        bristles: LuGreParams,
    },
}

impl Default for FrictionTruthParams {
    fn default() -> Self {
        FrictionTruthParams::Static {
            curve: ImprovedStribeckParams::uniform(StribeckParams::default()),
        }
    }
}

impl FrictionTruthParams {
    /// The steady-state curve.
    pub fn curve(&self) -> &ImprovedStribeckParams {
        match self {
            FrictionTruthParams::Static { curve } | FrictionTruthParams::LuGre { curve, .. } => {
                curve
            }
        }
    }
}

/// First-order current loop of the amplifier.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct CurrentLoopParams {
    /// Closed-loop bandwidth, Hz (typically 1-3 kHz).
    pub bandwidth_hz: f64,
}

/// Motor electrical constants, for the back-EMF voltage limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Torque constant `Kt`, N m/A (equals the back-EMF constant in V s/rad, SI).
    pub torque_constant: f64,
    /// Armature resistance, ohm.
    pub resistance: f64,
    /// Supply voltage of the current amplifier's output stage, V.
    pub supply_voltage: f64,
}

/// The first structural mode, as a two-mass model between shaft and payload.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields)]
pub struct StructuralModeParams {
    /// Resonance frequency of the locked-shaft-free mode, Hz (50-300 Hz).
    pub frequency_hz: f64,
    /// Damping ratio of the mode (0.01-0.05).
    pub damping: f64,
    /// Fraction of the inertia on the payload side, in (0, 1).
    pub payload_fraction: f64,
}

/// Settings of the plant, SI units.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct PlantParams {
    /// Moment of inertia about the azimuth axis, kg m^2 (all of the IAG).
    pub inertia: f64,
    /// Equivalent gain of amplifier and motor `K_e`: torque per volt at DC, N m/V.
    pub ke: f64,
    /// The current loop; absent: ideal (torque follows the command at once).
    pub current_loop: Option<CurrentLoopParams>,
    /// Motor constants for the back-EMF limit; absent: no voltage limit.
    pub motor: Option<MotorParams>,
    /// The true friction.
    pub friction: FrictionTruthParams,
    /// Cable restraint, N m/rad (torque `-kc th2`).
    pub cable_stiffness: f64,
    /// Mass-imbalance torque amplitude, N m (torque `-Timb sin(th2 + phase)`).
    pub imbalance_torque: f64,
    /// Phase of the imbalance torque, deg.
    pub imbalance_phase_deg: f64,
    /// The structural mode; absent: a rigid gimbal.
    pub structural_mode: Option<StructuralModeParams>,
    /// Bandwidth of the OAG's follow-up loop that keeps the IAG centred, Hz
    /// (`dthA/dt = 2 pi f th2`); 0: the OAG stays still.
    pub follow_up_hz: f64,
    /// IAG angle relative to the IEG at `t = 0`, deg.
    pub initial_angle_deg: f64,
}

impl Default for PlantParams {
    /// The CB-1 plant.
    fn default() -> Self {
        PlantParams {
            inertia: 0.05,
            ke: 0.6,
            current_loop: None,
            motor: None,
            friction: FrictionTruthParams::default(),
            cable_stiffness: 0.0,
            imbalance_torque: 0.0,
            imbalance_phase_deg: 0.0,
            structural_mode: None,
            follow_up_hz: 0.0,
            initial_angle_deg: 0.0,
        }
    }
}

/// Friction as the integrator evaluates it.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Friction {
    Static(ImprovedStribeckConfig),
    LuGre(ImprovedStribeckConfig, LuGreConfig),
}

/// Validated plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantConfig {
    ts: f64,
    substeps: u32,
    h: f64,
    inertia: f64,
    ke: f64,
    friction: Friction,
    cable: f64,
    imbalance: f64,
    imbalance_phase: f64,
    /// `(1 / Jm, 1 / Jl, k, c)` of the two-mass model.
    two_mass: Option<[f64; 4]>,
    /// Current-loop bandwidth `wc`, rad/s.
    current_bw: Option<f64>,
    /// `(Kt, R, Vs)`.
    motor: Option<[f64; 3]>,
    follow_up: f64,
    initial_angle: f64,
    /// `exp(-wc h)` and `(1 - exp(-wc h)) / (wc h)` of the current loop over a substep.
    current_decay: [f64; 2],
    /// The four sub-movements share one curve and one bias: no choice to make.
    uniform_curve: bool,
    /// Some sub-movement's exponent is not 2 (evaluated by `powf`).
    power_law: bool,
}

/// Per-experiment multipliers of the plant's nominal values (the environment draw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantScales {
    /// Coulomb and static friction levels (and half-plane biases).
    pub friction: f64,
    /// Viscous friction.
    pub viscous: f64,
    /// Motor/amplifier gain `K_e`.
    pub ke: f64,
    /// Inertia.
    pub inertia: f64,
}

mod constants;
mod step;
#[cfg(test)]
mod tests;
mod validation;

pub use constants::PlantLaneConstants;
pub use validation::{
    CABLE_STIFFNESS_RANGE, CURRENT_LOOP_BANDWIDTH_HZ_RANGE, FOLLOW_UP_HZ_RANGE,
    IMBALANCE_PHASE_DEG_RANGE, IMBALANCE_TORQUE_RANGE, INERTIA_RANGE, INITIAL_ANGLE_DEG_RANGE,
    KE_RANGE, MODE_DAMPING_RANGE, MODE_FREQUENCY_HZ_RANGE, MOTOR_RANGE, PAYLOAD_FRACTION_RANGE,
};

/// What the sensors that run inside the integration see of one substep,
/// every lane, handed over once the substep is integrated: the gyro the
/// payload rate at its start (held over it), a resolver's converter its
/// angles at its start and end.
#[derive(Debug, Clone, Copy)]
pub struct Substep<'a, const L: usize> {
    /// Payload inertial rate `wl` at the substep's start, rad/s.
    pub w_payload: &'a [f64; L],
    /// IAG angle `th2` at the substep's start and end, rad.
    pub theta: [&'a [f64; L]; 2],
    /// OAG angle `thA` at the substep's start and end, rad.
    pub theta_oag: [&'a [f64; L]; 2],
}

impl PlantScales {
    /// The nominal plant.
    pub const NOMINAL: PlantScales = PlantScales {
        friction: 1.0,
        viscous: 1.0,
        ke: 1.0,
        inertia: 1.0,
    };
}

/// The sub-movements in the order of the integrator's tables: direction
/// (negative = 2) plus half-plane (right = 1).
const SUB_MOVEMENTS: [SubMovement; 4] = [
    SubMovement::PosLeft,
    SubMovement::PosRight,
    SubMovement::NegLeft,
    SubMovement::NegRight,
];

/// The continuous state of the plant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct PlantState {
    /// IAG (shaft) angle relative to the IEG `th2`, rad.
    pub theta: f64,
    /// Shaft inertial azimuth rate `wm`, rad/s.
    pub w_shaft: f64,
    /// Payload inertial azimuth rate `wl` (what the gyro sees), rad/s.
    pub w_payload: f64,
    /// Shaft twist `d`, rad (0 for a rigid gimbal).
    pub twist: f64,
    /// Motor current, A (torque / Kt; with an ideal motor, torque / Ke per volt).
    pub current: f64,
    /// LuGre bristle deflection, rad.
    pub bristle: f64,
    /// OAG angle relative to the carrier `thA`, rad.
    pub theta_oag: f64,
    /// Time, s.
    pub time: f64,
}

/// The states of `L` plants advanced in lock-step, one lane per experiment
/// (structure of arrays: each field holds lane `l` at `[l]`); units as
/// [`PlantState`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantLanes<const L: usize> {
    /// `th2`, rad.
    pub theta: [f64; L],
    /// `wm`, rad/s.
    pub w_shaft: [f64; L],
    /// `wl`, rad/s.
    pub w_payload: [f64; L],
    /// Shaft twist, rad.
    pub twist: [f64; L],
    /// Motor current, A.
    pub current: [f64; L],
    /// LuGre bristle deflection, rad.
    pub bristle: [f64; L],
    /// `thA`, rad.
    pub theta_oag: [f64; L],
    /// Time, s (common to all lanes).
    pub time: f64,
}

impl<const L: usize> PlantLanes<L> {
    /// Every lane in `state` (its time for all).
    pub fn splat(state: &PlantState) -> Self {
        PlantLanes {
            theta: [state.theta; L],
            w_shaft: [state.w_shaft; L],
            w_payload: [state.w_payload; L],
            twist: [state.twist; L],
            current: [state.current; L],
            bristle: [state.bristle; L],
            theta_oag: [state.theta_oag; L],
            time: state.time,
        }
    }

    /// Lane `l` (zeros past the end).
    pub fn lane(&self, l: usize) -> PlantState {
        let at = |a: &[f64; L]| a.get(l).copied().unwrap_or(0.0);
        PlantState {
            theta: at(&self.theta),
            w_shaft: at(&self.w_shaft),
            w_payload: at(&self.w_payload),
            twist: at(&self.twist),
            current: at(&self.current),
            bristle: at(&self.bristle),
            theta_oag: at(&self.theta_oag),
            time: self.time,
        }
    }

    /// Sets lane `l` to `state` (the time is common and left unchanged;
    /// nothing past the end).
    pub fn set_lane(&mut self, l: usize, state: &PlantState) {
        let put = |a: &mut [f64; L], v: f64| {
            if let Some(x) = a.get_mut(l) {
                *x = v;
            }
        };
        put(&mut self.theta, state.theta);
        put(&mut self.w_shaft, state.w_shaft);
        put(&mut self.w_payload, state.w_payload);
        put(&mut self.twist, state.twist);
        put(&mut self.current, state.current);
        put(&mut self.bristle, state.bristle);
        put(&mut self.theta_oag, state.theta_oag);
    }
}

/// What drives the plant over one control period, besides the held voltage.
#[derive(Debug, Clone, Copy)]
pub struct PeriodInputs<'a> {
    /// Carrier rates `[wBx, wBy, wBz]` at the `2 substeps + 1` stage times,
    /// rad/s (`wBz` is the azimuth turbulence `w` of the paper).
    pub carrier: &'a [[f64; 3]],
    /// Whether the x and y carrier rates are all zero (skips their terms).
    pub azimuth_only: bool,
    /// `sin(th_e + th_E)` over the period (elevation angles are slow).
    pub sin_elevation: f64,
    /// `cos(th_e + th_E)`.
    pub cos_elevation: f64,
    /// The environment's multipliers, at this period.
    pub scales: PlantScales,
}

/// What drives `L` plants over one control period, besides the held
/// voltages: the carrier rates of each lane at the `2 substeps + 1` stage
/// times, `[stage][lane]`, rad/s (a missing stage counts as 0).
#[derive(Debug, Clone, Copy)]
pub struct LaneInputs<'a, const L: usize> {
    /// `wBz`, the azimuth turbulence `w`.
    pub yaw: &'a [[f64; L]],
    /// `wBx`; unused when `azimuth_only`.
    pub roll: &'a [[f64; L]],
    /// `wBy`; unused when `azimuth_only`.
    pub pitch: &'a [[f64; L]],
    /// Whether the x and y carrier rates are all zero (skips their terms).
    pub azimuth_only: bool,
    /// `sin(th_e + th_E)` over the period, common to the lanes.
    pub sin_elevation: f64,
    /// `cos(th_e + th_E)`.
    pub cos_elevation: f64,
}

impl PlantConfig {
    /// Control period, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Integration substeps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// Number of carrier-rate samples a period needs (`2 substeps + 1`).
    pub fn stage_count(&self) -> usize {
        2 * self.substeps as usize + 1
    }

    /// Equivalent gain `K_e`, N m/V.
    pub fn ke(&self) -> f64 {
        self.ke
    }

    /// The state at rest at `t = 0`.
    pub fn initial_state(&self) -> PlantState {
        PlantState {
            theta: self.initial_angle,
            ..PlantState::default()
        }
    }
}
