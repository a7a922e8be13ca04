//! Signal conditioning for equation-error fits: zero-phase low-pass
//! filtering, central differences and decimation.
//!
//! Differentiating a measured rate amplifies its noise by `1/Ts` (a gyro's
//! 0.01 deg/s at 1 kHz becomes 14 deg/s² of acceleration noise), so the
//! acceleration of a least-squares friction fit is taken from a low-passed
//! rate. The filter runs forward and backward (`filtfilt`), so it shifts no
//! phase: the filtered rate stays aligned with the torque it is regressed on.

use crate::error::IdentError;

/// Second-order Butterworth low-pass by the bilinear transform with
/// prewarping: `H(z) = (b0 + b1 z⁻¹ + b2 z⁻²) / (1 + a1 z⁻¹ + a2 z⁻²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    b: [f64; 3],
    a: [f64; 2],
}

impl Butterworth2 {
    /// The low-pass with cutoff `cutoff_hz` (−3 dB) at sample time `ts` (s).
    ///
    /// Errors if the cutoff is not in `(0, 0.5/ts)` (below Nyquist).
    pub fn new(cutoff_hz: f64, ts: f64) -> Result<Self, IdentError> {
        let ts = crate::error::check_ts(ts)?;
        let nyquist = 0.5 / ts;
        if !(cutoff_hz > 0.0 && cutoff_hz < nyquist) {
            return Err(IdentError::setting(
                "cutoff_hz",
                crate::error::Num(cutoff_hz),
                format!("must be in (0, {nyquist}) Hz, below the Nyquist frequency"),
            ));
        }
        let k = (std::f64::consts::PI * cutoff_hz * ts).tan();
        let s2 = std::f64::consts::SQRT_2;
        let norm = 1.0 / (1.0 + s2 * k + k * k);
        let b0 = k * k * norm;
        Ok(Butterworth2 {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - s2 * k + k * k) * norm],
        })
    }

    /// Filters `x` causally (transposed direct form II), the state started at
    /// rest at the level `x[0]` (so a constant passes unchanged).
    pub fn filter(&self, x: &[f64]) -> Vec<f64> {
        let [b0, b1, b2] = self.b;
        let [a1, a2] = self.a;
        let x0 = x.first().copied().unwrap_or(0.0);
        // Steady state for a constant input x0 (unit DC gain): y = x0.
        let mut z1 = x0 - b0 * x0;
        let mut z2 = b2 * x0 - a2 * x0;
        x.iter()
            .map(|&xi| {
                let y = b0 * xi + z1;
                z1 = b1 * xi - a1 * y + z2;
                z2 = b2 * xi - a2 * y;
                y
            })
            .collect()
    }

    /// Zero-phase filtering: forward, then backward, of `x` extended at both
    /// ends by odd reflection (`2 x[0] - x[i]`) over `pad` samples, to keep
    /// the edges free of start-up transients. The magnitude response is
    /// `|H|²` (−6 dB at the cutoff), the phase zero.
    pub fn filtfilt(&self, x: &[f64], pad: usize) -> Vec<f64> {
        let n = x.len();
        if n == 0 {
            return Vec::new();
        }
        let pad = pad.min(n - 1);
        let mut ext = Vec::with_capacity(n + 2 * pad);
        let (first, last) = (x[0], x[n - 1]);
        ext.extend((1..=pad).rev().map(|i| 2.0 * first - x[i]));
        ext.extend_from_slice(x);
        ext.extend((1..=pad).map(|i| 2.0 * last - x[n - 1 - i]));
        let mut y = self.filter(&ext);
        y.reverse();
        let mut z = self.filter(&y);
        z.reverse();
        z[pad..pad + n].to_vec()
    }
}

/// Zero-phase low-pass of `x` (sample time `ts`, cutoff `cutoff_hz`): a
/// second-order Butterworth run forward and backward, padded at each end by
/// three time constants of the filter (`3 / (cutoff ts)` samples, at most the
/// record).
pub fn zero_phase_lowpass(x: &[f64], cutoff_hz: f64, ts: f64) -> Result<Vec<f64>, IdentError> {
    let f = Butterworth2::new(cutoff_hz, ts)?;
    let pad = (3.0 / (cutoff_hz * ts)).ceil() as usize;
    Ok(f.filtfilt(x, pad))
}

/// Central differences `(x[k+1] - x[k-1]) / (2 ts)`, one-sided at the ends.
pub fn central_difference(x: &[f64], ts: f64) -> Vec<f64> {
    let n = x.len();
    if n < 2 {
        return vec![0.0; n];
    }
    (0..n)
        .map(|k| {
            if k == 0 {
                (x[1] - x[0]) / ts
            } else if k == n - 1 {
                (x[n - 1] - x[n - 2]) / ts
            } else {
                (x[k + 1] - x[k - 1]) / (2.0 * ts)
            }
        })
        .collect()
}

