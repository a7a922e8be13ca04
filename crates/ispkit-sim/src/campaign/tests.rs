use super::*;
use crate::carrier::{AngleProfileParams, ProfileParams};
use crate::environment::EnvironmentParams;
use crate::plant::FrictionTruthParams;
use crate::scenario::{CompensatorParams, Scenario};
use std::path::Path;

#[test]
fn a_shard_that_is_none_holds_no_experiment_and_does_not_divide_by_zero() {
    // A deserialized summary may hold what `Shard::parse` refuses.
    for none in [Shard { index: 0, count: 0 }, Shard { index: 3, count: 2 }] {
        assert_eq!(none.len(10), 0);
        assert!(none.indices(10).is_empty());
    }
    // The length agrees with the indices, by hand: 10 experiments in 3.
    for (index, expect) in [
        (0, vec![0, 3, 6, 9]),
        (1, vec![1, 4, 7]),
        (2, vec![2, 5, 8]),
    ] {
        let s = Shard { index, count: 3 };
        assert_eq!(s.indices(10), expect);
        assert_eq!(s.len(10), expect.len() as u64);
    }
}

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenarios")
        .join(format!("{name}.toml"));
    Scenario::read(&path).unwrap()
}

/// A short run in which every experiment differs: environment draws,
/// sensor noise, a filtered gyro.
fn varied(mut s: Scenario) -> Scenario {
    s.timing.duration = 0.6;
    s.metric.settle = 0.3;
    s.environment = EnvironmentParams {
        friction_scale_std: 0.1,
        viscous_scale_std: 0.1,
        ke_scale_std: 0.05,
        inertia_scale_std: 0.05,
        friction_drift_std: 0.05,
        gyro_bias_std: 0.01,
        gyro_scale_std: 0.01,
        turbulence_amplitude_std: 0.05,
        initial_angle_std: 5.0,
        random_turbulence_phase: true,
    };
    s.sensors.gyro.noise_density = 0.001;
    s.sensors.gyro.bandwidth_hz = Some(150.0);
    s.sensors.iag_resolver.noise_deg = 0.001;
    s
}

/// The paper's platform (LuGre, structural mode, current loop, cable,
/// imbalance, follow-up, four sub-movements), on a rolling carrier with a
/// tilted azimuth axis, its compensator the truth's curve.
fn platform() -> Scenario {
    let mut s = varied(scenario("paper-platform"));
    let curve = *s.plant.friction.curve();
    s.compensator = CompensatorParams::Curve(curve);
    s.carrier.roll = ProfileParams::Sine {
        amplitude: 1.0,
        frequency_hz: 0.5,
        phase_deg: 10.0,
    };
    s.elevation.ieg = AngleProfileParams::Fixed { angle_deg: 20.0 };
    assert!(matches!(
        s.plant.friction,
        FrictionTruthParams::LuGre { .. }
    ));
    s
}

fn json(r: &CampaignResult) -> Vec<String> {
    r.experiments
        .iter()
        .map(|e| serde_json::to_string(e).unwrap())
        .collect()
}

#[test]
fn campaign_results_are_bitwise_identical_for_any_thread_count() {
    // 21 experiments: batches of 8, 8, 4 and 1 lanes.
    for s in [varied(scenario("cb1-pa")), platform()] {
        let e = Experiment::new(&s, Path::new(".")).unwrap();
        let one = run_campaign(&e, 21, Shard::WHOLE, Some(1), false, &|_| {}).unwrap();
        for threads in [2, 3] {
            let t = run_campaign(&e, 21, Shard::WHOLE, Some(threads), false, &|_| {}).unwrap();
            assert_eq!(json(&t), json(&one), "{} on {threads} threads", s.name);
            assert_eq!(
                t.isolation_percent.to_bits(),
                one.isolation_percent.to_bits()
            );
        }
        let spread = one.isolation_std;
        assert!(spread > 0.0, "{}: the experiments should differ", s.name);
    }
}

