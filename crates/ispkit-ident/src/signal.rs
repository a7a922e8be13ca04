//! Identification signals: the paper's multisine of Eq. (20), and a general
//! generator (multisine, chirp, PRBS) with amplitude, band and seed.
//!
//! The signals are the command of the velocity loop (deg/s), applied on a
//! still carrier (Section IV.C). They are functions of time in seconds: the
//! paper writes Eq. (20) with the sample index `k`, but its frequencies
//! (1/6, 1/3, 1/2) are in Hz, matched to the carrier turbulence at 1/6 Hz.

use std::f64::consts::{PI, TAU};

use rand::RngExt as _;
use serde::{Deserialize, Serialize};

use crate::error::IdentError;

/// Eq. (20), with `t` in seconds:
///
/// ```text
/// r(t) = (π/2) cos(2π t/6) + (π/3) cos(2π t/3) + (π/6) cos(2π t/2)   deg/s
/// ```
///
/// Its peak is `r(0) = π` deg/s; the period is 6 s.
#[inline]
pub fn eq20(t: f64) -> f64 {
    (PI / 2.0) * (TAU * t / 6.0).cos()
        + (PI / 3.0) * (TAU * t / 3.0).cos()
        + (PI / 6.0) * (TAU * t / 2.0).cos()
}

/// One tone of a multisine: `amplitude cos(2π frequency t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tone {
    /// Amplitude, in the signal's unit (deg/s for a rate command).
    pub amplitude: f64,
    /// Frequency, Hz.
    pub frequency_hz: f64,
    /// Phase, rad.
    pub phase: f64,
}

/// A sum of cosines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Multisine {
    /// The tones.
    pub tones: Vec<Tone>,
}

impl Multisine {
    /// The three tones of Eq. (20).
    pub fn eq20() -> Self {
        let tone = |amplitude, frequency_hz| Tone {
            amplitude,
            frequency_hz,
            phase: 0.0,
        };
        Multisine {
            tones: vec![
                tone(PI / 2.0, 1.0 / 6.0),
                tone(PI / 3.0, 1.0 / 3.0),
                tone(PI / 6.0, 0.5),
            ],
        }
    }

    /// The value at `t` (s).
    pub fn value(&self, t: f64) -> f64 {
        self.tones
            .iter()
            .map(|c| c.amplitude * (TAU * c.frequency_hz * t + c.phase).cos())
            .sum()
    }
}

/// How a chirp's frequency moves from start to end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Sweep {
    /// Frequency linear in time.
    #[default]
    Linear,
    /// Frequency exponential in time (equal time per octave).
    Logarithmic,
}

/// An identification signal, as a scenario or the command line names it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Excitation {
    /// Eq. (20) (deg/s).
    Eq20,
    /// Given tones.
    Tones(Multisine),
    /// `tones` cosines of equal amplitude at frequencies spaced
    /// logarithmically over `[f_min_hz, f_max_hz]`, with seeded random
    /// phases (which keep the crest factor moderate), scaled so that the
    /// largest `|u|` of the generated samples is `amplitude`.
    RandomPhaseMultisine {
        /// Peak of the generated samples.
        amplitude: f64,
        /// Lowest frequency, Hz.
        f_min_hz: f64,
        /// Highest frequency, Hz (below Nyquist).
        f_max_hz: f64,
        /// Number of tones, at least 1.
        tones: usize,
        /// Seed of the phases.
        seed: u64,
    },
    /// `amplitude sin(φ(t))`, the frequency sweeping from `f_start_hz` to
    /// `f_end_hz` over `duration_s`, then repeating.
    Chirp {
        /// Amplitude.
        amplitude: f64,
        /// Start frequency, Hz (`> 0` for a logarithmic sweep).
        f_start_hz: f64,
        /// End frequency, Hz (below Nyquist).
        f_end_hz: f64,
        /// Sweep time, s.
        duration_s: f64,
        /// Linear or logarithmic sweep.
        #[serde(default)]
        sweep: Sweep,
    },
    /// Pseudo-random binary sequence `±amplitude`: a maximum-length sequence
    /// of a 15-bit linear feedback shift register (`x¹⁵ + x¹⁴ + 1`, period
    /// 32767 bits) started at a state derived from `seed`, each bit held for
    /// `round(0.44 / (band_hz ts))` samples (at least one), so that its
    /// power spectrum (a sinc² of the bit rate) is flat to −3 dB up to about
    /// `band_hz`.
    Prbs {
        /// Level, `±amplitude`.
        amplitude: f64,
        /// Upper edge of the flat band, Hz.
        band_hz: f64,
        /// Seed of the register's start state.
        seed: u64,
    },
}

