//! The environment of one experiment, and the seeds and random streams of a
//! campaign.
//!
//! The paper repeats each experiment ten times (Tables II-III); the runs
//! differ in what the laboratory does not hold fixed: the friction level
//! (lubricant temperature, wear), the motor and amplifier constant, the
//! payload's inertia, the gyro's bias, the instant in the turbulence period
//! at which the run starts, and the slow drift of the friction within a run.
//! This "environmental change" is what the MRAC exists to absorb. Each
//! experiment draws its own [`EnvironmentDraw`] from [`EnvironmentParams`],
//! seeded, so that the same seed gives the same run on any machine and thread
//! count.
//!
//! # Distributions
//!
//! Multiplicative factors (friction, viscous, motor constant, inertia, gyro
//! scale, turbulence amplitude) are **lognormal** with mean exactly 1 and
//! relative standard deviation exactly the configured `*_std`:
//! `ln X ~ N(-s²/2, s²)`, `s² = ln(1 + std²)`. A lognormal is positive by
//! construction, so no truncation is needed, and truncation would bias the
//! mean and shrink the spread by an amount that depends on the std; physical
//! scale factors are also naturally multiplicative (a 10 % softer and a 10 %
//! harder environment are not symmetric about 1 on a linear scale). Additive
//! quantities (gyro bias, friction drift rate, initial gimbal angle) are
//! normal with mean 0; the turbulence phase is uniform in `[0, 2π)`.
//!
//! # Seeds and streams
//!
//! [`experiment_seed`] derives the seed of experiment `i` from a campaign's
//! base seed; [`Streams`] derives from one experiment seed a separate ChaCha8
//! stream for each consumer (environment, gyro noise, each resolver, ...), so
//! that adding noise to one sensor never changes another's draws. Both
//! derivations are fixed formulas (SplitMix64, ChaCha8 stream numbers) that do
//! not depend on library versions.

use std::f64::consts::TAU;

use rand::{Rng, RngExt as _};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::carrier::Carrier;
use ispkit_core::Range;

use crate::error::{SimError, check};

fn key(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

/// The lower limit of the friction drift factor `1 + drift · t`.
pub const MIN_DRIFT_FACTOR: f64 = 0.05;

/// How much each experiment's environment varies. Every default is 0/false:
/// the nominal plant exactly.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct EnvironmentParams {
    /// Relative std of the factor on every Coulomb and static (breakaway)
    /// friction level, dimensionless (0 to 1; e.g. 0.1).
    pub friction_scale_std: f64,
    /// Relative std of the factor on the viscous friction coefficient,
    /// dimensionless (0 to 1).
    pub viscous_scale_std: f64,
    /// Relative std of the factor on the motor/amplifier constant `Ke`,
    /// dimensionless (0 to 1).
    pub ke_scale_std: f64,
    /// Relative std of the factor on the gimbal's inertia, dimensionless (0 to 1).
    pub inertia_scale_std: f64,
    /// Std of the relative drift rate of the friction level within a run, 1/s
    /// (0 to 1; e.g. 0.002 for 2 % over 10 s of warming up). See
    /// [`EnvironmentDraw::friction_scale_at`].
    pub friction_drift_std: f64,
    /// Std of the gyro's constant bias, deg/s (0 or greater).
    pub gyro_bias_std: f64,
    /// Relative std of the gyro's scale factor, dimensionless (0 to 1; a
    /// MEMS gyro's scale factor error is about 0.001 to 0.01).
    pub gyro_scale_std: f64,
    /// Relative std of the factor on the carrier turbulence amplitude (the
    /// turntable's amplitude accuracy), dimensionless (0 to 1).
    pub turbulence_amplitude_std: f64,
    /// Std of the inner gimbal's angle relative to the carrier at the start of
    /// the run, deg (0 to 45). The plant's friction depends on the half-plane
    /// of this angle (Section II.A), so where a run starts matters.
    pub initial_angle_std: f64,
    /// Start each run at a uniformly random phase of the turbulence, in `[0, 2π)`.
    pub random_turbulence_phase: bool,
}

impl Default for EnvironmentParams {
    /// No variation: every experiment runs the nominal plant.
    fn default() -> Self {
        EnvironmentParams {
            friction_scale_std: 0.0,
            viscous_scale_std: 0.0,
            ke_scale_std: 0.0,
            inertia_scale_std: 0.0,
            friction_drift_std: 0.0,
            gyro_bias_std: 0.0,
            gyro_scale_std: 0.0,
            turbulence_amplitude_std: 0.0,
            initial_angle_std: 0.0,
            random_turbulence_phase: false,
        }
    }
}

