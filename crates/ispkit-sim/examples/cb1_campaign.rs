//! Times a CB-1 campaign on 1 and 2 threads (for profiling; the criterion
//! bench `cb1` is the reference measurement).
#![allow(clippy::unwrap_used)]
mod cb1_args;

use ispkit_sim::campaign::{Shard, run_campaign};

fn main() {
    let (mode, n, e) = cb1_args::cb1_experiment();
    let repeats: usize = cb1_args::arg(3, 3);
    for threads in [1usize, 2] {
        let mut best = f64::INFINITY;
        let mut iso = 0.0;
        for _ in 0..repeats {
            let t = std::time::Instant::now();
            let r = run_campaign(&e, n, Shard::WHOLE, Some(threads), false, &|_| {}).unwrap();
            best = best.min(t.elapsed().as_secs_f64());
            iso = r.isolation_percent;
        }
        println!(
            "{mode}, {threads} thread(s): {:.2} M experiment-periods/s (best of {repeats}; mean isolation {iso})",
            (n as f64 * e.periods() as f64) / best / 1e6,
        );
    }
}
