//! Carrier turbulence: the angular rate of the carrier (the turntable that
//! moves the platform) about its axes, `w_B` of Eq. (14), and the angles of
//! the two elevation gimbals.
//!
//! # The paper's turbulence
//!
//! The paper's turntable is driven by a *position* signal of 3 deg at 1/6 Hz
//! (Section II.B, IV.F). Its rate has the amplitude
//! `3 deg · 2π / 6 s = π deg/s`, so the carrier rate is a sine of π deg/s at
//! 1/6 Hz, which is how the paper states it in Section III.D ("velocity with
//! π °/s, 1/6 Hz") and how CB-1 defines it: `omega(t) = A sin(2π f t)`,
//! `A = π deg/s`, `f = 1/6 Hz`. That is [`ProfileParams::cb1`], the default yaw
//! profile of [`CarrierParams`]. (The rate of a position `3° sin` is a `cos`;
//! the phase does not change an isolation figure, which compares maxima.)
//!
//! # Evaluating at the RK4 stage times
//!
//! The simulator integrates the plant with classic RK4 at `N` substeps of
//! length `h` per control period and needs the rate at the `2N + 1` stage
//! times `t0 + j h/2`. [`Profile::fill_stages`] writes them all at once: a sine
//! is evaluated exactly at `t0` (one `sin` and one `cos`) and advanced by a
//! rotation through the angle `ω h/2` (two multiplications and an addition per
//! value and component), so errors never accumulate beyond one period; a
//! recorded profile walks a cursor through its samples. The value at `t0` is
//! bit-identical to [`Profile::rate`]; the inner values agree with it to about
//! `1e-15` of the amplitude.
//!
//! # CB-1 exactness
//!
//! For a [`ProfileParams::Sine`] with `phase_deg = 0`, [`Profile::rate`]
//! computes `(A · D2R) · sin(((2 · π) · f) · t)` in exactly that order (`A` in
//! deg/s, `D2R = π/180`), which is CB-1's `omega(t)` bit for bit when `t` is
//! computed the same way (for example `k as f64 * ts`).
//!
//! Units: scenario-facing parameters in deg/s, deg and Hz; the built profiles
//! in rad/s, rad and s.

use std::f64::consts::PI;
use std::path::Path;

use ispkit_core::Range;

use crate::error::SimError;

/// Amplitude of the CB-1 (and paper) turbulence rate, deg/s: `3° · 2π/6 s = π deg/s`.
pub const CB1_AMPLITUDE: f64 = PI;
/// Frequency of the CB-1 (and paper) turbulence, Hz.
pub const CB1_FREQUENCY_HZ: f64 = 1.0 / 6.0;

fn key(prefix: &str, field: &str) -> String {
    if prefix.is_empty() {
        field.to_owned()
    } else {
        format!("{prefix}.{field}")
    }
}

/// Accepted sine `amplitude` (deg/s) and `phase_deg`, and an elevation
/// sine's `mean_deg`, `amplitude_deg` and `phase_deg`.
pub const SINE_FINITE_RANGE: Range = Range::FINITE;
/// Accepted sine `frequency_hz` (carrier, reference and elevation).
pub const FREQUENCY_HZ_RANGE: Range = Range::NON_NEGATIVE;
/// Accepted recorded-rate `scale`.
pub const SCALE_RANGE: Range = Range::FINITE;
/// Accepted elevation angles: the angle stays within (-90, 90) deg.
pub const ELEVATION_RULE: &str =
    "(-90, 90) deg, reached at |mean_deg| + |amplitude_deg| for a sine";
/// Accepted fixed elevation `angle_deg`.
pub const ANGLE_DEG_RANGE: Range = Range::open(-90.0, 90.0);

mod elevation;
mod lanes;
mod profile;
mod recorded;
mod sine;

use profile::Kind;
use recorded::Recorded;
use sine::Sine;

pub use elevation::{AngleProfile, AngleProfileParams, Elevation, ElevationParams};
pub use lanes::CarrierLanes;
pub use profile::{Profile, ProfileParams, SineComponent};

/// The carrier's angular rate about its own x, y and z axes (`w_B` of Eq. (14)).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct CarrierParams {
    /// Rate about the carrier's x axis (roll), deg/s. Default: zero.
    pub roll: ProfileParams,
    /// Rate about the carrier's y axis (pitch), deg/s. Default: zero.
    pub pitch: ProfileParams,
    /// Rate about the carrier's z axis (yaw, the azimuth turbulence `omega`),
    /// deg/s. Default: the CB-1 sine, π deg/s at 1/6 Hz.
    pub yaw: ProfileParams,
}

