//! The bias of a segmented simulation-error estimate from the noise of the
//! measured rates the segments start from.
//!
//! Every segment starts at a measured rate `w_s + e_s`. The estimate's
//! first-order displacement from the truth is the Newton step
//! `δ = -H⁻¹ Σ_k J_kᵀ r_k` (`H` the objective's Hessian, or `JᵀJ` where it
//! is not available: the caller passes the sandwich's bread), and both `J_k`
//! and `r_k` depend on `e_s`, so
//! `E[δ] = -H⁻¹ Σ_k E[J_k(e_s)ᵀ (ŵ_k(e_s) - w_k)] ≠ 0`: the reset noise
//! biases the estimate (the noise of the scored samples does not, it is
//! independent of `J`; on IDENT-1's replicates, noise on the scored samples
//! alone spreads the estimate seven to eight times less than noise on the
//! starts alone). The expectation over `e_s ~ N(0, σ²)`
//! is taken by the two-point rule `E[g(e)] ≈ (g(σ) + g(-σ))/2`, exact in
//! mean and variance, with the fitted model as the truth: its rate within
//! each segment simulated from a clean start (the model's own prediction of
//! it, from the previous segment's measured start). Cost: two pseudo-truth
//! simulations and two Jacobians, `2 n + 4` evaluations.

use super::SimulationError;
use super::kernel::Segment;
use crate::optimize::{JacobianMethod, jacobian, lm_normal_equations};

/// The first-order bias of the estimate `x` of `sim` (fitted parameters)
/// from reset noise of std `sigma`, given the inverse curvature `ainv`
/// (`H⁻¹` or `(JᵀJ)⁻¹`); and the number of evaluations spent.
pub(crate) fn reset_noise_bias(
    sim: &SimulationError,
    x: &[f64],
    sigma: f64,
    ainv: &[f64],
    relative_step: f64,
) -> (Vec<f64>, u64) {
    let p = x.len();
    let y = &sim.velocity;
    let n = y.len();
    let segs = &sim.segments;
    // Pass 1: from the measured starts, each segment extended to the next start.
    let ext: Vec<Segment> = segs
        .iter()
        .enumerate()
        .map(|(j, s)| {
            let end = s.start + s.periods;
            let periods = match segs.get(j + 1) {
                Some(next) if next.start > end && next.start < n => next.start - s.start,
                _ => s.periods,
            };
            Segment { periods, ..*s }
        })
        .collect();
    let r1 = sim.with_data(y.clone(), ext).residuals_vec(x);
    // Pass 2: the pseudo-truth, from the model's predictions of the starts.
    let mut starts = segs.clone();
    for j in 1..segs.len() {
        let s = segs[j].start;
        if !segs[j].score_start && s < n {
            starts[j].w0 = r1[s] + y[s];
        }
    }
    let r2 = sim.with_data(y.clone(), starts.clone()).residuals_vec(x);
    let mut truth: Vec<f64> = (0..n).map(|k| r2[k] + y[k]).collect();
    for s in &starts {
        if s.start < n && !s.score_start {
            truth[s.start] = s.w0;
        }
    }
    // The two-point rule over the reset noise, against the noise-free pseudo-truth.
    let mut g = vec![0.0; p];
    for sign in [1.0, -1.0] {
        let shifted: Vec<Segment> = starts
            .iter()
            .map(|s| Segment {
                w0: if s.score_start {
                    s.w0
                } else {
                    s.w0 + sign * sigma
                },
                ..*s
            })
            .collect();
        let world = sim.with_data(truth.clone(), shifted);
        let r = world.residuals_vec(x);
        let jac = jacobian(&world, x, &r, JacobianMethod::Forward { relative_step });
        let (_, gi) = lm_normal_equations(&jac, &r);
        for (a, b) in g.iter_mut().zip(gi) {
            *a += 0.5 * b;
        }
    }
    let bias = (0..p)
        .map(|k| -(0..p).map(|l| ainv[k * p + l] * g[l]).sum::<f64>())
        .collect();
    (bias, 2 * p as u64 + 4)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ident1;

    #[test]
    fn reset_noise_bias_predicts_the_replicates_mean_step() {
        // The mean Gauss-Newton step from the truth over replicates (what the
        // bias formula predicts) against the formula evaluated at the truth.
        let truth = ident1::from_si(&ident1::TRUTH_SI);
        let n = 12;
        let mut mean_gn = [0.0; 6];
        let mut formula = [0.0; 6];
        for seed in 1..=n {
            let data = ident1::replicate(seed).unwrap();
            let sim = ident1::problem(&data, ident1::objective()).unwrap();
            let r = sim.residuals_vec(&truth);
            let jac = jacobian(
                &sim,
                &truth,
                &r,
                JacobianMethod::Forward {
                    relative_step: 1e-2,
                },
            );
            let (a, g) = lm_normal_equations(&jac, &r);
            let ainv = crate::least_squares::spd_inverse(&a, 6).unwrap();
            let (b, _) = reset_noise_bias(&sim, &truth, 0.01, &ainv, 1e-2);
            for i in 0..6 {
                let d = -(0..6).map(|l| ainv[i * 6 + l] * g[l]).sum::<f64>();
                mean_gn[i] += d / truth[i] / n as f64;
                formula[i] += b[i] / truth[i] / n as f64;
            }
        }
        // Measured (12 seeded replicates), in % of each parameter: mean GN
        // step [0.29, 0.21, 0.03, -0.63, 0.14, -9.41], formula [0.23, 0.18,
        // -0.04, -0.33, 0.38, -7.19]. The formula predicts the one large
        // bias (the sixth parameter's, -9.4 %) in sign and to within 30 %,
        // and the small ones to within 0.4 points, the replicates' own
        // scatter at n = 12.
        let pct = |v: f64| 100.0 * v;
        for i in 0..5 {
            assert!(
                (pct(formula[i]) - pct(mean_gn[i])).abs() < 0.4,
                "parameter {i}: formula {:.3} %, replicates {:.3} %",
                pct(formula[i]),
                pct(mean_gn[i])
            );
        }
        let ratio = formula[5] / mean_gn[5];
        assert!(pct(mean_gn[5]) < -5.0, "{:.3} %", pct(mean_gn[5]));
        assert!((0.7..1.3).contains(&ratio), "ratio {ratio}");
    }
}