#[test]
fn each_lane_of_a_batch_is_its_experiment_run_alone() {
    for s in [varied(scenario("cb1-rls")), platform()] {
        let e = Experiment::new(&s, Path::new(".")).unwrap();
        let campaign = run_campaign(&e, 11, Shard::WHOLE, Some(1), false, &|_| {}).unwrap();
        for r in &campaign.experiments {
            let alone = e.run(r.index, false);
            assert_eq!(
                serde_json::to_string(r).unwrap(),
                serde_json::to_string(&alone).unwrap(),
                "{} experiment {}",
                s.name,
                r.index
            );
        }
        // And a shard's batches give the same lanes as the whole campaign's.
        let shard = run_campaign(
            &e,
            11,
            Shard { index: 1, count: 3 },
            Some(2),
            false,
            &|_| {},
        )
        .unwrap();
        for r in &shard.experiments {
            let whole = &campaign.experiments[r.index as usize];
            assert_eq!(
                serde_json::to_string(r).unwrap(),
                serde_json::to_string(whole).unwrap()
            );
        }
    }
}

/// A recorder that keeps no row: it compares each with its experiment's
/// in-memory recording as it comes, and counts.
struct Compare {
    expect: Vec<Vec<f64>>,
    rows: usize,
    mismatches: usize,
}

impl crate::experiment::Recorder for Compare {
    fn record(&mut self, row: &crate::experiment::Row) {
        let same = self.expect.iter().zip(row).all(|(col, v)| {
            col.get(self.rows)
                .is_some_and(|c| c.to_bits() == v.to_bits())
        });
        if !same {
            self.mismatches += 1;
        }
        self.rows += 1;
    }
}

#[test]
fn a_recorded_campaign_streams_each_experiments_rows_and_keeps_none() {
    use crate::experiment::CHANNELS;
    use std::sync::Mutex;
    for s in [varied(scenario("cb1-pa")), platform()] {
        let e = Experiment::new(&s, Path::new(".")).unwrap();
        let closed = Mutex::new(Vec::new());
        // 11 experiments: batches of 8, 2 and 1 lanes, on 2 threads.
        let open = |k: u64| -> Result<Compare, SimError> {
            let r = e.run(k, true);
            let t = r.signals.unwrap();
            let expect = CHANNELS
                .iter()
                .map(|(name, _)| t.table().column(name).unwrap().to_vec())
                .collect();
            Ok(Compare {
                expect,
                rows: 0,
                mismatches: 0,
            })
        };
        let close = |c: Compare, r: &SimResult| -> Result<(), SimError> {
            closed
                .lock()
                .unwrap()
                .push((r.index, c.rows, c.mismatches, r.signals.is_none()));
            Ok(())
        };
        let recorded =
            run_campaign_recorded(&e, 11, Shard::WHOLE, Some(2), &open, &close, &|_| {}).unwrap();
        let plain = run_campaign(&e, 11, Shard::WHOLE, Some(1), false, &|_| {}).unwrap();
        assert_eq!(
            serde_json::to_string(&recorded).unwrap(),
            serde_json::to_string(&plain).unwrap(),
            "{}",
            s.name
        );
        let mut closed = closed.into_inner().unwrap();
        closed.sort_unstable();
        let expect: Vec<_> = (0..11).map(|k| (k, e.periods(), 0, true)).collect();
        assert_eq!(
            closed, expect,
            "{}: (index, rows, mismatches, no signals kept)",
            s.name
        );
    }
}

/// A recorder that records nothing but its experiment's index.
struct Index(u64);

impl crate::experiment::Recorder for Index {
    fn record(&mut self, _: &crate::experiment::Row) {}
}

#[test]
fn a_recorders_failure_stops_the_campaign_and_is_returned() {
    let e = Experiment::new(&varied(scenario("cb1-pa")), Path::new(".")).unwrap();
    let started = std::sync::atomic::AtomicUsize::new(0);
    let open = |k: u64| -> Result<Index, SimError> {
        started.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(Index(k))
    };
    let close = |Index(k): Index, _: &SimResult| -> Result<(), SimError> {
        if k == 3 {
            Err(SimError::invalid("recorder", "disk full on experiment 3"))
        } else {
            Ok(())
        }
    };
    // 24 experiments in three batches of 8, on one thread: the first
    // batch fails, the others never start.
    let err =
        run_campaign_recorded(&e, 24, Shard::WHOLE, Some(1), &open, &close, &|_| {}).unwrap_err();
    assert!(
        err.to_string().contains("disk full on experiment 3"),
        "{err}"
    );
    assert_eq!(started.load(std::sync::atomic::Ordering::Relaxed), 8);
}

