//! The friction a velocity-loop record implies, by the model's inverse,
//! binned by rate per half-plane of the gimbal angle: the data a friction
//! fit is drawn against (the reproduce report's and `identify`'s).

use crate::plot::Series;

/// Fewest samples of a bin that is drawn.
pub const MIN_BIN: usize = 5;

/// One bin of the record's friction.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionBin {
    /// The right half-plane (theta2 > 0).
    pub right: bool,
    /// Centre of the bin, deg/s.
    pub w_deg_s: f64,
    /// Mean friction torque in the bin, N m.
    pub torque: f64,
    /// Samples in the bin.
    pub samples: usize,
}

/// The friction the velocity-loop model implies at each step of a record,
/// from `w(k) = a w(k-1) + b [v(k-1-d) - Tf(w(k-1), theta(k-1)) / Ke]`:
/// `Tf = Ke (v(k-1-d) - (w(k) - a w(k-1)) / b)`, averaged per half-plane
/// in bins of `bin_deg_s` of `w(k-1)` (deg/s) within `±reach_deg_s`; bins
/// of fewer than [`MIN_BIN`] samples, and non-finite samples, are left out.
#[allow(clippy::too_many_arguments)] // the record's three signals, the model and the binning
pub fn measured_friction(
    n: usize,
    w: &[f64],
    v: &[f64],
    theta: &[f64],
    lin: &ispkit_sim::model::LinearPart,
    delay: usize,
    reach_deg_s: f64,
    bin_deg_s: f64,
) -> Vec<FrictionBin> {
    use std::collections::BTreeMap;
    let n = n.min(w.len()).min(v.len()).min(theta.len());
    if lin.b == 0.0 || !lin.b.is_finite() || !bin_deg_s.is_finite() || bin_deg_s <= 0.0 {
        return Vec::new();
    }
    let mut bins: BTreeMap<(bool, i64), (f64, usize)> = BTreeMap::new();
    for k in (delay + 1)..n {
        let w0 = w[k - 1];
        let tf = lin.ke * (v[k - 1 - delay] - (w[k] - lin.a * w0) / lin.b);
        if !tf.is_finite() || !w0.is_finite() || w0.abs() > reach_deg_s {
            continue;
        }
        let bin = (w0 / bin_deg_s).floor() as i64;
        let e = bins.entry((theta[k - 1] > 0.0, bin)).or_insert((0.0, 0));
        e.0 += tf;
        e.1 += 1;
    }
    bins.into_iter()
        .filter(|(_, (_, count))| *count >= MIN_BIN)
        .map(|((right, bin), (sum, count))| FrictionBin {
            right,
            w_deg_s: (bin as f64 + 0.5) * bin_deg_s,
            torque: sum / count as f64,
            samples: count,
        })
        .collect()
}

/// The mean of `(rate, friction)` samples in bins of `bin_deg_s` within
/// `±reach_deg_s`, as (bin centre, mean friction); bins of fewer than
/// [`MIN_BIN`] samples, and non-finite samples, are left out.
pub fn binned_means(
    samples: impl Iterator<Item = (f64, f64)>,
    reach_deg_s: f64,
    bin_deg_s: f64,
) -> Vec<(f64, f64)> {
    use std::collections::BTreeMap;
    if !bin_deg_s.is_finite() || bin_deg_s <= 0.0 {
        return Vec::new();
    }
    let mut bins: BTreeMap<i64, (f64, usize)> = BTreeMap::new();
    for (w, f) in samples {
        if !w.is_finite() || !f.is_finite() || w.abs() > reach_deg_s {
            continue;
        }
        let e = bins
            .entry((w / bin_deg_s).floor() as i64)
            .or_insert((0.0, 0));
        e.0 += f;
        e.1 += 1;
    }
    bins.into_iter()
        .filter(|(_, (_, count))| *count >= MIN_BIN)
        .map(|(bin, (sum, count))| ((bin as f64 + 0.5) * bin_deg_s, sum / count as f64))
        .collect()
}

/// The three series of one half-plane of a friction figure, in `colour`:
/// the fit's 95 % band (`lo`, `hi`) and curve `fit` over the rates `ws`
/// (deg/s), and the record's binned means `measured` of that half-plane
/// (`right`: theta > 0).
pub fn half_plane_series(
    name: &str,
    colour: usize,
    right: bool,
    ws: &[f64],
    fit: &[f64],
    (lo, hi): (&[f64], &[f64]),
    measured: &[FrictionBin],
) -> [Series; 3] {
    let (bw, bt): (Vec<f64>, Vec<f64>) = measured
        .iter()
        .filter(|b| b.right == right)
        .map(|b| (b.w_deg_s, b.torque))
        .unzip();
    [
        Series::band(&format!("{name}: 95 % band"), ws, lo, hi).coloured(colour),
        Series::line(&format!("{name}: fit"), ws, fit).coloured(colour),
        Series::points(&format!("{name}: record, binned"), &bw, &bt).coloured(colour),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A record made by the model itself with a known friction per
    /// half-plane gives that friction back in every bin: 0.3 N m on the
    /// left, 0.5 N m on the right, whatever the rate.
    #[test]
    fn the_records_friction_is_the_models_inverse() {
        let lin = ispkit_sim::model::LinearPart {
            a: 0.98,
            b: 0.012,
            ke: 0.6,
        };
        let delay = 2;
        let n = 20_000;
        let mut w = vec![0.0; n];
        let v: Vec<f64> = (0..n).map(|k| 2.0 * (k as f64 * 0.002).sin()).collect();
        let theta: Vec<f64> = (0..n)
            .map(|k| if (k / 3000) % 2 == 0 { -1.0 } else { 1.0 })
            .collect();
        for k in 1..n {
            let tf = if theta[k - 1] > 0.0 { 0.5 } else { 0.3 };
            let drive = if k > delay { v[k - 1 - delay] } else { 0.0 };
            w[k] = lin.a * w[k - 1] + lin.b * (drive - tf / lin.ke);
        }
        let bins = measured_friction(n, &w, &v, &theta, &lin, delay, 4.0, 0.2);
        assert!(bins.len() > 10, "{} bins", bins.len());
        for b in &bins {
            let truth = if b.right { 0.5 } else { 0.3 };
            assert!((b.torque - truth).abs() < 1e-9, "{b:?}");
            assert!(b.samples >= MIN_BIN && b.w_deg_s.abs() <= 4.0 + 0.2);
        }
        assert!(bins.iter().any(|b| b.right) && bins.iter().any(|b| !b.right));
        // No gain, no inverse.
        let flat = ispkit_sim::model::LinearPart { b: 0.0, ..lin };
        assert!(measured_friction(n, &w, &v, &theta, &flat, delay, 4.0, 0.2).is_empty());
    }

    /// Samples on the line f = 2 w, ten per bin of 1: each bin's mean is
    /// the line at the bin's mean rate; a bin of fewer than MIN_BIN samples
    /// and a non-finite sample are left out.
    #[test]
    fn binned_means_average_each_bin() {
        let mut s: Vec<(f64, f64)> = (0..40)
            .map(|i| {
                let w = -2.0 + 0.1 * f64::from(i) + 0.05;
                (w, 2.0 * w)
            })
            .collect();
        s.push((3.5, 1.0)); // alone in its bin
        s.push((f64::NAN, 1.0));
        let bins = binned_means(s.into_iter(), 4.0, 1.0);
        assert_eq!(bins.len(), 4, "{bins:?}");
        for (centre, mean) in bins {
            assert!((mean - 2.0 * centre).abs() < 1e-9, "{centre} {mean}");
        }
    }
}