impl Default for CarrierParams {
    /// The paper's experiment: azimuth turbulence only (Section IV.B), CB-1's sine.
    fn default() -> Self {
        CarrierParams {
            roll: ProfileParams::Zero,
            pitch: ProfileParams::Zero,
            yaw: ProfileParams::cb1(),
        }
    }
}

impl CarrierParams {
    /// Validates and builds the three profiles; `key_prefix` is the
    /// scenario path (for example `carrier`), `base_dir` resolves relative
    /// recorded files.
    pub fn try_build(&self, key_prefix: &str, base_dir: &Path) -> Result<Carrier, SimError> {
        Ok(Carrier {
            roll: self.roll.try_build(&key(key_prefix, "roll"), base_dir)?,
            pitch: self.pitch.try_build(&key(key_prefix, "pitch"), base_dir)?,
            yaw: self.yaw.try_build(&key(key_prefix, "yaw"), base_dir)?,
        })
    }
}

/// The built carrier motion: rates about x, y, z in rad/s.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Carrier {
    roll: Profile,
    pitch: Profile,
    yaw: Profile,
}

impl Carrier {
    /// A carrier from three built profiles (x, y, z).
    pub fn new(roll: Profile, pitch: Profile, yaw: Profile) -> Self {
        Carrier { roll, pitch, yaw }
    }

    /// Rate profile about x.
    pub fn roll(&self) -> &Profile {
        &self.roll
    }

    /// Rate profile about y.
    pub fn pitch(&self) -> &Profile {
        &self.pitch
    }

    /// Rate profile about z (the azimuth turbulence).
    pub fn yaw(&self) -> &Profile {
        &self.yaw
    }

    /// `w_B(t) = [x, y, z]`, rad/s.
    pub fn rates(&self, t: f64) -> [f64; 3] {
        [self.roll.rate(t), self.pitch.rate(t), self.yaw.rate(t)]
    }

    /// Per-axis integrals of the rates from 0 to `t`, rad (an attitude only
    /// while one axis moves or the angles stay small).
    pub fn angles(&self, t: f64) -> [f64; 3] {
        [self.roll.angle(t), self.pitch.angle(t), self.yaw.angle(t)]
    }

    /// Writes `out[j] = rates(t0 + j · half_step)` for every `j < out.len()`,
    /// as [`Profile::fill_stages`] does per axis (a zero axis only stores 0).
    #[inline]
    pub fn fill_stages(&self, t0: f64, half_step: f64, out: &mut [[f64; 3]]) {
        self.roll.fill_rows(t0, half_step, out, 0);
        self.pitch.fill_rows(t0, half_step, out, 1);
        self.yaw.fill_rows(t0, half_step, out, 2);
    }

    /// Caches the sine rotations for `stages` stage times `half_step` (s)
    /// apart; see [`Profile::prepare`].
    pub fn prepare(&mut self, half_step: f64, stages: usize) {
        self.roll.prepare(half_step, stages);
        self.pitch.prepare(half_step, stages);
        self.yaw.prepare(half_step, stages);
    }

    /// Every axis started `extra_phase_rad` later, see [`Profile::with_phase_offset`].
    pub fn with_phase_offset(&self, extra_phase_rad: f64) -> Self {
        Carrier {
            roll: self.roll.with_phase_offset(extra_phase_rad),
            pitch: self.pitch.with_phase_offset(extra_phase_rad),
            yaw: self.yaw.with_phase_offset(extra_phase_rad),
        }
    }

    /// Every axis shifted in time by `tau` (s), see [`Profile::with_time_shift`].
    pub fn with_time_shift(&self, tau: f64) -> Self {
        Carrier {
            roll: self.roll.with_time_shift(tau),
            pitch: self.pitch.with_time_shift(tau),
            yaw: self.yaw.with_time_shift(tau),
        }
    }

    /// Every rate multiplied by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Carrier {
            roll: self.roll.scaled(factor),
            pitch: self.pitch.scaled(factor),
            yaw: self.yaw.scaled(factor),
        }
    }
}

/// Builders and tolerances the tests of every part share.
#[cfg(test)]
mod fixtures {
    use super::*;
    use crate::table::Table;

    pub(crate) const D2R: f64 = PI / 180.0;

    pub(crate) fn build(p: &ProfileParams) -> Profile {
        p.try_build("carrier.yaw", Path::new(".")).unwrap()
    }

    pub(crate) fn table(text: &str) -> Table {
        Table::from_reader(text.as_bytes(), Path::new("turb.csv")).unwrap()
    }

    pub(crate) fn recorded(text: &str, repeat: bool) -> Result<Profile, SimError> {
        Profile::from_table(
            &table(text),
            Path::new("turb.csv"),
            "time",
            "rate",
            1.0,
            repeat,
            "carrier.yaw",
        )
    }