/// Lognormal factor with mean 1 and relative std `rel_std`, from a standard normal `z`.
fn lognormal_factor(rel_std: f64, z: f64) -> f64 {
    if rel_std == 0.0 {
        return 1.0;
    }
    let s2 = (rel_std * rel_std).ln_1p();
    (-0.5 * s2 + s2.sqrt() * z).exp()
}

/// A std as `draw` uses it: invalid values (negative, non-finite) count as 0.
fn sane(std: f64) -> f64 {
    if std.is_finite() && std > 0.0 {
        std
    } else {
        0.0
    }
}

/// Accepted relative stds (`friction_scale_std`, `viscous_scale_std`,
/// `ke_scale_std`, `inertia_scale_std`, `friction_drift_std`,
/// `gyro_scale_std`, `turbulence_amplitude_std`).
pub const RELATIVE_STD_RANGE: Range = Range::closed(0.0, 1.0);
/// Accepted `gyro_bias_std`, deg/s.
pub const GYRO_BIAS_STD_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted `initial_angle_std`, deg.
pub const INITIAL_ANGLE_STD_RANGE: Range = Range::closed(0.0, 45.0);

impl EnvironmentParams {
    /// Checks every std; `key_prefix` is the scenario path (for example
    /// `environment`).
    pub fn validate(&self, key_prefix: &str) -> Result<(), SimError> {
        for (field, value) in [
            ("friction_scale_std", self.friction_scale_std),
            ("viscous_scale_std", self.viscous_scale_std),
            ("ke_scale_std", self.ke_scale_std),
            ("inertia_scale_std", self.inertia_scale_std),
            ("friction_drift_std", self.friction_drift_std),
            ("gyro_scale_std", self.gyro_scale_std),
            ("turbulence_amplitude_std", self.turbulence_amplitude_std),
        ] {
            check(&key(key_prefix, field), value, RELATIVE_STD_RANGE)?;
        }
        check(
            &key(key_prefix, "gyro_bias_std"),
            self.gyro_bias_std,
            GYRO_BIAS_STD_RANGE,
        )?;
        check(
            &key(key_prefix, "initial_angle_std"),
            self.initial_angle_std,
            INITIAL_ANGLE_STD_RANGE,
        )?;
        Ok(())
    }

    /// Draws one experiment's environment.
    ///
    /// Always consumes the same random numbers in the same order, whatever the
    /// settings, so that changing one std never changes another quantity's
    /// draw: one standard normal each for friction, viscous, `Ke`, inertia,
    /// drift and gyro bias, one uniform for the phase, then one standard
    /// normal each for gyro scale, turbulence amplitude and initial angle (new
    /// quantities are only ever appended). A zero std gives exactly 1.0 for a
    /// factor and 0.0 for an additive quantity. Invalid stds (see
    /// [`EnvironmentParams::validate`]) are treated as 0.
    pub fn draw(&self, rng: &mut impl Rng) -> EnvironmentDraw {
        let mut normal = || -> f64 { rng.sample(StandardNormal) };
        let z_friction = normal();
        let z_viscous = normal();
        let z_ke = normal();
        let z_inertia = normal();
        let z_drift = normal();
        let z_bias = normal();
        let u_phase: f64 = rng.random();
        let mut normal = || -> f64 { rng.sample(StandardNormal) };
        let z_gyro_scale = normal();
        let z_turbulence = normal();
        let z_angle = normal();
        let additive = |std: f64, z: f64| if sane(std) == 0.0 { 0.0 } else { sane(std) * z };
        let turbulence_phase = if self.random_turbulence_phase {
            let p = u_phase * TAU;
            if p < TAU { p } else { 0.0 }
        } else {
            0.0
        };
        EnvironmentDraw {
            friction_scale: lognormal_factor(sane(self.friction_scale_std), z_friction),
            viscous_scale: lognormal_factor(sane(self.viscous_scale_std), z_viscous),
            ke_scale: lognormal_factor(sane(self.ke_scale_std), z_ke),
            inertia_scale: lognormal_factor(sane(self.inertia_scale_std), z_inertia),
            friction_drift: additive(self.friction_drift_std, z_drift),
            gyro_bias: additive(self.gyro_bias_std, z_bias),
            turbulence_phase,
            gyro_scale: lognormal_factor(sane(self.gyro_scale_std), z_gyro_scale),
            turbulence_scale: lognormal_factor(sane(self.turbulence_amplitude_std), z_turbulence),
            initial_angle: additive(self.initial_angle_std, z_angle),
        }
    }
}