/// Calls `check(total, shard)` for every campaign size below `totals` and
/// every shard of every count from 1 to below `counts`.
fn every_shard(totals: u64, counts: u32, mut check: impl FnMut(u64, Shard)) {
    for total in 0..totals {
        for count in 1..counts {
            for index in 0..count {
                check(total, Shard { index, count });
            }
        }
    }
}

#[test]
fn shard_batches_are_the_batches_of_the_shard_indices() {
    every_shard(60, 5, |total, shard| {
        let Shard { index, count } = shard;
        let listed = batches(&shard.indices(total));
        let n = batch_count(shard.len(total));
        assert_eq!(n, listed.len() as u64, "{total} {index}/{count}");
        let made: Vec<Batch> = (0..n).map(|b| shard_batch(shard, total, b)).collect();
        assert_eq!(made, listed, "{total} {index}/{count}");
    });
    // A shard of ten of a campaign of 10^9: a full batch and a two,
    // made at once (nothing is listed, so nothing is big).
    let shard = Shard {
        index: 0,
        count: 100_000_000,
    };
    assert_eq!(shard.len(1_000_000_000), 10);
    assert_eq!(batch_count(10), 2);
    let b = shard_batch(shard, 1_000_000_000, 1);
    assert_eq!(b, Batch::Two([800_000_000, 900_000_000]));
    // And the last experiment of the largest campaign.
    let last = Shard {
        index: 7,
        count: 10,
    };
    assert_eq!(last.len(u64::MAX), u64::MAX / 10);
    let b = shard_batch(last, u64::MAX, batch_count(last.len(u64::MAX)) - 1);
    assert_eq!(b.indices().last(), Some(&(u64::MAX - 8)));
}

#[test]
fn too_many_threads_are_refused_not_a_panic() {
    let e = Experiment::new(&varied(scenario("cb1-pa")), Path::new(".")).unwrap();
    let err = run_campaign(&e, 1, Shard::WHOLE, Some(100_000), false, &|_| {}).unwrap_err();
    assert_eq!(
        err.to_string(),
        "`--threads`: 100000 threads: at most 1024 are accepted"
    );
}

#[test]
fn shard_len_counts_the_shard_indices() {
    every_shard(30, 7, |total, shard| {
        assert_eq!(shard.len(total), shard.indices(total).len() as u64);
    });
}

#[test]
fn missing_names_missing_and_incomplete_shards() {
    assert_eq!(
        Missing::find(6, Some(3), &[0, 1, 2, 3, 4, 5]).unwrap(),
        None
    );
    // Shard 1/3 gone, shard 2/3 without experiment 5.
    let m = Missing::find(9, Some(3), &[0, 2, 3, 6, 8])
        .unwrap()
        .unwrap();
    assert_eq!(m.missing_shards, [1]);
    assert_eq!(m.incomplete_shards, [2]);
    assert_eq!(m.experiments, [1, 4, 5, 7]);
    assert_eq!(
        m.describe(9, "experiments"),
        [
            "shard 1/3 missing: experiments 1, 4, 7",
            "shard 2/3 incomplete: 2 of its 3 experiments present, missing 5"
        ]
    );
    assert_eq!(
        m.summary(9, "experiments"),
        "shard 1/3 missing: experiments 1, 4, 7; shard 2/3 incomplete: 2 of its 3 experiments present, missing 5"
    );
    // Shards of different counts: the experiments are named.
    let m = Missing::find(12, None, &(0..11).collect::<Vec<_>>())
        .unwrap()
        .unwrap();
    assert_eq!(m.describe(12, "points"), ["1 of 12 points missing: 11"]);
    let long = Missing::find(20, None, &[]).unwrap().unwrap();
    assert!(long.describe(20, "experiments")[0].ends_with("6, 7 and 12 more"));
}

