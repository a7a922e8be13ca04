//! Coverage of the 24-parameter velocity-loop fit's 95 % intervals, checked
//! on parametric replicates of a record: the record is fitted once (the
//! closed-loop replay of its reference through the known PI and notch); the
//! fitted model, replayed in that loop, is then the truth, and each replicate
//! is its response plus the fit's own residuals resampled in circular blocks
//! of the intervals' cluster length (so the residuals' correlation and level
//! are the record's). Each replicate is refitted at the record's delay, and
//! each interval is checked for containing the truth. Parameters the record
//! does not identify get their whole range and are counted apart.
//!
//! `cargo run --release -p ispkit-paper --example velocity_loop_coverage -- RECORD.csv SCENARIO.toml [N]`
//!
//! RECORD.csv: `velocity-loop-identification.csv` of `ispkit reproduce --out`
//! (`reference`, `w1_gyro`, `v`, `theta2`); SCENARIO.toml: the platform it
//! was taken on (its `[controller.pi]`, `[controller.notch]`, `plant.ke`,
//! `timing.ts`).

use std::path::Path;

use ispkit_ident::velocity_loop::{
    SimulationSettings, VelocityLoopData, closed_loop_response, fit_simulation,
};
use rand::RngExt as _;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (Some(record), Some(scenario)) = (args.first(), args.get(1)) else {
        return Err("usage: velocity_loop_coverage RECORD.csv SCENARIO.toml [N]".into());
    };
    let n: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let s = ispkit_sim::scenario::Scenario::read(Path::new(scenario))?;
    let ts = s.timing.ts;
    let table = ispkit_sim::Table::read_csv(Path::new(record))?;
    let data = VelocityLoopData {
        v: table.column("v")?.to_vec(),
        w: table.column("w1_gyro")?.to_vec(),
        theta: table.column("theta2")?.to_vec(),
        ke: s.plant.ke,
        ts,
    };
    let known = ispkit_paper::velocity_loop::known_loop(
        &s.controller,
        ts,
        table.column("reference")?.to_vec(),
        data.theta.first().copied().unwrap_or(0.0),
    )?;
    // As `ispkit reproduce` fits it.
    let settings = SimulationSettings {
        max_delay: 2,
        evaluations: 8000,
        ..SimulationSettings::default()
    };
    let t0 = std::time::Instant::now();
    let first = fit_simulation(&data, Some(&known), None, &settings)?;
    let first_seconds = t0.elapsed().as_secs_f64();
    let model = first.fit.model.ok_or("the fit gives no model")?;
    let truth: Vec<(String, f64)> = first.fit.parameters.clone();
    let response = closed_loop_response(&model, &known, &data.w, ts, first.delay);
    let residual: Vec<f64> = data.w.iter().zip(&response).map(|(w, m)| w - m).collect();
    println!(
        "record: RMSE {:.5} deg/s, delay {}, {:.1} s; {} replicates, residual blocks of {} periods",
        first.rmse, first.delay, first_seconds, n, settings.cluster
    );
    let len = residual.len();
    let block = settings.cluster.clamp(1, len);
    let per = vec![0u32; truth.len()];
    let (mut hits, mut whole) = (per.clone(), per);
    let mut seconds = Vec::new();
    for seed in 1..=n {
        let mut rng = ispkit_sim::environment::rng(seed);
        let mut w = Vec::with_capacity(len);
        while w.len() < len {
            let start = rng.random_range(0..len);
            for k in 0..block.min(len - w.len()) {
                let i = w.len();
                w.push(response[i] + residual[(start + k) % len]);
            }
        }
        let rep = VelocityLoopData { w, ..data.clone() };
        let t0 = std::time::Instant::now();
        let fit = fit_simulation(
            &rep,
            Some(&known),
            None,
            &SimulationSettings {
                delay: Some(first.delay),
                seed,
                ..settings
            },
        )?;
        seconds.push(t0.elapsed().as_secs_f64());
        let mut missed = Vec::new();
        for (i, ((name, t), iv)) in truth.iter().zip(&fit.fit.ci95).enumerate() {
            let unidentified = fit
                .warnings
                .iter()
                .any(|w| w.contains(&format!("`{name}`")));
            if unidentified {
                whole[i] += 1;
            }
            if iv[0] <= *t && *t <= iv[1] {
                hits[i] += 1;
            } else {
                missed.push(name.as_str());
            }
        }
        eprintln!(
            "replicate {seed}: RMSE {:.5}, {:.1} s, missed: {}",
            fit.rmse,
            seconds.last().copied().unwrap_or(0.0),
            if missed.is_empty() {
                "none".to_owned()
            } else {
                missed.join(", ")
            }
        );
    }
    println!(
        "{:>22}  {:>12}  coverage  (replicates with the whole range)",
        "parameter", "truth"
    );
    for (i, (name, t)) in truth.iter().enumerate() {
        println!(
            "{name:>22}  {t:>12.5e}  {:5.1} %  ({})",
            100.0 * f64::from(hits[i]) / n as f64,
            whole[i]
        );
    }
    let identified: Vec<usize> = (0..truth.len()).filter(|i| whole[*i] == 0).collect();
    let mean = identified.iter().map(|i| f64::from(hits[*i])).sum::<f64>()
        / (identified.len().max(1) as f64 * n as f64);
    seconds.sort_by(f64::total_cmp);
    println!(
        "mean coverage of the {} parameters identified in every replicate: {:.1} %; median fit {:.1} s",
        identified.len(),
        100.0 * mean,
        seconds.get(seconds.len() / 2).copied().unwrap_or(f64::NAN)
    );
    Ok(())
}
