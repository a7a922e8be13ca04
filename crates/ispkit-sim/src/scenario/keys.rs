//! What each numeric (and documentation) scenario key accepts, as data: a
//! table from key paths to the [`Range`] constants (or the rules) that the
//! validation itself checks with. The key reference (`ispkit scenario
//! keys`, `docs/scenario.md`) prints it; a test sets every key to values
//! inside and just outside its range and checks that the validation agrees.

use ispkit_core::Range;
use ispkit_core::{adaptive_law, controller, feedforward, filter, friction, mrac, observer, pi};

use crate::{carrier, converter, environment, plant, scenario, sensors};

/// What a key accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Accepted {
    /// A range the validation checks the value with.
    Range(Range),
    /// A rule in words: a range that depends on other keys, or a set that
    /// is not one interval.
    Rule(&'static str),
    /// A range, and a rule on other keys besides.
    RangeAnd(Range, &'static str),
    /// Every value of the key's type.
    Any,
}

impl std::fmt::Display for Accepted {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let range = |f: &mut std::fmt::Formatter<'_>, r: &Range| {
            if *r == Range::FINITE {
                f.write_str("any finite")
            } else {
                write!(f, "{r}")
            }
        };
        match self {
            Accepted::Range(r) => range(f, r),
            Accepted::Rule(rule) => f.write_str(rule),
            Accepted::RangeAnd(r, rule) => {
                range(f, r)?;
                write!(f, "; {rule}")
            }
            Accepted::Any => f.write_str("any"),
        }
    }
}

use Accepted::{Any, Range as R, RangeAnd, Rule};

/// The rule of a bound that infinity turns off.
const NO_BOUND: &str = "or inf: no bound";