/// One experiment's drawn environment, recorded with its results.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EnvironmentDraw {
    /// Factor on every Coulomb and static friction level at `t = 0`, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub friction_scale: f64,
    /// Factor on the viscous friction coefficient, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub viscous_scale: f64,
    /// Factor on the motor/amplifier constant `Ke`, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub ke_scale: f64,
    /// Factor on the gimbal's inertia, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub inertia_scale: f64,
    /// Relative drift rate of the friction level, 1/s.
    #[serde(with = "crate::serde_nan")]
    pub friction_drift: f64,
    /// Constant gyro bias, deg/s.
    #[serde(with = "crate::serde_nan")]
    pub gyro_bias: f64,
    /// Phase offset of the carrier turbulence, rad, in `[0, 2π)`.
    #[serde(with = "crate::serde_nan")]
    pub turbulence_phase: f64,
    /// Factor on the gyro's scale, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub gyro_scale: f64,
    /// Factor on the carrier turbulence amplitude, dimensionless.
    #[serde(with = "crate::serde_nan")]
    pub turbulence_scale: f64,
    /// Inner gimbal angle relative to the carrier at `t = 0`, deg.
    #[serde(with = "crate::serde_nan")]
    pub initial_angle: f64,
}

impl Default for EnvironmentDraw {
    /// [`EnvironmentDraw::nominal`].
    fn default() -> Self {
        EnvironmentDraw::nominal()
    }
}

impl EnvironmentDraw {
    /// The nominal environment: every factor 1, every offset 0.
    pub const fn nominal() -> Self {
        EnvironmentDraw {
            friction_scale: 1.0,
            viscous_scale: 1.0,
            ke_scale: 1.0,
            inertia_scale: 1.0,
            friction_drift: 0.0,
            gyro_bias: 0.0,
            turbulence_phase: 0.0,
            gyro_scale: 1.0,
            turbulence_scale: 1.0,
            initial_angle: 0.0,
        }
    }

    /// The factor on the Coulomb and static friction levels at time `t` (s)
    /// of the run: `friction_scale · max(1 + friction_drift · t, 0.05)`
    /// (the drift factor is held at [`MIN_DRIFT_FACTOR`] so that friction
    /// never vanishes or changes sign).
    #[inline]
    pub fn friction_scale_at(&self, t: f64) -> f64 {
        self.friction_scale * self.friction_drift.mul_add(t, 1.0).max(MIN_DRIFT_FACTOR)
    }

    /// The carrier motion of this experiment: `carrier` started at
    /// `turbulence_phase` (every axis, see [`Carrier::with_phase_offset`])
    /// and scaled by `turbulence_scale`.
    pub fn apply_to_carrier(&self, carrier: &Carrier) -> Carrier {
        carrier
            .with_phase_offset(self.turbulence_phase)
            .scaled(self.turbulence_scale)
    }
}

pub use ispkit_data::seed::{experiment_seed, rng};

/// A consumer of random numbers in an experiment; each has its own stream.
///
/// Stream numbers are fixed ([`Stream::id`]) and only ever added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stream {
    /// The environment draw (stream 1).
    Environment,
    /// Gyro noise (stream 2).
    Gyro,
    /// Resolver of the inner azimuth gimbal, IAG (stream 3).
    ResolverIag,
    /// Resolver of the outer azimuth gimbal, OAG (stream 4).
    ResolverOag,
    /// Resolver of the inner elevation gimbal, IEG (stream 5).
    ResolverIeg,
    /// Resolver of the outer elevation gimbal, OEG (stream 6).
    ResolverOeg,
    /// Amplifier / current loop noise (stream 7).
    Amplifier,
    /// Random carrier motion (stream 8).
    Carrier,
    /// Identification signals and fits (stream 9).
    Identification,
    /// All sensors together, for a caller that prefers one sensor stream
    /// (stream 10; per-sensor streams keep sensors independent of each other).
    Sensors,
    /// Any other consumer `n` (stream `2^32 + n`).
    Other(u32),
}

