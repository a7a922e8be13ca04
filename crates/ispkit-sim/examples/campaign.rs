//! A campaign of repeated experiments, as Section IV.D runs ten per
//! controller: the CB-1 plant under RLS-MRAC, each experiment with its own
//! seed, friction and motor-constant draw and turbulence phase. The results
//! are the same, bit for bit, on one thread and on every core.
//!
//! ```sh
//! cargo run --release -p ispkit-sim --example campaign
//! ```

use std::path::Path;

use ispkit_sim::campaign::{Shard, run_campaign};
use ispkit_sim::experiment::Experiment;
use ispkit_sim::scenario::Scenario;

fn main() -> Result<(), ispkit_sim::SimError> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut scenario = Scenario::read(&dir.join("cb1-rls.toml"))?;
    // What changes from one experiment to the next (relative std).
    scenario.environment.friction_scale_std = 0.1;
    scenario.environment.ke_scale_std = 0.05;
    scenario.environment.random_turbulence_phase = true;
    scenario.experiments.seed = 2026;
    let experiment = Experiment::new(&scenario, &dir)?;

    let campaign = |threads| run_campaign(&experiment, 10, Shard::WHOLE, threads, false, &|_| {});
    let result = campaign(None)?;
    println!("experiment  friction x  Ke x   isolation %   s0 range");
    for r in &result.experiments {
        println!(
            "{:>10}  {:>10.3}  {:>4.3}  {:>11.4}   {:.3e}",
            r.index,
            r.environment.friction_scale,
            r.environment.ke_scale,
            r.isolation_percent,
            r.s0.map_or(f64::NAN, |s| s.range)
        );
    }
    println!(
        "mean {:.4} %, std {:.4} percentage points",
        result.isolation_percent, result.isolation_std
    );
    let single = campaign(Some(1))?;
    println!(
        "one thread gives the same results: {}",
        single.experiments == result.experiments
    );
    Ok(())
}