/// Key paths (`*` stands for one path segment; the first match counts) and
/// what they accept.
pub const KEYS: &[(&str, Accepted)] = &[
    // [timing], [metric], [experiments]
    ("timing.ts", R(scenario::TS_RANGE)),
    (
        "timing.duration",
        RangeAnd(scenario::DURATION_RANGE, "1 to 1e10 periods of ts"),
    ),
    ("timing.substeps", R(scenario::SUBSTEPS_RANGE)),
    (
        "metric.settle",
        RangeAnd(scenario::SETTLE_RANGE, "before the end of the run"),
    ),
    (
        "metric.length",
        RangeAnd(
            ispkit_core::isolation::LENGTH_RANGE,
            "at least one period ts",
        ),
    ),
    ("experiments.count", Any),
    ("experiments.seed", Any),
    // the carrier's and the reference's rate profiles
    ("carrier.*.amplitude", R(carrier::SINE_FINITE_RANGE)),
    ("carrier.*.frequency_hz", R(carrier::FREQUENCY_HZ_RANGE)),
    ("carrier.*.phase_deg", R(carrier::SINE_FINITE_RANGE)),
    ("carrier.*.scale", R(carrier::SCALE_RANGE)),
    (
        "carrier.*.components.amplitude",
        R(carrier::SINE_FINITE_RANGE),
    ),
    (
        "carrier.*.components.frequency_hz",
        R(carrier::FREQUENCY_HZ_RANGE),
    ),
    (
        "carrier.*.components.phase_deg",
        R(carrier::SINE_FINITE_RANGE),
    ),
    ("reference.amplitude", R(carrier::SINE_FINITE_RANGE)),
    ("reference.frequency_hz", R(carrier::FREQUENCY_HZ_RANGE)),
    ("reference.phase_deg", R(carrier::SINE_FINITE_RANGE)),
    ("reference.scale", R(carrier::SCALE_RANGE)),
    (
        "reference.components.amplitude",
        R(carrier::SINE_FINITE_RANGE),
    ),
    (
        "reference.components.frequency_hz",
        R(carrier::FREQUENCY_HZ_RANGE),
    ),
    (
        "reference.components.phase_deg",
        R(carrier::SINE_FINITE_RANGE),
    ),
    ("elevation.*.angle_deg", R(carrier::ANGLE_DEG_RANGE)),
    (
        "elevation.*.mean_deg",
        RangeAnd(carrier::SINE_FINITE_RANGE, carrier::ELEVATION_RULE),
    ),
    (
        "elevation.*.amplitude_deg",
        RangeAnd(carrier::SINE_FINITE_RANGE, carrier::ELEVATION_RULE),
    ),
    ("elevation.*.frequency_hz", R(carrier::FREQUENCY_HZ_RANGE)),
    ("elevation.*.phase_deg", R(carrier::SINE_FINITE_RANGE)),
    // [environment]
    (
        "environment.gyro_bias_std",
        R(environment::GYRO_BIAS_STD_RANGE),
    ),
    (
        "environment.initial_angle_std",
        R(environment::INITIAL_ANGLE_STD_RANGE),
    ),
    ("environment.*", R(environment::RELATIVE_STD_RANGE)),
    // [plant]
    ("plant.inertia", R(plant::INERTIA_RANGE)),
    ("plant.ke", R(plant::KE_RANGE)),
    ("plant.cable_stiffness", R(plant::CABLE_STIFFNESS_RANGE)),
    ("plant.imbalance_torque", R(plant::IMBALANCE_TORQUE_RANGE)),
    (
        "plant.imbalance_phase_deg",
        R(plant::IMBALANCE_PHASE_DEG_RANGE),
    ),
    (
        "plant.follow_up_hz",
        RangeAnd(plant::FOLLOW_UP_HZ_RANGE, "2 pi f ts <= 0.5"),
    ),
    ("plant.initial_angle_deg", R(plant::INITIAL_ANGLE_DEG_RANGE)),
    (
        "plant.structural_mode.frequency_hz",
        RangeAnd(plant::MODE_FREQUENCY_HZ_RANGE, "below 0.125 substeps/ts"),
    ),
    (
        "plant.structural_mode.damping",
        R(plant::MODE_DAMPING_RANGE),
    ),
    (
        "plant.structural_mode.payload_fraction",
        R(plant::PAYLOAD_FRACTION_RANGE),
    ),
    (
        "plant.current_loop.bandwidth_hz",
        R(plant::CURRENT_LOOP_BANDWIDTH_HZ_RANGE),
    ),
    ("plant.motor.*", R(plant::MOTOR_RANGE)),
    (
        "plant.friction.bristles.stiffness",
        R(friction::STIFFNESS_RANGE),
    ),
    (
        "plant.friction.bristles.damping",
        R(friction::DAMPING_RANGE),
    ),
    // friction curves: the plant's truth and the compensator's model
    ("*.curve.bias_left", R(friction::BIAS_RANGE)),
    ("*.curve.bias_right", R(friction::BIAS_RANGE)),
    ("*.*.curve.bias_left", R(friction::BIAS_RANGE)),
    ("*.*.curve.bias_right", R(friction::BIAS_RANGE)),
    ("*.curve.*.coulomb", R(friction::COULOMB_RANGE)),
    ("*.curve.*.static", R(friction::STATIC_RANGE)),
    (
        "*.curve.*.stribeck_velocity",
        R(friction::STRIBECK_VELOCITY_RANGE),
    ),
    ("*.curve.*.exponent", R(friction::EXPONENT_RANGE)),
    ("*.curve.*.viscous", R(friction::VISCOUS_RANGE)),
    ("*.*.curve.*.coulomb", R(friction::COULOMB_RANGE)),
    ("*.*.curve.*.static", R(friction::STATIC_RANGE)),
    (
        "*.*.curve.*.stribeck_velocity",
        R(friction::STRIBECK_VELOCITY_RANGE),
    ),
    ("*.*.curve.*.exponent", R(friction::EXPONENT_RANGE)),
    ("*.*.curve.*.viscous", R(friction::VISCOUS_RANGE)),
    // [sensors]
    (
        "sensors.gyro.bandwidth_hz",
        R(sensors::GYRO_BANDWIDTH_HZ_RANGE),
    ),
    ("sensors.gyro.bias", R(sensors::GYRO_BIAS_RANGE)),
    ("sensors.gyro.noise_density", R(sensors::GYRO_NOISE_RANGE)),
    ("sensors.gyro.bias_walk", R(sensors::GYRO_NOISE_RANGE)),
    ("sensors.gyro.quantization", R(sensors::GYRO_NOISE_RANGE)),
    ("sensors.*.part_class", Rule(sensors::DOCUMENTATION_RULE)),
    ("sensors.*.source", Rule(sensors::DOCUMENTATION_RULE)),
    ("sensors.*.bits", Rule(sensors::RESOLVER_BITS_RULE)),
    ("sensors.*.noise_deg", R(sensors::RESOLVER_NOISE_DEG_RANGE)),
    (
        "sensors.*.offset_deg",
        R(sensors::RESOLVER_OFFSET_DEG_RANGE),
    ),
    (
        "sensors.*.converter.speed_ratio",
        R(converter::SPEED_RATIO_RANGE),
    ),
    ("sensors.*.converter.bits", R(converter::BITS_RANGE)),
    (
        "sensors.*.converter.bandwidth_hz",
        R(converter::BANDWIDTH_HZ_RANGE),
    ),
    ("sensors.*.converter.damping", R(converter::DAMPING_RANGE)),
    (
        "sensors.*.converter.velocity_lsb",
        R(converter::VELOCITY_LSB_RANGE),
    ),
    ("sensors.*.converter.max_rate", R(converter::MAX_RATE_RANGE)),
    (
        "sensors.*.converter.noise_lsb",
        R(converter::NOISE_LSB_RANGE),
    ),
    (
        "sensors.*.converter.update_hz",
        RangeAnd(converter::UPDATE_HZ_RANGE, "enough steps for the loop"),
    ),
    (
        "sensors.*.bandwidth_hz",
        RangeAnd(sensors::RATE_BANDWIDTH_HZ_RANGE, "a stable loop at ts"),
    ),
    ("sensors.*.damping", R(sensors::RATE_DAMPING_RANGE)),
    ("sensors.*.cutoff_hz", Rule(sensors::RATE_CUTOFF_HZ_RULE)),
    // [controller]
    ("controller.u_ref", R(controller::U_REF_RANGE)),
    ("controller.mrac_divider", R(controller::MRAC_DIVIDER_RANGE)),
    ("controller.pi.kp", R(pi::KP_RANGE)),
    ("controller.pi.ki", R(pi::KI_RANGE)),
    (
        "controller.pi.v_min",
        RangeAnd(Range::FINITE, "below v_max"),
    ),
    (
        "controller.pi.v_max",
        RangeAnd(Range::FINITE, pi::V_MAX_RULE),
    ),
    (
        "controller.pi.anti_windup.back_calculation.tracking_time",
        RangeAnd(pi::TRACKING_TIME_RANGE, pi::TRACKING_TIME_RULE),
    ),
    ("controller.notch.center_hz", Rule(filter::CENTER_HZ_RULE)),
    (
        "controller.notch.width_hz",
        RangeAnd(filter::WIDTH_HZ_RANGE, filter::WIDTH_HZ_RULE),
    ),
    ("controller.notch.depth_db", R(filter::DEPTH_DB_RANGE)),
    ("controller.nffcs.gamma", R(feedforward::GAMMA_RANGE)),
    ("controller.nffcs.ke", R(feedforward::KE_RANGE)),
    ("controller.mrac.b0", RangeAnd(Range::FINITE, mrac::B0_RULE)),
    (
        "controller.mrac.u_bound",
        RangeAnd(mrac::U_BOUND_RANGE, NO_BOUND),
    ),
    ("controller.law.*.lambda", R(adaptive_law::LAMBDA_RANGE)),
    (
        "controller.law.projection.rho0",
        R(adaptive_law::RHO0_RANGE),
    ),
    ("controller.law.rls.p0", R(adaptive_law::P0_RANGE)),
    ("controller.law.*.s0_init", Rule(adaptive_law::S0_INIT_RULE)),
    (
        "controller.law.*.safeguards.p_max",
        RangeAnd(adaptive_law::P_MAX_RANGE, NO_BOUND),
    ),
    (
        "controller.law.*.safeguards.rho_min",
        R(adaptive_law::RHO_MIN_RANGE),
    ),
    (
        "controller.law.*.safeguards.dead_zone",
        R(adaptive_law::DEAD_ZONE_RANGE),
    ),
    (
        "controller.observer.min_denominator",
        R(observer::MIN_DENOMINATOR_RANGE),
    ),
    (
        "controller.observer.output_bound",
        R(observer::OUTPUT_BOUND_RANGE),
    ),
    (
        "controller.supervisor.error_threshold",
        R(ispkit_core::supervisor::ERROR_THRESHOLD_RANGE),
    ),
    (
        "controller.supervisor.*",
        Rule(ispkit_core::supervisor::TIME_RULE),
    ),
    // smoothing filters (NFFCS, observer)
    ("controller.*.*.alpha", R(filter::ALPHA_RANGE)),
    ("controller.*.*.cutoff_hz", R(filter::CUTOFF_HZ_RANGE)),
    (
        "controller.*.*.time_constant",
        R(filter::TIME_CONSTANT_RANGE),
    ),
];

