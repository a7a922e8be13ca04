//! The angles of the two elevation gimbals over time.

use std::f64::consts::{FRAC_PI_2, PI};

use ispkit_core::math::{cos, deg_to_rad, sin};

use super::{ANGLE_DEG_RANGE, FREQUENCY_HZ_RANGE, SINE_FINITE_RANGE, key};
use crate::error::{SimError, check, finite};

/// A gimbal angle over time, as set in a scenario (deg, Hz).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum AngleProfileParams {
    /// A constant angle.
    Fixed {
        /// The angle, deg (|angle| < 90).
        #[serde(default)]
        angle_deg: f64,
    },
    /// `mean + amplitude · sin(2π f t + phase)`.
    Sine {
        /// Mean angle, deg (|mean| + |amplitude| < 90).
        #[serde(default)]
        mean_deg: f64,
        /// Amplitude, deg.
        #[serde(default)]
        amplitude_deg: f64,
        /// Frequency, Hz (finite, 0 or greater).
        #[serde(default)]
        frequency_hz: f64,
        /// Phase at `t = 0`, deg.
        #[serde(default)]
        phase_deg: f64,
    },
}

impl Default for AngleProfileParams {
    /// Fixed at 0 deg.
    fn default() -> Self {
        AngleProfileParams::Fixed { angle_deg: 0.0 }
    }
}

impl AngleProfileParams {
    /// Validates (the angle stays within ±90 deg, excluded) and builds the profile.
    pub fn try_build(&self, key_prefix: &str) -> Result<AngleProfile, SimError> {
        let within = |k: &str, bound: f64| {
            if bound < 90.0 {
                Ok(())
            } else {
                Err(SimError::invalid(
                    key(key_prefix, k),
                    format!("the angle reaches {bound} deg; it must stay within (-90, 90) deg"),
                ))
            }
        };
        match *self {
            AngleProfileParams::Fixed { angle_deg } => {
                let a = finite(&key(key_prefix, "angle_deg"), angle_deg)?;
                // The fixed angle's range is ANGLE_DEG_RANGE, worded as `within`.
                if !ANGLE_DEG_RANGE.contains(a) {
                    within("angle_deg", a.abs())?;
                }
                Ok(AngleProfile {
                    mean: deg_to_rad(a),
                    amplitude: 0.0,
                    omega: 0.0,
                    phase: 0.0,
                })
            }
            AngleProfileParams::Sine {
                mean_deg,
                amplitude_deg,
                frequency_hz,
                phase_deg,
            } => {
                let m = check(&key(key_prefix, "mean_deg"), mean_deg, SINE_FINITE_RANGE)?;
                let a = check(
                    &key(key_prefix, "amplitude_deg"),
                    amplitude_deg,
                    SINE_FINITE_RANGE,
                )?;
                let f = check(
                    &key(key_prefix, "frequency_hz"),
                    frequency_hz,
                    FREQUENCY_HZ_RANGE,
                )?;
                let p = check(&key(key_prefix, "phase_deg"), phase_deg, SINE_FINITE_RANGE)?;
                within("amplitude_deg", m.abs() + a.abs())?;
                Ok(AngleProfile {
                    mean: deg_to_rad(m),
                    amplitude: deg_to_rad(a),
                    omega: 2.0 * PI * f,
                    phase: deg_to_rad(p),
                })
            }
        }
    }
}

/// A built gimbal angle: `mean + amplitude sin(omega t + phase)`, rad.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleProfile {
    mean: f64,
    amplitude: f64,
    omega: f64,
    phase: f64,
}

impl AngleProfile {
    /// The angle at `t` (s), rad.
    pub fn angle(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            self.mean
        } else {
            self.mean + self.amplitude * sin(self.omega * t + self.phase)
        }
    }

    /// The angular rate at `t` (s), rad/s.
    pub fn rate(&self, t: f64) -> f64 {
        if self.amplitude == 0.0 {
            0.0
        } else {
            self.amplitude * self.omega * cos(self.omega * t + self.phase)
        }
    }

    /// The largest `|angle(t)|` over all `t`, rad.
    pub fn max_abs(&self) -> f64 {
        self.mean.abs() + self.amplitude.abs()
    }
}