/// Every `factor`-th sample of `x`, starting with the first. Low-pass first
/// (for example with [`zero_phase_lowpass`] below `0.5 / (factor ts)`), or
/// the discarded band aliases.
pub fn decimate(x: &[f64], factor: usize) -> Vec<f64> {
    x.iter().step_by(factor.max(1)).copied().collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn butterworth_has_unit_dc_gain_and_minus_3db_at_the_cutoff() {
        let ts = 1e-3;
        let f = Butterworth2::new(50.0, ts).unwrap();
        let dc = f.b.iter().sum::<f64>() / (1.0 + f.a[0] + f.a[1]);
        assert!((dc - 1.0).abs() < 1e-14);
        // |H(e^{jw})| at the cutoff = 1/sqrt(2) (prewarped bilinear).
        let w = 2.0 * PI * 50.0 * ts;
        let z = |k: f64| (-(k * w)).sin_cos();
        let (s1, c1) = z(1.0);
        let (s2, c2) = z(2.0);
        let num = (
            f.b[0] + f.b[1] * c1 + f.b[2] * c2,
            f.b[1] * s1 + f.b[2] * s2,
        );
        let den = (1.0 + f.a[0] * c1 + f.a[1] * c2, f.a[0] * s1 + f.a[1] * s2);
        let mag = (num.0.hypot(num.1)) / (den.0.hypot(den.1));
        assert!(
            (mag - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12,
            "{mag}"
        );
        assert!(Butterworth2::new(600.0, ts).is_err());
        assert!(Butterworth2::new(10.0, 0.0).is_err());
    }

    #[test]
    fn filtfilt_has_no_phase_lag() {
        // A 1 Hz sine through a 20 Hz zero-phase low-pass: gain |H|^2 ~ 1, no lag.
        let ts = 1e-3;
        let x: Vec<f64> = (0..4000)
            .map(|k| (2.0 * PI * k as f64 * ts).sin())
            .collect();
        let y = zero_phase_lowpass(&x, 20.0, ts).unwrap();
        let mid = &y[1000..3000];
        let err = mid
            .iter()
            .zip(&x[1000..3000])
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < 1e-5, "{err}");
        // A constant passes exactly, edges included.
        let c = zero_phase_lowpass(&[2.5; 100], 5.0, ts).unwrap();
        assert!(c.iter().all(|v| (v - 2.5).abs() < 1e-12));
    }

    #[test]
    fn central_difference_is_exact_on_a_parabola() {
        let ts = 0.1;
        let x: Vec<f64> = (0..10).map(|k| (k as f64 * ts).powi(2)).collect();
        let d = central_difference(&x, ts);
        for (k, dk) in d.iter().enumerate().take(9).skip(1) {
            assert!((dk - 2.0 * k as f64 * ts).abs() < 1e-12);
        }
        assert_eq!(decimate(&[1.0, 2.0, 3.0, 4.0, 5.0], 2), vec![1.0, 3.0, 5.0]);
    }
}

/// The std of white measurement noise on a smooth signal, from its second
/// differences `d_k = x_{k+1} - 2 x_k + x_{k-1}` (variance `6 σ²` for white
/// noise, while a smooth signal contributes `x'' ts²`, negligible at a fast
/// sample rate): `σ = 1.4826 MAD(d) / √6`. The median absolute deviation
/// ignores the few large differences of a stick-slip transient.
pub fn noise_std(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let mut d: Vec<f64> = x.windows(3).map(|w| w[2] - 2.0 * w[1] + w[0]).collect();
    let med = median(&mut d);
    let mut dev: Vec<f64> = d.iter().map(|v| (v - med).abs()).collect();
    1.482_602_218_505_602 * median(&mut dev) / 6f64.sqrt()
}

fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

#[cfg(test)]
mod noise_tests {
    use super::*;
    use rand::RngExt as _;

    #[test]
    fn noise_std_recovers_white_noise_on_a_smooth_signal() {
        let mut rng = ispkit_data::seed::rng(11);
        let x: Vec<f64> = (0..20_000)
            .map(|k| {
                let z: f64 = rng.sample(rand_distr::StandardNormal);
                3.0 * (k as f64 * 1e-3).sin() + 0.01 * z
            })
            .collect();
        let s = noise_std(&x);
        assert!((s / 0.01 - 1.0).abs() < 0.03, "{s}");
        assert!(noise_std(&[1.0, 2.0, 3.0, 4.0]) < 1e-15);
    }
}