/// Whether `path` matches `pattern` (`*`: any one segment).
fn matches(pattern: &str, path: &str) -> bool {
    let (mut p, mut k) = (pattern.split('.'), path.split('.'));
    loop {
        match (p.next(), k.next()) {
            (None, None) => return true,
            (Some(a), Some(b)) if a == "*" || a == b => {}
            _ => return false,
        }
    }
}

/// What the key at `path` accepts, or `None` for a key the table does not
/// hold (not a number, or a variant selector).
pub fn accepted(path: &str) -> Option<Accepted> {
    KEYS.iter()
        .find(|(pattern, _)| matches(pattern, path))
        .map(|(_, a)| *a)
}

#[cfg(test)]
mod tests {
    use std::path::Path;

    use super::*;
    use crate::SimError;
    use crate::experiment::Experiment;
    use crate::scenario::Scenario;

    /// A scenario with every optional table set and the variants the default
    /// does not use (LuGre, RLS with safeguards, notch, current loop, motor,
    /// structural mode, tracking-loop and filtered-difference rates, a
    /// converter on a resolver, the sensors' documentation, back-calculation,
    /// time-constant smoothing, a multisine, a tracking reference, sine
    /// elevations), so that every key's range is tried. Its values only need
    /// to be valid.
    const EVERY_TABLE: &str = r#"
[carrier.pitch]
kind = "multisine"
components = [{ amplitude = 1.0, frequency_hz = 0.5, phase_deg = 10.0 }]

[elevation]
ieg = { kind = "sine", mean_deg = 10.0, amplitude_deg = 5.0, frequency_hz = 0.1, phase_deg = 0.0 }

[metric]
length = 0.5

[plant]
current_loop = { bandwidth_hz = 2000.0 }
motor = { torque_constant = 0.339, resistance = 4.5, supply_voltage = 28.0 }
structural_mode = { frequency_hz = 180.0, damping = 0.02, payload_fraction = 0.6 }

[plant.friction]
kind = "lu_gre"
bristles = { stiffness = 3540.0, damping = 0.02 }

[plant.friction.curve]
pos_left = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
pos_right = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
neg_left = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }
neg_right = { coulomb = 0.04, static = 0.06, stribeck_velocity = 0.01, exponent = 2.0, viscous = 0.02 }