impl Stream {
    /// The ChaCha stream number of this consumer.
    pub const fn id(self) -> u64 {
        match self {
            Stream::Environment => 1,
            Stream::Gyro => 2,
            Stream::ResolverIag => 3,
            Stream::ResolverOag => 4,
            Stream::ResolverIeg => 5,
            Stream::ResolverOeg => 6,
            Stream::Amplifier => 7,
            Stream::Carrier => 8,
            Stream::Identification => 9,
            Stream::Sensors => 10,
            Stream::Other(n) => (1u64 << 32) | n as u64,
        }
    }
}

/// Separate random streams of one experiment, all derived from its seed.
///
/// Each [`Stream`] is the ChaCha8 keystream of [`rng`]`(seed)` with its own
/// stream number: independent by construction of the cipher, and untouched
/// by how many numbers any other stream consumes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Streams {
    seed: u64,
}

impl Streams {
    /// The streams of the experiment with `seed` (see [`experiment_seed`]).
    pub const fn new(seed: u64) -> Self {
        Streams { seed }
    }

    /// The experiment seed.
    pub const fn seed(&self) -> u64 {
        self.seed
    }

    /// A fresh generator at the start of `stream`.
    pub fn rng(&self, stream: Stream) -> ChaCha8Rng {
        let mut r = rng(self.seed);
        r.set_stream(stream.id());
        r
    }

    /// The generator of [`Stream::Environment`].
    pub fn environment(&self) -> ChaCha8Rng {
        self.rng(Stream::Environment)
    }

    /// The generator of [`Stream::Gyro`].
    pub fn gyro(&self) -> ChaCha8Rng {
        self.rng(Stream::Gyro)
    }

    /// The generator of [`Stream::Sensors`], shared by all sensors.
    pub fn sensors(&self) -> ChaCha8Rng {
        self.rng(Stream::Sensors)
    }

