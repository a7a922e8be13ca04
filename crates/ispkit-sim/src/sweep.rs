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
    /// The grid has more points than [`MAX_POINTS`].
    #[error(
        "the grid of {} has {} points; a sweep runs at most {MAX_POINTS}: give fewer values",
        sizes.iter().map(|n| format!("{n} values")).collect::<Vec<_>>().join(" x "),
        points.map_or_else(|| "more than 2^64".to_owned(), |p| p.to_string())
    )]
    TooLarge {
        /// The number of values of each key.
        sizes: Vec<usize>,
        /// The grid's points (None: more than a `u64` counts).
        points: Option<u64>,
    },
    /// A key has no values, so the grid has no points.
    #[error("a key with no values makes a grid of no points")]
    Empty,
}

/// The most points a sweep's grid may have: each point is a campaign, so
/// a grid larger than this is a mistake in its values (or a hand-edited
/// part file), refused before anything is run or built.
pub const MAX_POINTS: u64 = 1_000_000;

/// The grid of the values of several keys, the first key slowest: counted
/// and indexed arithmetically (point `i` to its values), never built.
#[derive(Debug, Clone, Copy)]
pub struct Grid<'a> {
    axes: &'a [Vec<f64>],
    len: u64,
}

impl<'a> Grid<'a> {
    /// The grid of `axes` (one list of values per key).
    ///
    /// # Errors
    ///
    /// [`SweepError::TooLarge`] if it has more than [`MAX_POINTS`] points
    /// (or more than a `u64` counts), [`SweepError::Empty`] if it has none.
    pub fn new(axes: &'a [Vec<f64>]) -> Result<Self, SweepError> {
        let len = axes
            .iter()
            .try_fold(1u64, |n, axis| n.checked_mul(axis.len() as u64));
        match len {
            Some(0) => Err(SweepError::Empty),
            Some(len) if len <= MAX_POINTS => Ok(Grid { axes, len }),
            _ => Err(SweepError::TooLarge {
                sizes: axes.iter().map(Vec::len).collect(),
                points: len,
            }),
        }
    }

    /// The number of points.
    pub fn len(&self) -> u64 {
        self.len
    }

    /// Whether the grid has no points (never: [`Grid::new`] refuses that).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The values of point `i` (first key slowest), `None` past the end.
    pub fn point(&self, i: u64) -> Option<Vec<f64>> {
        if i >= self.len {
            return None;
        }
        let mut rest = i;
        let mut values = vec![0.0; self.axes.len()];
        for (axis, v) in self.axes.iter().zip(values.iter_mut()).rev() {
            let n = axis.len() as u64;
            let at = usize::try_from(rest % n).ok()?;
            *v = *axis.get(at)?;
            rest /= n;
        }
        Some(values)
    }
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
    let grid = Grid::new(plan.axes)?;
    let (count, index) = (u64::from(plan.shard.count), u64::from(plan.shard.index));
    let mut points = Vec::new();
    if count == 0 || index >= count {
        return Ok(points);
    }
    // The shard's points, index, index + count, ...: only they are visited.
    for g in (index..grid.len()).step_by(usize::try_from(count).unwrap_or(usize::MAX)) {
        let Some(values) = grid.point(g) else { break };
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
        let axes = [vec![1.0, 2.0], vec![10.0, 20.0, 30.0]];
        let g = Grid::new(&axes).unwrap();
        assert_eq!(g.len(), 6);
        let all: Vec<Vec<f64>> = (0..6).map(|i| g.point(i).unwrap()).collect();
        assert_eq!(
            all,
            [
                [1.0, 10.0],
                [1.0, 20.0],
                [1.0, 30.0],
                [2.0, 10.0],
                [2.0, 20.0],
                [2.0, 30.0]
            ]
        );
        assert_eq!(g.point(6), None);
        let one = [vec![0.5]];
        assert_eq!(Grid::new(&one).unwrap().point(0), Some(vec![0.5]));
        // Three keys: point 1*12 + 2*4 + 3 = 23 of a 2 x 3 x 4 grid.
        let three = [
            vec![0.0, 1.0],
            vec![0.0, 1.0, 2.0],
            vec![0.0, 1.0, 2.0, 3.0],
        ];
        let g = Grid::new(&three).unwrap();
        assert_eq!((g.len(), g.point(23)), (24, Some(vec![1.0, 2.0, 3.0])));
        assert_eq!(g.point(13), Some(vec![1.0, 0.0, 1.0]));
    }

    #[test]
    fn a_grid_too_large_is_refused_before_it_is_built() {
        // 1e5 x 1e5 = 1e10 points; and three keys of 1e5: 1e15. Only the
        // lengths are read, so the values may be any (here: repeated).
        let big = vec![0.0; 100_000];
        let two = [big.clone(), big.clone()];
        let e = Grid::new(&two).unwrap_err();
        assert!(
            matches!(
                e,
                SweepError::TooLarge {
                    points: Some(10_000_000_000),
                    ..
                }
            ),
            "{e}"
        );
        assert_eq!(
            e.to_string(),
            "the grid of 100000 values x 100000 values has 10000000000 points; a sweep runs at most 1000000: give fewer values"
        );
        let three = [big.clone(), big.clone(), big.clone()];
        assert!(matches!(
            Grid::new(&three),
            Err(SweepError::TooLarge {
                points: Some(1_000_000_000_000_000),
                ..
            })
        ));
        // Past what a u64 counts: 1e5^4 = 1e20 > 1.8e19.
        let four = [big.clone(), big.clone(), big.clone(), big];
        assert!(matches!(
            Grid::new(&four),
            Err(SweepError::TooLarge { points: None, .. })
        ));
        // The limit itself is accepted.
        let edge = [vec![0.0; 1000], vec![0.0; 1000]];
        assert_eq!(Grid::new(&edge).unwrap().len(), MAX_POINTS);
        assert!(matches!(
            Grid::new(&[vec![1.0], vec![]]),
            Err(SweepError::Empty)
        ));
    }

    #[test]
    fn a_point_is_described_by_its_pairs() {
        let keys = ["a.b".to_owned(), "c".to_owned()];
        assert_eq!(describe(&keys, &[0.5, -1.0]), "a.b = 0.5, c = -1");
    }
}