[sensors]
gyro = { bandwidth_hz = 150.0, part_class = "rate gyro", source = "data sheet" }
iag_resolver = { bits = 16, part_class = "resolver", source = "data sheet" }
ieg_resolver = { converter = { speed_ratio = 64, bits = 16 } }
iag_rate = { kind = "tracking_loop", bandwidth_hz = 50.0 }
oag_rate = { kind = "filtered_difference", cutoff_hz = 50.0 }

[controller]
mode = "mrac"

[controller.pi]
anti_windup = { back_calculation = { tracking_time = 0.1 } }

[controller.notch]
center_hz = 150.0
width_hz = 40.0
depth_db = 20.0

[controller.nffcs]
smoothing = { time_constant = 0.01 }

[controller.mrac]
b0 = 1.0
u_bound = 100.0

[controller.law.rls]
lambda = 0.95
p0 = 1000.0
s0_init = 0.0
safeguards = { pure = false, p_max = 1e6, rho_min = 1e-3 }

[controller.observer]
w1_filter = { cutoff_hz = 50.0 }
"#;

    /// The tables [`EVERY_TABLE`] leaves out: the projection law with its
    /// safeguards, smoothing by weight, a tracking reference.
    const OTHER_VARIANTS: &str = r#"
topology = "tracking"
reference = { kind = "sine", amplitude = 2.0, frequency_hz = 0.2, phase_deg = 0.0 }

[controller.law.projection]
lambda = 0.99
rho0 = 1.0
safeguards = { pure = false, p_max = 1e6, rho_min = 1e-3, dead_zone = 0.0 }