#[test]
fn a_hostile_total_is_refused_before_any_loop() {
    // A part file claiming 10^18 experiments, of which it holds two:
    // refused at once (counting to 10^18 would not end).
    let e = Missing::find(1_000_000_000_000_000_000, Some(4_000_000_000), &[0, 1]).unwrap_err();
    assert!(
        e.to_string()
            .contains("the parts hold 2 of 1000000000000000000"),
        "{e}"
    );
    // At the limit: exactly MAX_MISSING missing is named, after the
    // present ones, and the shards are counted by the missing ones
    // alone (not by looping over 4e9 shards).
    let total = MAX_MISSING + 3;
    let m = Missing::find(total, Some(2), &[0, 1, 2]).unwrap().unwrap();
    assert_eq!(m.experiments.len() as u64, MAX_MISSING);
    assert_eq!(m.experiments.first(), Some(&3));
    assert_eq!(m.experiments.last(), Some(&(total - 1)));
    assert_eq!(
        (m.missing_shards, m.incomplete_shards),
        (vec![], vec![0, 1])
    );
    assert!(Missing::find(total + 1, Some(2), &[0, 1, 2]).is_err());
    // 4e9 shards, of which 2, 3 and 4 are missing (one experiment each).
    let m = Missing::find(5, Some(4_000_000_000), &[0, 1])
        .unwrap()
        .unwrap();
    assert_eq!(m.missing_shards, [2, 3, 4]);
    // A shard count of 0 (no shard) names the experiments.
    let m = Missing::find(3, Some(0), &[1]).unwrap().unwrap();
    assert_eq!(
        m.describe(3, "experiments"),
        ["2 of 3 experiments missing: 0, 2"]
    );
}

#[test]
fn a_partial_merge_is_refused_by_a_whole_merge_and_completed_by_its_missing_shard() {
    let e = Experiment::new(&varied(scenario("cb1-pa")), Path::new(".")).unwrap();
    let whole = run_campaign(&e, 7, Shard::WHOLE, Some(1), false, &|_| {}).unwrap();
    let part = |i| run_campaign(&e, 7, Shard { index: i, count: 3 }, Some(1), false, &|_| {});
    let (a, b, c) = (part(0).unwrap(), part(1).unwrap(), part(2).unwrap());
    let partial = CampaignResult::merge_partial(vec![a.clone(), c.clone()]).unwrap();
    let missing = partial.partial.clone().unwrap();
    assert_eq!(missing.shard_count, Some(3));
    assert_eq!(missing.missing_shards, [1]);
    assert_eq!(missing.experiments, [1, 4]);
    assert_eq!(partial.experiments.len(), 5);
    let err = CampaignResult::merge(vec![partial.clone()]).unwrap_err();
    assert!(err.to_string().contains("shard 1/3 missing"), "{err}");
    let done = CampaignResult::merge(vec![partial, b.clone()]).unwrap();
    assert_eq!(
        serde_json::to_string(&done).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
    let again = CampaignResult::merge(vec![c, b, a]).unwrap();
    assert_eq!(
        serde_json::to_string(&again).unwrap(),
        serde_json::to_string(&whole).unwrap()
    );
}

#[test]
fn batches_are_a_fixed_partition_of_the_indices() {
    for n in 0..40u64 {
        let indices: Vec<u64> = (0..n).map(|k| 3 * k + 1).collect();
        let b = batches(&indices);
        let flat: Vec<u64> = b.iter().flat_map(|b| b.indices().to_vec()).collect();
        assert_eq!(flat, indices, "n = {n}");
        let full = b.iter().filter(|b| matches!(b, Batch::Full(_))).count();
        assert_eq!(full as u64, n / BATCH_LANES as u64);
        assert!(b.len() <= full + 3);
    }
}

/// Parts recorded every n-th period merge into a summary that says so, and
/// parts recorded differently are refused.
#[test]
fn a_merge_keeps_how_its_parts_were_recorded() {
    let e = Experiment::new(&varied(scenario("cb1-pa")), Path::new(".")).unwrap();
    let part = |i| run_campaign(&e, 4, Shard { index: i, count: 2 }, Some(1), false, &|_| {});
    let (mut a, mut b) = (part(0).unwrap(), part(1).unwrap());
    a.recorded_every = Some(10);
    b.recorded_every = Some(10);
    let merged = CampaignResult::merge(vec![a.clone(), b.clone()]).unwrap();
    assert_eq!(merged.recorded_every, Some(10));
    b.recorded_every = None;
    let err = CampaignResult::merge(vec![a, b]).unwrap_err();
    assert!(err.to_string().contains("recorded differently"), "{err}");
}
