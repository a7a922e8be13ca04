//! Soak run: 10^8 control periods (27.8 h simulated at 1 kHz) of the paper
//! platform (`scenarios/paper-platform.toml`: LuGre friction with four
//! sub-movements, structural mode, current loop and motor, cable and
//! imbalance, follow-up loop, real gyro and resolvers with noise and
//! quantization, tracking-loop rate estimates) with every block on: MRAC
//! with the observer of Eq. (18), NFFCS with the identified compensator
//! (`paper-platform-model.toml`), notch, supervisor.
//!
//! Reports the isolation (Eq. (1)) over the first and the last simulated hour,
//! the number of periods with a non-finite controller output, the
//! supervisor's fallbacks, the throughput, and the peak resident memory
//! (`VmHWM`) after setup, after the first hour and at the end: a run's memory
//! must not grow with its length.
//!
//! One change to the scenario: its friction drift (`environment.
//! friction_drift_std`) is a linear trend meant for runs of seconds, which
//! over a day would scale the friction by hundreds; the soak runs without it
//! (the experiment's other environment draws are kept).
//!
//! `cargo bench -p ispkit-sim --bench soak [-- PERIODS]`; CI only builds it.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;
use std::time::Instant;

use ispkit_core::controller::Mode;
use ispkit_sim::experiment::{CHANNELS, Experiment, Row};
use ispkit_sim::scenario::Scenario;

const HOUR: f64 = 3600.0;

/// A process's memory figure from `/proc/self/status`, kB (0 if unavailable).
fn status_kb(key: &str) -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1))
                .and_then(|v| v.parse().ok())
        })
        .unwrap_or(0)
}

/// `max |w1|` and `max |w|` over a window: Eq. (1).
#[derive(Default)]
struct Window {
    w1: f64,
    w: f64,
    samples: u64,
}

impl Window {
    fn offer(&mut self, w1: f64, w: f64) {
        self.w1 = self.w1.max(w1.abs());
        self.w = self.w.max(w.abs());
        self.samples += 1;
    }
    fn percent(&self) -> f64 {
        100.0 * self.w1 / self.w
    }
}

fn main() {
    let periods: f64 = std::env::args()
        .skip(1)
        .find_map(|a| a.parse().ok())
        .unwrap_or(1e8);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-platform.toml");
    let mut s = Scenario::read(&path).unwrap();
    s.name = "paper-platform-soak".into();
    s.controller.mode = Mode::Mrac;
    s.controller.supervisor.enabled = true;
    s.environment.friction_drift_std = 0.0;
    let ts = s.timing.ts;
    s.timing.duration = periods * ts;
    let e = Experiment::new(&s, path.parent().unwrap()).unwrap();
    let n = e.periods();
    let duration = n as f64 * ts;
    let first = (s.metric.settle, s.metric.settle + HOUR);
    let last = (duration - HOUR, duration);
    let col = |name: &str| CHANNELS.iter().position(|c| c.0 == name).unwrap();
    let (t_col, w_col, w1_col, fb_col) = (col("t"), col("w"), col("w1"), col("fallback"));
    let outputs: Vec<usize> = ["v", "u", "ff", "w_obs", "s0", "gain", "fallback"]
        .iter()
        .map(|c| col(c))
        .collect();
    let (mut first_w, mut last_w) = (Window::default(), Window::default());
    // Every whole hour after the settling time, to see where the extremes are.
    let mut hours: Vec<Window> = (0..((duration - first.0) / HOUR) as usize)
        .map(|_| Window::default())
        .collect();
    let mut non_finite = 0u64;
    let mut fallbacks = 0u64;
    let mut was_fallback = false;
    let mut k = 0usize;
    let tenth = (n / 10).max(1);
    let mut hwm_first_hour = 0;
    let hwm_setup = status_kb("VmHWM:");
    eprintln!(
        "soak: {n} periods ({:.1} h simulated) of {}; VmHWM after setup {hwm_setup} kB",
        duration / HOUR,
        s.name
    );
    let start = Instant::now();
    let result = e.run_observed(0, |row: &Row| {
        let t = row[t_col];
        if (first.0..first.1).contains(&t) {
            first_w.offer(row[w1_col], row[w_col]);
        }
        if (last.0..last.1).contains(&t) {
            last_w.offer(row[w1_col], row[w_col]);
        }
        if t >= first.0
            && let Some(h) = hours.get_mut(((t - first.0) / HOUR) as usize)
        {
            h.offer(row[w1_col], row[w_col]);
        }
        if outputs.iter().any(|&c| !row[c].is_finite()) {
            non_finite += 1;
        }
        let fb = row[fb_col] > 0.0;
        if fb && !was_fallback {
            fallbacks += 1;
        }
        was_fallback = fb;
        k += 1;
        if k as f64 * ts >= first.1 && hwm_first_hour == 0 {
            hwm_first_hour = status_kb("VmHWM:");
        }
        if k.is_multiple_of(tenth) {
            eprintln!(
                "  {:3.0} %: t = {:.0} s, {:.2} M periods/s",
                100.0 * k as f64 / n as f64,
                t,
                k as f64 / start.elapsed().as_secs_f64() / 1e6
            );
        }
    });
    let secs = start.elapsed().as_secs_f64();
    let hwm_end = status_kb("VmHWM:");
    println!(
        "soak of {} ({} periods, {:.2} h simulated)",
        s.name,
        n,
        duration / HOUR
    );
    println!(
        "  throughput            {:.3} M periods/s ({secs:.1} s)",
        n as f64 / secs / 1e6
    );
    println!(
        "  isolation, first hour {:.4} %  ({} samples, t in [{}, {}) s)",
        first_w.percent(),
        first_w.samples,
        first.0,
        first.1
    );
    println!(
        "  isolation, last hour  {:.4} %  ({} samples, t in [{}, {}) s)",
        last_w.percent(),
        last_w.samples,
        last.0,
        last.1
    );
    println!(
        "  isolation, whole run  {:.4} %  (from {} s)",
        result.isolation_percent, result.settle_s
    );
    let per_hour: Vec<f64> = hours.iter().map(Window::percent).collect();
    let (lo, hi) =
        per_hour
            .iter()
            .enumerate()
            .fold(((0, f64::INFINITY), (0, 0.0f64)), |(lo, hi), (i, &x)| {
                (
                    if x < lo.1 { (i, x) } else { lo },
                    if x > hi.1 { (i, x) } else { hi },
                )
            });
    println!(
        "  isolation per hour    {} hours: best {:.4} % (hour {}), worst {:.4} % (hour {}), median {:.4} %",
        per_hour.len(),
        lo.1,
        lo.0,
        hi.1,
        hi.0,
        {
            let mut v = per_hour.clone();
            v.sort_by(f64::total_cmp);
            v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
        }
    );
    println!("  periods with a non-finite controller output: {non_finite}");
    println!(
        "  supervisor fallbacks: {fallbacks}; voltage at its bound {:.4} % of periods",
        100.0 * result.saturated_fraction
    );
    if let Some(s0) = result.s0 {
        println!(
            "  s0 over the run: mean {:.4}, min {:.4}, max {:.4}",
            s0.mean, s0.min, s0.max
        );
    }
    println!(
        "  peak resident memory (VmHWM): {hwm_setup} kB after setup, {hwm_first_hour} kB after the first hour, {hwm_end} kB at the end"
    );
}