[controller.nffcs]
smoothing = { alpha = 0.2 }
"#;

    /// Every numeric leaf of `v` with its path.
    fn leaves(v: &toml::Value, path: &str, out: &mut Vec<(String, f64)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    leaves(v, &p, out);
                }
            }
            toml::Value::Float(f) => out.push((path.to_owned(), *f)),
            toml::Value::Integer(i) => out.push((path.to_owned(), *i as f64)),
            _ => {}
        }
    }

    /// Whether `e` is about the key `path` (a core block names its own
    /// field: `controller.nffcs.alpha` for `controller.nffcs.smoothing.alpha`).
    fn about(e: &SimError, path: &str) -> bool {
        matches!(e, SimError::Invalid { key, .. }
            if key.rsplit('.').next() == path.rsplit('.').next())
    }

    #[test]
    fn validation_accepts_each_range_and_refuses_just_outside_it() {
        let mut bases = vec![Scenario::default()];
        for (text, name) in [(EVERY_TABLE, "every.toml"), (OTHER_VARIANTS, "other.toml")] {
            bases.push(Scenario::from_toml(text, Path::new(name)).unwrap());
        }
        let (mut ranges, mut ends) = (0, 0);
        let mut wrong = Vec::new();
        for base in &bases {
            Experiment::new(base, Path::new(".")).unwrap();
            let mut keys = Vec::new();
            leaves(&toml::Value::try_from(base).unwrap(), "", &mut keys);
            for (path, value) in keys {
                let Some(accepted) = accepted(&path) else {
                    wrong.push(format!("{path} is not in the table of ranges"));
                    continue;
                };
                let range = match accepted {
                    R(r) | RangeAnd(r, _) => r,
                    Rule(_) | Any => continue,
                };
                ranges += 1;
                if !range.contains(value) {
                    wrong.push(format!("{path} = {value}: not in {range}"));
                }
                let verdict = |v: f64| {
                    base.with_value(&path, v)
                        .ok()
                        .map(|s| Experiment::new(&s, Path::new(".")).err())
                };
                // Just outside each finite end, and past an infinite one.
                let step = if range.integer { 1.0 } else { 0.0 };
                let mut outside = vec![f64::NAN, f64::NEG_INFINITY];
                if let R(_) = accepted {
                    // (A rule may take infinity: `u_bound = inf`, no bound.)
                    outside.push(f64::INFINITY);
                }
                if range.lo.is_finite() {
                    outside.push(match (range.lo_open, range.integer) {
                        (true, _) => range.lo,
                        (false, true) => range.lo - step,
                        (false, false) => range.lo.next_down(),
                    });
                    if range.lo_open && range.lo == 0.0 {
                        // A subnormal: an open 0 refuses it too.
                        outside.push(f64::MIN_POSITIVE / 4.0);
                    }
                }
                if range.hi.is_finite() {
                    outside.push(match (range.hi_open, range.integer) {
                        (true, _) => range.hi,
                        (false, true) => range.hi + step,
                        (false, false) => range.hi.next_up(),
                    });
                }
                if range.integer {
                    outside.push(value + 0.5);
                }
                for v in outside {
                    // `None`: the key's TOML type cannot hold `v` (an
                    // integer key a fraction or an infinity).
                    if let Some(result) = verdict(v) {
                        match result {
                            None => {
                                wrong.push(format!("{path} = {v} is accepted, outside {range}"))
                            }
                            Some(e) if !about(&e, &path) => {
                                wrong.push(format!("{path} = {v}: refused for another key: {e}"));
                            }
                            Some(_) => ends += 1,
                        }
                    }
                }
                // The closed ends themselves are accepted (or refused by a
                // rule on other keys, never by this range).
                if let R(_) = accepted {
                    for (v, open) in [(range.lo, range.lo_open), (range.hi, range.hi_open)] {
                        if open {
                            continue;
                        }
                        if let Some(Some(e)) = verdict(v)
                            && about(&e, &path)
                        {
                            wrong.push(format!("{path} = {v} is refused inside {range}: {e}"));
                        }
                    }
                }
            }
        }
        assert!(wrong.is_empty(), "{}", wrong.join("\n"));
        // Every range of the table was tried, at least once.
        assert!(ranges > 150, "{ranges} ranges");
        assert!(ends > 400, "{ends} refusals");
    }

    #[test]
    fn patterns_match_whole_segments() {
        assert!(matches("carrier.*.amplitude", "carrier.yaw.amplitude"));
        assert!(!matches(
            "carrier.*.amplitude",
            "carrier.yaw.components.amplitude"
        ));
        assert!(!matches("plant.ke", "plant.ke.x"));
        assert_eq!(accepted("controller.pi.kp"), Some(R(Range::NON_NEGATIVE)));
        assert_eq!(
            accepted("plant.friction.curve.neg_left.exponent"),
            Some(R(Range::closed(0.1, 10.0)))
        );
        assert_eq!(
            accepted("compensator.curve.pos_right.stribeck_velocity"),
            Some(R(Range::POSITIVE))
        );
        assert_eq!(
            accepted("controller.observer.w2a_filter.alpha"),
            Some(R(Range::UNIT))
        );
        assert_eq!(accepted("name"), None);
        assert_eq!(
            accepted("controller.law.projection.lambda").map(|a| a.to_string()),
            Some("(0, 1]".to_owned())
        );
    }
}