/// Angles of the outer (OEG, `theta_E`) and inner (IEG, `theta_e`) elevation
/// gimbals (Section IV.B).
///
/// The turbulence observer, Eq. (18), divides by
/// `cos th_e cos th_E - sin th_e sin th_E = cos(th_e + th_E)`, which vanishes
/// at `|th_e + th_E| = 90 deg`. Each angle must stay within ±90 deg; their sum
/// is not restricted (the observer bounds its denominator), see
/// [`Elevation::observer_denominator_bound`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "schemars", derive(schemars::JsonSchema))]
#[serde(deny_unknown_fields, default)]
pub struct ElevationParams {
    /// Outer elevation gimbal angle `theta_E`, deg. Default fixed 0.
    pub oeg: AngleProfileParams,
    /// Inner elevation gimbal angle `theta_e`, deg. Default fixed 0.
    pub ieg: AngleProfileParams,
}

impl Default for ElevationParams {
    /// Both at 0 deg: the paper's platform on a level turntable.
    fn default() -> Self {
        ElevationParams {
            oeg: AngleProfileParams::default(),
            ieg: AngleProfileParams::default(),
        }
    }
}

impl ElevationParams {
    /// Validates and builds both angle profiles; `key_prefix` is the scenario
    /// path (for example `elevation`).
    pub fn try_build(&self, key_prefix: &str) -> Result<Elevation, SimError> {
        Ok(Elevation {
            oeg: self.oeg.try_build(&key(key_prefix, "oeg"))?,
            ieg: self.ieg.try_build(&key(key_prefix, "ieg"))?,
        })
    }
}

/// Built elevation gimbal angles.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Elevation {
    oeg: AngleProfile,
    ieg: AngleProfile,
}

impl Elevation {
    /// Outer elevation gimbal angle `theta_E`.
    pub fn oeg(&self) -> &AngleProfile {
        &self.oeg
    }

    /// Inner elevation gimbal angle `theta_e`.
    pub fn ieg(&self) -> &AngleProfile {
        &self.ieg
    }

    /// Whether both angles are constant.
    pub fn is_fixed(&self) -> bool {
        self.oeg.amplitude == 0.0 && self.ieg.amplitude == 0.0
    }

    /// `[theta_E, theta_e]` at `t` (s), rad.
    pub fn angles(&self, t: f64) -> [f64; 2] {
        [self.oeg.angle(t), self.ieg.angle(t)]
    }

    /// `[dtheta_E/dt, dtheta_e/dt]` at `t` (s), rad/s.
    pub fn rates(&self, t: f64) -> [f64; 2] {
        [self.oeg.rate(t), self.ieg.rate(t)]
    }

    /// A lower bound of the observer's denominator `cos(theta_e + theta_E)`
    /// over all `t` (1 for the paper's level platform; about 0 when the
    /// angles can sum to 90 deg or more).
    pub fn observer_denominator_bound(&self) -> f64 {
        cos((self.oeg.max_abs() + self.ieg.max_abs()).min(FRAC_PI_2))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::carrier::fixtures::*;

    #[test]
    fn elevation_angles_and_rates() {
        let e = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: 30.0 },
            ieg: AngleProfileParams::Sine {
                mean_deg: 10.0,
                amplitude_deg: 20.0,
                frequency_hz: 0.5,
                phase_deg: 0.0,
            },
        }
        .try_build("elevation")
        .unwrap();
        let w = PI;
        for k in 0..100 {
            let t = f64::from(k) * 0.05;
            let [oe, ie] = e.angles(t);
            assert!(close(oe, 30.0 * D2R, 1e-16));
            assert!(close(ie, (10.0 + 20.0 * (w * t).sin()) * D2R, 1e-15));
            let [roe, rie] = e.rates(t);
            assert!(close(roe, 0.0, 0.0));
            // Central difference of the angle.
            let d = (e.angles(t + 1e-6)[1] - e.angles(t - 1e-6)[1]) / 2e-6;
            assert!(close(rie, d, 1e-8));
        }
        // Largest sum 30 + 30 = 60 deg.
        assert!(close(e.observer_denominator_bound(), 0.5, 1e-15));
        // Sums reaching 90 deg are accepted; the bound is then (about) 0.
        let e = ElevationParams {
            oeg: AngleProfileParams::Fixed { angle_deg: 45.0 },
            ieg: AngleProfileParams::Fixed { angle_deg: 50.0 },
        }
        .try_build("elevation")
        .unwrap();
        assert!(e.observer_denominator_bound().abs() < 1e-15);
    }
}
