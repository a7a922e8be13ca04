//! Runs a CB-1 scenario many times (for profiling).
#![allow(clippy::unwrap_used)]
mod cb1_args;

fn main() {
    let (mode, n, e) = cb1_args::cb1_experiment();
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for k in 0..n {
        acc += e.run(k, false).isolation_percent;
    }
    let dt = t.elapsed().as_secs_f64();
    println!(
        "{mode}: {:.0} periods/s (mean isolation {})",
        (n as f64 * e.periods() as f64) / dt,
        acc / n as f64
    );
}