fn positive_setting(name: &str, v: f64) -> Result<f64, IdentError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(IdentError::setting(
            name,
            v,
            "must be a positive finite number",
        ))
    }
}

fn below_nyquist(name: &str, f: f64, ts: f64) -> Result<f64, IdentError> {
    let ny = 0.5 / ts;
    if f.is_finite() && f >= 0.0 && f < ny {
        Ok(f)
    } else {
        Err(IdentError::setting(
            name,
            f,
            format!("must be in [0, {ny}) Hz (below the Nyquist frequency of ts)"),
        ))
    }
}

impl Excitation {
    /// `n` samples at `t = k ts`, `k = 0..n`.
    ///
    /// Errors name the setting that is out of range (non-positive amplitude,
    /// band above Nyquist, ...).
    pub fn samples(&self, ts: f64, n: usize) -> Result<Vec<f64>, IdentError> {
        let ts = crate::error::check_ts(ts)?;
        let t = |k: usize| k as f64 * ts;
        match self {
            Excitation::Eq20 => Ok((0..n).map(|k| eq20(t(k))).collect()),
            Excitation::Tones(m) => {
                for (i, c) in m.tones.iter().enumerate() {
                    below_nyquist(&format!("tones[{i}].frequency_hz"), c.frequency_hz, ts)?;
                    if !(c.amplitude.is_finite() && c.phase.is_finite()) {
                        return Err(IdentError::setting(
                            format!("tones[{i}]"),
                            c.amplitude,
                            "amplitude and phase must be finite",
                        ));
                    }
                }
                Ok((0..n).map(|k| m.value(t(k))).collect())
            }
            Excitation::RandomPhaseMultisine {
                amplitude,
                f_min_hz,
                f_max_hz,
                tones,
                seed,
            } => {
                let amplitude = positive_setting("amplitude", *amplitude)?;
                let f0 = positive_setting("f_min_hz", *f_min_hz)?;
                let f1 = below_nyquist("f_max_hz", *f_max_hz, ts)?;
                if f1 < f0 || *tones == 0 {
                    return Err(IdentError::setting(
                        "f_max_hz",
                        f1,
                        "needs f_min_hz <= f_max_hz and at least one tone",
                    ));
                }
                let mut rng = ispkit_data::seed::rng(*seed);
                let m = Multisine {
                    tones: (0..*tones)
                        .map(|i| {
                            let x = if *tones == 1 {
                                0.0
                            } else {
                                i as f64 / (*tones - 1) as f64
                            };
                            Tone {
                                amplitude: 1.0,
                                frequency_hz: f0 * (f1 / f0).powf(x),
                                phase: TAU * rng.random::<f64>(),
                            }
                        })
                        .collect(),
                };
                let raw: Vec<f64> = (0..n).map(|k| m.value(t(k))).collect();
                let peak = raw.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let g = if peak > 0.0 { amplitude / peak } else { 0.0 };
                Ok(raw.into_iter().map(|v| v * g).collect())
            }
            Excitation::Chirp {
                amplitude,
                f_start_hz,
                f_end_hz,
                duration_s,
                sweep,
            } => {
                let a = positive_setting("amplitude", *amplitude)?;
                let f0 = below_nyquist("f_start_hz", *f_start_hz, ts)?;
                let f1 = below_nyquist("f_end_hz", *f_end_hz, ts)?;
                let d = positive_setting("duration_s", *duration_s)?;
                if *sweep == Sweep::Logarithmic && !(f0 > 0.0 && f1 > 0.0) {
                    return Err(IdentError::setting(
                        "f_start_hz",
                        f0,
                        "a logarithmic sweep needs positive start and end frequencies",
                    ));
                }
                Ok((0..n)
                    .map(|k| {
                        let tau = t(k) % d;
                        let phase = match sweep {
                            Sweep::Linear => TAU * (f0 * tau + 0.5 * (f1 - f0) / d * tau * tau),
                            Sweep::Logarithmic => {
                                let r = f1 / f0;
                                if (r - 1.0).abs() < 1e-12 {
                                    TAU * f0 * tau
                                } else {
                                    let beta = r.ln() / d;
                                    TAU * f0 * ((beta * tau).exp() - 1.0) / beta
                                }
                            }
                        };
                        a * phase.sin()
                    })
                    .collect())
            }
            Excitation::Prbs {
                amplitude,
                band_hz,
                seed,
            } => {
                let a = positive_setting("amplitude", *amplitude)?;
                let band = positive_setting("band_hz", *band_hz)?;
                below_nyquist("band_hz", band, ts)?;
                let hold = ((0.44 / (band * ts)).round() as usize).max(1);
                // Nonzero 15-bit start state from the seed.
                let mut state = (ispkit_data::seed::rng(*seed).random::<u32>() & 0x7fff) as u16;
                if state == 0 {
                    state = 1;
                }
                let mut out = Vec::with_capacity(n);
                let mut level = 0.0;
                for k in 0..n {
                    if k % hold == 0 {
                        let bit = ((state >> 14) ^ (state >> 13)) & 1;
                        state = ((state << 1) | bit) & 0x7fff;
                        level = if bit == 1 { a } else { -a };
                    }
                    out.push(level);
                }
                Ok(out)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eq20_peak_period_and_components() {
        assert!((eq20(0.0) - PI).abs() < 1e-15);
        for t in [0.3, 1.7, 4.2] {
            assert!((eq20(t) - eq20(t + 6.0)).abs() < 1e-12);
            assert!((eq20(t) - Multisine::eq20().value(t)).abs() < 1e-15);
        }
        // t = 1.5 s: cos(pi/2) = 0, cos(pi) = -1, cos(3pi/2) = 0 -> -pi/3.
        assert!((eq20(1.5) + PI / 3.0).abs() < 1e-14);
        let s = Excitation::Eq20.samples(1e-3, 3).unwrap();
        assert!((s[1] - eq20(1e-3)).abs() < 1e-18);
    }

    #[test]
    fn prbs_is_binary_periodic_and_seeded() {
        let p = Excitation::Prbs {
            amplitude: 2.0,
            band_hz: 44.0,
            seed: 7,
        };
        let x = p.samples(1e-3, 2000).unwrap();
        assert!(x.iter().all(|v| (v.abs() - 2.0).abs() < 1e-15));
        // Held 10 samples per bit.
        assert!(
            x.chunks(10)
                .all(|c| c.iter().all(|v| v.to_bits() == c[0].to_bits()))
        );
        assert_eq!(x, p.samples(1e-3, 2000).unwrap());
        let q = Excitation::Prbs {
            amplitude: 2.0,
            band_hz: 44.0,
            seed: 8,
        };
        assert_ne!(x, q.samples(1e-3, 2000).unwrap());
        // A maximum-length sequence is balanced: 16384 ones, 16383 zeros per period.
        let one = Excitation::Prbs {
            amplitude: 1.0,
            band_hz: 440.0,
            seed: 3,
        }
        .samples(1e-3, 32767)
        .unwrap();
        let sum: f64 = one.iter().sum();
        assert!((sum.abs() - 1.0).abs() < 1e-9, "{sum}");
        assert!(
            Excitation::Prbs {
                amplitude: 1.0,
                band_hz: 600.0,
                seed: 0
            }
            .samples(1e-3, 5)
            .is_err()
        );
    }

    #[test]
    fn chirp_and_multisine_respect_amplitude() {
        let c = Excitation::Chirp {
            amplitude: 1.5,
            f_start_hz: 0.1,
            f_end_hz: 20.0,
            duration_s: 5.0,
            sweep: Sweep::Logarithmic,
        };
        let x = c.samples(1e-3, 5000).unwrap();
        assert!(x.iter().all(|v| v.abs() <= 1.5));
        let m = Excitation::RandomPhaseMultisine {
            amplitude: 2.0,
            f_min_hz: 0.1,
            f_max_hz: 5.0,
            tones: 8,
            seed: 1,
        };
        let y = m.samples(1e-3, 10_000).unwrap();
        let peak = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!((peak - 2.0).abs() < 1e-12);
        let e = Excitation::Chirp {
            amplitude: 1.0,
            f_start_hz: 0.0,
            f_end_hz: 1.0,
            duration_s: 1.0,
            sweep: Sweep::Logarithmic,
        }
        .samples(1e-3, 10)
        .unwrap_err();
        assert!(e.to_string().contains("f_start_hz"), "{e}");
    }
}