    /// The environment of this experiment, drawn from [`Stream::Environment`].
    pub fn draw_environment(&self, params: &EnvironmentParams) -> EnvironmentDraw {
        params.draw(&mut self.rng(Stream::Environment))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    fn all(std: f64) -> EnvironmentParams {
        EnvironmentParams {
            friction_scale_std: std,
            viscous_scale_std: std,
            ke_scale_std: std,
            inertia_scale_std: std,
            friction_drift_std: std,
            gyro_bias_std: std,
            gyro_scale_std: std,
            turbulence_amplitude_std: std,
            initial_angle_std: std,
            random_turbulence_phase: true,
        }
    }

    fn bits(d: &EnvironmentDraw) -> Vec<u64> {
        [
            d.friction_scale,
            d.viscous_scale,
            d.ke_scale,
            d.inertia_scale,
            d.friction_drift,
            d.gyro_bias,
            d.turbulence_phase,
            d.gyro_scale,
            d.turbulence_scale,
            d.initial_angle,
        ]
        .map(f64::to_bits)
        .to_vec()
    }

    #[test]
    fn zero_std_is_the_nominal_plant_exactly() {
        let p = EnvironmentParams::default();
        p.validate("environment").unwrap();
        for seed in 0..50 {
            let d = p.draw(&mut rng(seed));
            assert_eq!(bits(&d), bits(&EnvironmentDraw::nominal()));
        }
        let n = EnvironmentDraw::nominal();
        assert_eq!(n.friction_scale_at(1e6).to_bits(), 1.0f64.to_bits());
        assert_eq!(toml::from_str::<EnvironmentParams>("").unwrap(), p);
    }

    #[test]
    fn same_seed_same_draw() {
        let p = all(0.1);
        let a = Streams::new(experiment_seed(7, 3)).draw_environment(&p);
        let b = Streams::new(experiment_seed(7, 3)).draw_environment(&p);
        let c = Streams::new(experiment_seed(7, 4)).draw_environment(&p);
        assert_eq!(bits(&a), bits(&b));
        assert_ne!(bits(&a), bits(&c));
        // Recorded as JSON and read back (to 1 ulp: serde_json's default float parser).
        let json = serde_json::to_string(&a).unwrap();
        let back: EnvironmentDraw = serde_json::from_str(&json).unwrap();
        for (x, y) in bits(&a).iter().zip(bits(&back)) {
            assert!(x.abs_diff(y) <= 1, "{x} {y}");
        }
    }

    #[test]
    fn one_std_does_not_change_another_draw() {
        let mut p = all(0.1);
        let a = p.draw(&mut rng(11));
        p.friction_scale_std = 0.0;
        p.random_turbulence_phase = false;
        let b = p.draw(&mut rng(11));
        assert_eq!(b.friction_scale.to_bits(), 1.0f64.to_bits());
        assert_eq!(b.turbulence_phase.to_bits(), 0.0f64.to_bits());
        assert_eq!(bits(&a)[1..6], bits(&b)[1..6]);
        assert_eq!(bits(&a)[7..], bits(&b)[7..]);
    }

    fn mean_std(x: &[f64]) -> (f64, f64) {
        let n = x.len() as f64;
        let m = x.iter().sum::<f64>() / n;
        let v = x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (n - 1.0);
        (m, v.sqrt())
    }

    #[test]
    fn factor_statistics_match_the_settings() {
        let n = 20_000;
        let sigma = 0.1;
        let p = EnvironmentParams {
            gyro_bias_std: 0.05,
            initial_angle_std: 2.0,
            ..all(sigma)
        };
        let mut r = rng(2024);
        let draws: Vec<EnvironmentDraw> = (0..n).map(|_| p.draw(&mut r)).collect();
        let nf = n as f64;
        let col = |f: fn(&EnvironmentDraw) -> f64| draws.iter().map(f).collect::<Vec<_>>();
        // Tolerances: 5 standard errors. Mean: sd/sqrt(n). Std: for a
        // near-normal variable sd/sqrt(2n); the lognormal's kurtosis at
        // sd = 0.1 (3.19) raises that by under 5 %, covered by a factor 1.2.
        let check = |name: &str, x: &[f64], mean: f64, sd: f64| {
            let (m, s) = mean_std(x);
            assert!((m - mean).abs() < 5.0 * sd / nf.sqrt(), "{name}: mean {m}");
            assert!(
                (s - sd).abs() < 1.2 * 5.0 * sd / (2.0 * nf).sqrt(),
                "{name}: std {s}"
            );
        };
        check("friction", &col(|d| d.friction_scale), 1.0, sigma);
        check("viscous", &col(|d| d.viscous_scale), 1.0, sigma);
        check("ke", &col(|d| d.ke_scale), 1.0, sigma);
        check("inertia", &col(|d| d.inertia_scale), 1.0, sigma);
        check("gyro scale", &col(|d| d.gyro_scale), 1.0, sigma);
        check("turbulence", &col(|d| d.turbulence_scale), 1.0, sigma);
        check("drift", &col(|d| d.friction_drift), 0.0, sigma);
        check("bias", &col(|d| d.gyro_bias), 0.0, 0.05);
        check("angle", &col(|d| d.initial_angle), 0.0, 2.0);
        // Uniform phase: mean pi, std 2 pi / sqrt(12) (kurtosis 1.8 < 3).
        let phase = col(|d| d.turbulence_phase);
        check("phase", &phase, std::f64::consts::PI, TAU / 12f64.sqrt());
        assert!(phase.iter().all(|&p| (0.0..TAU).contains(&p)));
        // Lognormal: positive, median exp(-s^2/2) = 1/sqrt(1 + sd^2).
        let f = col(|d| d.friction_scale);
        assert!(f.iter().all(|&v| v > 0.0));
        let median = 1.0 / (1.0 + sigma * sigma).sqrt();
        let below = f.iter().filter(|&&v| v < median).count() as f64 / nf;
        assert!((below - 0.5).abs() < 5.0 * 0.5 / nf.sqrt(), "{below}");
        // Different quantities are uncorrelated: |r| < 5/sqrt(n).
        let (ke, (mf, sf), (mk, sk)) = {
            let ke = col(|d| d.ke_scale);
            let a = mean_std(&f);
            let b = mean_std(&ke);
            (ke, a, b)
        };
        let r = f
            .iter()
            .zip(&ke)
            .map(|(a, b)| (a - mf) * (b - mk))
            .sum::<f64>()
            / ((nf - 1.0) * sf * sk);
        assert!(r.abs() < 5.0 / nf.sqrt(), "{r}");
    }

    #[test]
    fn friction_drift_is_linear_and_clamped() {
        let d = EnvironmentDraw {
            friction_scale: 1.2,
            friction_drift: -0.1,
            ..EnvironmentDraw::nominal()
        };
        assert!((d.friction_scale_at(0.0) - 1.2).abs() < 1e-15);
        assert!((d.friction_scale_at(5.0) - 0.6).abs() < 1e-15);
        // 1 - 0.1 t reaches 0.05 at t = 9.5 s and is held there.
        assert!((d.friction_scale_at(9.5) - 1.2 * 0.05).abs() < 1e-15);
        assert!((d.friction_scale_at(100.0) - 1.2 * 0.05).abs() < 1e-15);
    }

    #[test]
    fn validation_names_the_key_path() {
        let p = EnvironmentParams {
            ke_scale_std: -0.1,
            ..EnvironmentParams::default()
        };
        let e = p.validate("environment").unwrap_err().to_string();
        assert!(
            e.starts_with("`environment.ke_scale_std`") && e.contains("[0, 1]"),
            "{e}"
        );
        let p = EnvironmentParams {
            gyro_bias_std: f64::NAN,
            ..EnvironmentParams::default()
        };
        let e = p.validate("environment").unwrap_err().to_string();
        assert!(e.starts_with("`environment.gyro_bias_std`"), "{e}");
        // Invalid stds draw as 0, so every output stays finite.
        let d = p.draw(&mut rng(1));
        assert_eq!(d.gyro_bias.to_bits(), 0.0f64.to_bits());
        assert!(toml::from_str::<EnvironmentParams>("friction_std = 0.1").is_err());
    }

    #[test]
    fn experiment_seeds_are_splitmix64_and_distinct() {
        // Reference values from an independent SplitMix64 implementation;
        // mix(0) = 0, so index 0 of base 0 is SplitMix64's first output from state 0.
        assert_eq!(experiment_seed(0, 0), 0xE220_A839_7B1D_CDAF);
        assert_eq!(experiment_seed(42, 7), 0x2724_04A0_A392_6552);
        let mut seen = HashSet::new();
        for base in [0u64, 1, 2] {
            for i in 0..100_000u64 {
                assert!(
                    seen.insert(experiment_seed(base, i)),
                    "base {base}, index {i}"
                );
            }
        }
    }

    #[test]
    fn streams_are_independent() {
        let s = Streams::new(experiment_seed(5, 0));
        let first: Vec<u64> = {
            let mut g = s.rng(Stream::Gyro);
            (0..64).map(|_| g.next_u64()).collect()
        };
        // Consuming a lot from other streams, interleaved, changes nothing.
        let mut env = s.rng(Stream::Environment);
        let mut res = s.rng(Stream::ResolverIag);
        let mut g = s.rng(Stream::Gyro);
        let again: Vec<u64> = (0..64)
            .map(|_| {
                for _ in 0..37 {
                    let _ = env.next_u64();
                    let _ = res.next_u32();
                }
                g.next_u64()
            })
            .collect();
        assert_eq!(first, again);
        // Distinct streams (and the plain generator) give different numbers.
        let ids = [
            Stream::Environment,
            Stream::Gyro,
            Stream::ResolverIag,
            Stream::ResolverOag,
            Stream::ResolverIeg,
            Stream::ResolverOeg,
            Stream::Amplifier,
            Stream::Carrier,
            Stream::Identification,
            Stream::Sensors,
            Stream::Other(0),
            Stream::Other(1),
        ];
        let mut heads = HashSet::new();
        heads.insert(rng(s.seed()).next_u64());
        for id in ids {
            assert!(heads.insert(s.rng(id).next_u64()), "{id:?}");
        }
        // And uncorrelated: |r| < 5/sqrt(n) for uniforms of two streams.
        let n = 20_000;
        let mut a = s.rng(Stream::Gyro);
        let mut b = s.rng(Stream::ResolverIag);
        let r = (0..n)
            .map(|_| (a.random::<f64>() - 0.5) * (b.random::<f64>() - 0.5))
            .sum::<f64>()
            * 12.0
            / f64::from(n);
        assert!(r.abs() < 5.0 / f64::from(n).sqrt(), "{r}");
    }

    #[test]
    fn draw_shifts_and_scales_the_carrier() {
        use crate::carrier::CarrierParams;
        let c = CarrierParams::default()
            .try_build("carrier", std::path::Path::new("."))
            .unwrap();
        let d = EnvironmentDraw {
            turbulence_phase: 1.0,
            turbulence_scale: 1.1,
            ..EnvironmentDraw::nominal()
        };
        let e = d.apply_to_carrier(&c);
        let a = std::f64::consts::PI.to_radians();
        let w = TAU / 6.0;
        for k in 0..20 {
            let t = f64::from(k) * 0.3;
            assert!((e.rates(t)[2] - 1.1 * a * (w * t + 1.0).sin()).abs() < 1e-15);
        }
        let n = EnvironmentDraw::nominal().apply_to_carrier(&c);
        assert_eq!(n.rates(0.7)[2].to_bits(), c.rates(0.7)[2].to_bits());
    }
}
