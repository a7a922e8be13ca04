//! Section IV.F's statistics of the adaptive parameter `s0` over a run.

use super::S0Statistics;

/// Section IV.F's statistics of `s0`, accumulated one value at a time: the
/// memory of a run does not grow with its length. The mean is the plain sum
/// divided by the count (as [`s0_statistics`]); the spread is Welford's
/// running sum of squared deviations, `normalized_std = sqrt(M2 / n) /
/// |mean|` (the two-pass value within a few roundings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct S0Accumulator {
    n: u64,
    sum: f64,
    max: f64,
    min: f64,
    running_mean: f64,
    m2: f64,
}

impl Default for S0Accumulator {
    fn default() -> Self {
        S0Accumulator {
            n: 0,
            sum: 0.0,
            max: f64::NEG_INFINITY,
            min: f64::INFINITY,
            running_mean: 0.0,
            m2: 0.0,
        }
    }
}

impl S0Accumulator {
    /// Counts one value.
    #[inline]
    pub fn push(&mut self, v: f64) {
        self.n += 1;
        self.sum += v;
        self.max = self.max.max(v);
        self.min = self.min.min(v);
        let d = v - self.running_mean;
        self.running_mean += d / self.n as f64;
        self.m2 += d * (v - self.running_mean);
    }

    /// The statistics of the values so far; `None` before the first.
    pub fn statistics(&self) -> Option<S0Statistics> {
        if self.n == 0 {
            return None;
        }
        let n = self.n as f64;
        let mean = self.sum / n;
        Some(S0Statistics {
            max: self.max,
            min: self.min,
            range: self.max - self.min,
            mean,
            normalized_std: (self.m2 / n).sqrt() / mean.abs(),
        })
    }
}

/// Section IV.F's statistics of `s0`, in two passes over `values`.
pub fn s0_statistics(values: &[f64]) -> Option<S0Statistics> {
    if values.is_empty() {
        return None;
    }
    let n = values.len() as f64;
    let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = values.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v / mean - 1.0).powi(2)).sum::<f64>() / n;
    Some(S0Statistics {
        max,
        min,
        range: max - min,
        mean,
        normalized_std: var.sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streaming_s0_statistics_agree_with_two_passes() {
        // s0 near 0.3 with a small ripple and a slow trend, as in a run.
        let values: Vec<f64> = (0..200_000)
            .map(|k| {
                let t = f64::from(k) * 1e-3;
                0.3 + 0.01 * (7.0 * t).sin() + 1e-4 * t
            })
            .collect();
        let mut acc = S0Accumulator::default();
        assert!(acc.statistics().is_none());
        values.iter().for_each(|v| acc.push(*v));
        let a = acc.statistics().unwrap();
        let b = s0_statistics(&values).unwrap();
        assert_eq!(a.max.to_bits(), b.max.to_bits());
        assert_eq!(a.min.to_bits(), b.min.to_bits());
        assert_eq!(a.mean.to_bits(), b.mean.to_bits());
        let rel = (a.normalized_std - b.normalized_std).abs() / b.normalized_std;
        assert!(rel < 1e-10, "{} vs {}", a.normalized_std, b.normalized_std);
        // The accumulator holds six numbers whatever the count.
        assert!(std::mem::size_of::<S0Accumulator>() <= 48);
    }
}
