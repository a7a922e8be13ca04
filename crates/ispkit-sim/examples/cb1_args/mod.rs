//! The arguments the CB-1 profiling examples share: `MODE N ...`, the mode
//! naming `scenarios/cb1-MODE.toml`.
#![allow(clippy::unwrap_used)]
use std::path::Path;

use ispkit_sim::experiment::Experiment;

/// Argument `nth` as a `T`, or `default` when absent or not a `T`.
pub fn arg<T: std::str::FromStr>(nth: usize, default: T) -> T {
    std::env::args()
        .nth(nth)
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

/// The mode (argument 1, default `pa`), the experiment count (argument 2,
/// default 100) and the experiment of `scenarios/cb1-MODE.toml`.
pub fn cb1_experiment() -> (String, u64, Experiment) {
    let mode = std::env::args().nth(1).unwrap_or_else(|| "pa".into());
    let n: u64 = arg(2, 100);
    let path = Path::new("scenarios").join(format!("cb1-{mode}.toml"));
    let s = ispkit_sim::scenario::Scenario::read(&path).unwrap();
    let e = Experiment::new(&s, Path::new("scenarios")).unwrap();
    (mode, n, e)
}
