//! Sweeps: isolation against numeric scenario keys, one seeded campaign per
//! point of the grid of their values (a line for one key, a grid for
//! several, the first key slowest). `ispkit sweep` and the Python package
//! run the same points.

use std::path::Path;

use serde::Serialize;

use crate::campaign::{CampaignResult, Shard, run_campaign};
use crate::error::SimError;
use crate::experiment::Experiment;
use crate::scenario::Scenario;

/// One point of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Point {
    /// The keys' values.
    pub values: Vec<f64>,
    /// Mean isolation, %.
    pub isolation_percent: f64,
    /// Standard deviation over the experiments, percentage points.
    pub isolation_std: f64,
    /// Mean RMS ratio, %.
    pub rms_percent: f64,
}

/// Why a sweep stopped.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A key could not be set to a value (no such key, not numeric).
    #[error("{0}")]
    Key(SimError),
    /// The scenario at a point is invalid; `at` names the point
    /// (`plant.inertia = 0.001, carrier.yaw.frequency_hz = 0.3`).
    #[error("at {at}: {source}")]
    Point {
        /// The point, as `key = value` pairs.
        at: String,
        /// What validation said.
        source: SimError,
    },
    /// A campaign could not be run (a thread pool could not be made).
    #[error("{0}")]
    Campaign(SimError),
}

/// The points of the grid of `axes` (one list of values per key), the first
/// key slowest.
pub fn grid(axes: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let mut grid: Vec<Vec<f64>> = vec![Vec::new()];
    for axis in axes {
        grid = grid
            .into_iter()
            .flat_map(|p| {
                axis.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(*v);
                    q
                })
            })
            .collect();
    }
    grid
}

/// The number of points of the grid of `axes` (saturating: a grid too
/// large to count is too large to run), without building it.
pub fn point_count(axes: &[Vec<f64>]) -> u64 {
    axes.iter()
        .fold(1u64, |n, axis| n.saturating_mul(axis.len() as u64))
}

/// `key = value` pairs of a point, joined by commas.
pub fn describe(keys: &[String], values: &[f64]) -> String {
    keys.iter()
        .zip(values)
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// What a sweep runs: the keys, the values of each (the grid of `axes`,
/// first key slowest), the experiments per point, the shard of the grid's
/// points and the threads of each point's campaign (None: rayon's default).
#[derive(Debug, Clone, Copy)]
pub struct SweepPlan<'a> {
    /// The swept keys.
    pub keys: &'a [String],
    /// The values of each key, in `keys` order.
    pub axes: &'a [Vec<f64>],
    /// Seeded experiments per point.
    pub experiments: u64,
    /// The points run: those whose grid index `g` has `g % count == index`.
    pub shard: Shard,
    /// Threads of each point's campaign.
    pub threads: Option<usize>,
}

/// Runs the sweep of `keys` over the grid of `axes` on `scenario` (its
/// relative files resolved from `base`): `experiments` seeded experiments
/// per point on `threads` threads (None: rayon's default). `on_point` is
/// called after each point with the point and its campaign (whose
/// diverged experiments it may report).
///
/// # Errors
///
/// [`SweepError`] at the first point that cannot be set up or run.
pub fn sweep(
    scenario: &Scenario,
    base: &Path,
    keys: &[String],
    axes: &[Vec<f64>],
    experiments: u64,
    threads: Option<usize>,
    on_point: &mut dyn FnMut(&Point, &CampaignResult),
) -> Result<Vec<Point>, SweepError> {
    let plan = SweepPlan {
        keys,
        axes,
        experiments,
        shard: Shard::WHOLE,
        threads,
    };
    let points = sweep_shard(scenario, base, &plan, &mut |_, p, r| on_point(p, r))?;
    Ok(points.into_iter().map(|(_, p)| p).collect())
}

/// The points of `plan`'s shard of the sweep on `scenario` (its relative
/// files resolved from `base`), each with its index in the grid: the same
/// numbers, bit for bit, as those points of the whole sweep. `on_point` is
/// called after each point with its index, the point and its campaign.
///
/// # Errors
///
/// [`SweepError`] at the first point that cannot be set up or run.
pub fn sweep_shard(
    scenario: &Scenario,
    base: &Path,
    plan: &SweepPlan<'_>,
    on_point: &mut dyn FnMut(u64, &Point, &CampaignResult),
) -> Result<Vec<(u64, Point)>, SweepError> {
    let (count, index) = (u64::from(plan.shard.count), u64::from(plan.shard.index));
    let mut points = Vec::new();
    for (values, g) in grid(plan.axes).into_iter().zip(0u64..) {
        if count == 0 || g % count != index {
            continue;
        }
        let mut s = scenario.clone();
        for (key, v) in plan.keys.iter().zip(&values) {
            s = s.with_value(key, *v).map_err(SweepError::Key)?;
        }
        let e = Experiment::new(&s, base).map_err(|source| SweepError::Point {
            at: describe(plan.keys, &values),
            source,
        })?;
        let r = run_campaign(
            &e,
            plan.experiments,
            Shard::WHOLE,
            plan.threads,
            false,
            &|_| {},
        )
        .map_err(SweepError::Campaign)?;
        let point = Point {
            values,
            isolation_percent: r.isolation_percent,
            isolation_std: r.isolation_std,
            rms_percent: r.rms_percent,
        };
        on_point(g, &point, &r);
        points.push((g, point));
    }
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grid_runs_the_first_key_slowest() {
        let g = grid(&[vec![1.0, 2.0], vec![10.0, 20.0, 30.0]]);
        assert_eq!(g.len(), 6);
        assert_eq!(g[0], [1.0, 10.0]);
        assert_eq!(g[2], [1.0, 30.0]);
        assert_eq!(g[3], [2.0, 10.0]);
        assert_eq!(grid(&[vec![0.5]]), vec![vec![0.5]]);
        assert_eq!(point_count(&[vec![1.0, 2.0], vec![10.0, 20.0, 30.0]]), 6);
    }

    #[test]
    fn a_point_is_described_by_its_pairs() {
        let keys = ["a.b".to_owned(), "c".to_owned()];
        assert_eq!(describe(&keys, &[0.5, -1.0]), "a.b = 0.5, c = -1");
    }
}