    /// A carrier without roll, pitching by a 2 Hz sine of 1 rad/s at 45 deg,
    /// yawing by CB-1's turbulence.
    pub(crate) fn pitching_and_yawing() -> Carrier {
        CarrierParams {
            roll: ProfileParams::Zero,
            pitch: ProfileParams::Sine {
                amplitude: 1.0,
                frequency_hz: 2.0,
                phase_deg: 45.0,
            },
            yaw: ProfileParams::cb1(),
        }
        .try_build("carrier", Path::new("."))
        .unwrap()
    }

    pub(crate) fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }
}

#[cfg(test)]
mod tests {
    use super::fixtures::*;
    use super::*;

    #[test]
    fn validation_names_the_key_path() {
        let carrier = CarrierParams {
            pitch: ProfileParams::Sine {
                amplitude: f64::NAN,
                frequency_hz: 1.0,
                phase_deg: 0.0,
            },
            ..CarrierParams::default()
        };
        let e = carrier
            .try_build("carrier", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("`carrier.pitch.amplitude`"), "{e}");
        let ms = ProfileParams::Multisine {
            components: vec![
                SineComponent::default(),
                SineComponent {
                    frequency_hz: -1.0,
                    ..SineComponent::default()
                },
            ],
        };
        let e = ms
            .try_build("carrier.roll", Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("`carrier.roll.components[1].frequency_hz`"),
            "{e}"
        );
        let el = ElevationParams {
            ieg: AngleProfileParams::Sine {
                mean_deg: 60.0,
                amplitude_deg: 30.0,
                frequency_hz: 0.1,
                phase_deg: 0.0,
            },
            ..ElevationParams::default()
        };
        let e = el.try_build("elevation").unwrap_err().to_string();
        assert!(
            e.starts_with("`elevation.ieg.amplitude_deg`") && e.contains("90"),
            "{e}"
        );
        let el = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: -90.0 },
            ..ElevationParams::default()
        };
        let e = el.try_build("elevation").unwrap_err().to_string();
        assert!(e.starts_with("`elevation.oeg.angle_deg`"), "{e}");
    }

    #[test]
    fn carrier_fills_all_axes() {
        let mut c = pitching_and_yawing();
        c.prepare(5e-5, 21);
        let mut out = [[f64::NAN; 3]; 21];
        for k in 0..300 {
            let t0 = f64::from(k) * 1e-3;
            c.fill_stages(t0, 5e-5, &mut out);
            for (j, w) in out.iter().enumerate() {
                let r = c.rates(t0 + j as f64 * 5e-5);
                assert_eq!(w[0].to_bits(), 0.0f64.to_bits());
                for a in 1..3 {
                    assert!(close(w[a], r[a], 1e-15), "{a} {j}");
                }
            }
        }
        let a = c.angles(1.5);
        assert!(close(a[2], 3.0 * D2R, 1e-14));
        assert!(close(a[0], 0.0, 0.0));
        let s = c.scaled(2.0).with_phase_offset(PI);
        assert!(close(s.rates(1.5)[2], -2.0 * PI * D2R, 1e-15));
    }

    #[test]
    fn defaults_and_toml() {
        let c: CarrierParams = toml::from_str("").unwrap();
        assert_eq!(c, CarrierParams::default());
        assert_eq!(c.yaw, ProfileParams::cb1());
        let c: CarrierParams =
            toml::from_str("[yaw]\nkind = \"sine\"\nphase_deg = 10.0\n").unwrap();
        assert_eq!(
            c.yaw,
            ProfileParams::Sine {
                amplitude: PI,
                frequency_hz: 1.0 / 6.0,
                phase_deg: 10.0
            }
        );
        let c: CarrierParams =
            toml::from_str("[roll]\nkind = \"recorded\"\nfile = \"a.csv\"\n").unwrap();
        assert!(
            matches!(c.roll, ProfileParams::Recorded { scale, repeat: false, .. } if close(scale, 1.0, 0.0))
        );
        assert!(
            toml::from_str::<CarrierParams>("[yaw]\nkind = \"sine\"\namplitud = 1.0\n").is_err()
        );
        assert!(toml::from_str::<CarrierParams>("[yaw]\nkind = \"saw\"\n").is_err());
        let text = toml::to_string(&CarrierParams::default()).unwrap();
        assert_eq!(
            toml::from_str::<CarrierParams>(&text).unwrap(),
            CarrierParams::default()
        );
        let e: ElevationParams = toml::from_str("").unwrap();
        let e = e.try_build("elevation").unwrap();
        assert!(close(e.observer_denominator_bound(), 1.0, 0.0));
        assert_eq!(e.angles(3.0).map(f64::to_bits), [0, 0]);
    }
}
