//! Coverage of IDENT-1's 95 % intervals on simulated replicates of the
//! record: the CB-1 PI closed loop regenerated with fresh gyro-noise draws
//! (seeds 1..=N), each replicate fitted as the shipped record is, counting
//! how often each interval contains the truth. Also reports the estimator's
//! bias and spread over the replicates, the mean of the fit's own bias
//! estimate, and the coverage of the other interval constructions (the
//! Hessian sandwich alone, bias-shifted).
//!
//! `cargo run --release -p ispkit-ident --example ident1_coverage [N]`

use ispkit_ident::ident1;
use ispkit_ident::uncertainty::t95;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(40);
    let truth = ident1::from_si(&ident1::TRUTH_SI);
    let q = t95(239.0);
    let names = [
        "reported (bias-aware)",
        "sandwich",
        "sandwich, bias-shifted",
        "bias-shifted and widened",
    ];
    let mut hits = [[0u32; 6]; 4];
    let mut half = [[0.0f64; 6]; 4];
    let mut est: Vec<[f64; 6]> = Vec::new();
    let mut bias_estimate = [0.0f64; 6];
    let mut seconds = Vec::new();
    let mut rmse = Vec::new();
    for seed in 1..=n {
        let data = ident1::replicate(seed)?;
        let fit = ident1::fit(&data)?;
        let r = &fit.report;
        let se = &fit.standard_errors;
        let b = fit.bias.clone().unwrap_or_else(|| vec![0.0; 6]);
        let mut e = [0.0; 6];
        for i in 0..6 {
            let x = r.parameters[i].1;
            let ivs = [
                r.ci95[i].1,
                [x - q * se[i], x + q * se[i]],
                [x - b[i] - q * se[i], x - b[i] + q * se[i]],
                {
                    let h = q * (se[i] * se[i] + b[i] * b[i]).sqrt();
                    [x - b[i] - h, x - b[i] + h]
                },
            ];
            for (k, iv) in ivs.iter().enumerate() {
                if iv[0] <= truth[i] && truth[i] <= iv[1] {
                    hits[k][i] += 1;
                }
                half[k][i] += (iv[1] - iv[0]) / 2.0 / truth[i] / n as f64;
            }
            e[i] = x / truth[i] - 1.0;
            bias_estimate[i] += b[i] / truth[i] / n as f64;
        }
        rmse.push(r.rmse);
        seconds.push(r.seconds);
        est.push(e);
        eprintln!(
            "seed {seed}: rmse {:.6} {:.2} s, errors % {:?}",
            r.rmse,
            r.seconds,
            e.map(|v| (v * 1e4).round() / 1e2)
        );
    }
    println!(
        "IDENT-1 replicates: {n} fresh noise draws of the CB-1 PI closed loop (std {} deg/s)",
        ident1::NOISE_STD
    );
    println!(
        "{:>18}  {:>8} {:>8} {:>9}   coverage (mean half-width) of the 95 % intervals",
        "", "bias", "sd", "est. bias"
    );
    for (i, name) in ident1::NAMES.iter().enumerate() {
        let m = est.iter().map(|e| e[i]).sum::<f64>() / n as f64;
        let sd =
            (est.iter().map(|e| (e[i] - m) * (e[i] - m)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
        let cov: Vec<String> = (0..4)
            .map(|k| {
                format!(
                    "{:5.1} % ({:6.3} %)",
                    100.0 * f64::from(hits[k][i]) / n as f64,
                    100.0 * half[k][i]
                )
            })
            .collect();
        println!(
            "{name:>18}: {:+7.3} % {:7.3} % {:+7.3} %   {}",
            100.0 * m,
            100.0 * sd,
            100.0 * bias_estimate[i],
            cov.join("  ")
        );
    }
    println!("interval constructions, in order: {}", names.join(" | "));
    let m = rmse.iter().sum::<f64>() / n as f64;
    let mut s = seconds.clone();
    s.sort_by(f64::total_cmp);
    println!(
        "mean RMSE {m:.6} deg/s; median fit time {:.3} s",
        s[s.len() / 2]
    );
    Ok(())
}
