//! Campaigns: many seeded experiments of one scenario, in parallel, with
//! results that are bitwise identical for any number of threads, and that can
//! be split into shards and merged back.
//!
//! The experiments of a campaign (or shard) run in lock-step [`batches`] of
//! [`BATCH_LANES`], a fixed partition of their indices; the threads share out
//! the batches.

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::experiment::{Experiment, Recorder, SimResult};

/// Which part of a campaign to run: experiments `k` with `k % count == index`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard, `0 <= index < count`.
    pub index: u32,
    /// Number of shards.
    pub count: u32,
}

impl Shard {
    /// The whole campaign.
    pub const WHOLE: Shard = Shard { index: 0, count: 1 };

    /// Parses `i/n`.
    pub fn parse(text: &str) -> Result<Shard, SimError> {
        let bad =
            || SimError::invalid("--shard", format!("{text:?}: expected i/n with 0 <= i < n"));
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The experiment indices of this shard among `0..experiments`.
    /// A shard that is none has none.
    /// They are counted, not searched for: index, index + count, ...
    pub fn indices(&self, experiments: u64) -> Vec<u64> {
        (0..self.len(experiments))
            .map(|p| self.experiment(p))
            .collect()
    }

    /// The experiment at position `p` of this shard: `index + p count`
    /// (below the campaign's size for `p` below [`Shard::len`]).
    pub fn experiment(&self, p: u64) -> u64 {
        u64::from(self.index).saturating_add(p.saturating_mul(u64::from(self.count)))
    }

    /// The number of experiments of this shard in a campaign of `experiments`.
    /// A shard that is none (`count == 0` or `index >= count`, which
    /// [`Shard::parse`] refuses but a deserialized value may hold) has none.
    pub fn len(&self, experiments: u64) -> u64 {
        let n = u64::from(self.count);
        let i = u64::from(self.index);
        if n == 0 || i >= n {
            return 0;
        }
        if experiments > i {
            (experiments - i).div_ceil(n)
        } else {
            0
        }
    }
}

/// What a campaign (or a shard of one) produced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignResult {
    /// The scenario's name.
    pub scenario: String,
    /// The base seed of the campaign.
    pub base_seed: u64,
    /// Experiments in the whole campaign.
    pub total_experiments: u64,
    /// The shard these results are (the whole campaign after a merge).
    pub shard: Shard,
    /// Mean isolation over the experiments here, percent.
    #[serde(with = "crate::serde_nan")]
    pub isolation_percent: f64,
    /// Sample standard deviation of the isolation, percentage points.
    #[serde(with = "crate::serde_nan")]
    pub isolation_std: f64,
    /// Mean RMS ratio, percent.
    #[serde(with = "crate::serde_nan")]
    pub rms_percent: f64,
    /// Each experiment, by index.
    pub experiments: Vec<SimResult>,
    /// [`fingerprint`] of the scenario as run: shards of one campaign share
    /// it, and [`CampaignResult::merge`] refuses parts that do not. Absent
    /// in summaries written before it was recorded.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fingerprint: Option<String>,
    /// Present only in the result of a partial merge (`ispkit merge
    /// --partial`): what is missing from it. Its statistics cover only the
    /// experiments here, and a later [`CampaignResult::merge`] refuses it
    /// unless the parts merged with it bring the missing experiments.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub partial: Option<Missing>,
    /// Set when the recorded signals (`ispkit run --out --record-every n`)
    /// hold every n-th control period only (`t = 0, n ts, 2n ts, ...`), n >
    /// 1; absent when every period is recorded (or none). The statistics
    /// always cover every period.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub recorded_every: Option<u64>,
}

/// The experiments of a campaign that the parts of a merge do not hold.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Missing {
    /// The number of shards the parts were run as, when they agree on one
    /// (absent if the parts were run with different shard counts).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub shard_count: Option<u32>,
    /// The shards (of `shard_count`) with none of their experiments present.
    #[serde(default)]
    pub missing_shards: Vec<u32>,
    /// The shards (of `shard_count`) with some but not all of their
    /// experiments present.
    #[serde(default)]
    pub incomplete_shards: Vec<u32>,
    /// The indices of the experiments (of a sweep: the points) not
    /// present, in order.
    pub experiments: Vec<u64>,
}

/// The most experiments (or sweep points) a merge names as missing: a
/// part file's total beyond what its parts hold by more than this is
/// refused before any list is made (a hand-edited total of 10^18 would
/// otherwise be counted through).
pub const MAX_MISSING: u64 = 10_000_000;

impl Missing {
    /// What is missing from the experiments `present` (sorted, unique, all
    /// below `total`) of a campaign of `total` run as `shard_count` shards;
    /// `None` if nothing. The work is in proportion to the experiments
    /// present and missing, never to `total` or the shard count alone.
    ///
    /// # Errors
    ///
    /// [`SimError`] if more than [`MAX_MISSING`] are missing.
    pub fn find(
        total: u64,
        shard_count: Option<u32>,
        present: &[u64],
    ) -> Result<Option<Missing>, SimError> {
        let lacking = total.saturating_sub(present.len() as u64);
        if lacking > MAX_MISSING {
            return Err(SimError::invalid(
                "merge",
                format!(
                    "the parts hold {} of {total}, so {lacking} would be missing: more than the {MAX_MISSING} a merge names (is the total in the part files right?)",
                    present.len()
                ),
            ));
        }
        let mut have = present.iter().peekable();
        let mut experiments = Vec::new();
        let mut k = 0;
        while (experiments.len() as u64) < lacking && k < total {
            // Skip the run of present indices from k on.
            while have.next_if(|&&p| p < k).is_some() {}
            if have.next_if(|&&p| p == k).is_none() {
                experiments.push(k);
            }
            k += 1;
        }
        if experiments.is_empty() {
            return Ok(None);
        }
        let (mut missing_shards, mut incomplete_shards) = (Vec::new(), Vec::new());
        if let Some(n) = shard_count.filter(|n| *n > 0) {
            let mut per_shard = std::collections::BTreeMap::<u32, u64>::new();
            for &k in &experiments {
                let i = u32::try_from(k % u64::from(n)).unwrap_or(u32::MAX);
                *per_shard.entry(i).or_default() += 1;
            }
            for (i, lacking) in per_shard {
                let shard = Shard { index: i, count: n };
                if lacking == shard.len(total) {
                    missing_shards.push(i);
                } else {
                    incomplete_shards.push(i);
                }
            }
        }
        Ok(Some(Missing {
            shard_count,
            missing_shards,
            incomplete_shards,
            experiments,
        }))
    }

    /// [`Missing::describe`]'s lines on one line, joined by `; `, for a
    /// sentence or an error message.
    pub fn summary(&self, total: u64, items: &str) -> String {
        self.describe(total, items).join("; ")
    }

    /// One line per missing or incomplete shard (`shard 2/4 missing:
    /// experiments 2, 6, 10`), or one line naming the missing items if the
    /// shard count is not known; `items` names what is counted
    /// (`experiments`, or the `points` of a sweep).
    pub fn describe(&self, total: u64, items: &str) -> Vec<String> {
        let Some(n) = self.shard_count.filter(|n| *n > 0) else {
            return vec![format!(
                "{} of {} {items} missing: {}",
                self.experiments.len(),
                total,
                list(&self.experiments)
            )];
        };
        let mut by_shard = std::collections::BTreeMap::<u64, Vec<u64>>::new();
        for &k in &self.experiments {
            by_shard.entry(k % u64::from(n)).or_default().push(k);
        }
        let of = |i: u32| -> Vec<u64> { by_shard.get(&u64::from(i)).cloned().unwrap_or_default() };
        let mut lines = Vec::new();
        for &i in &self.missing_shards {
            lines.push(format!("shard {i}/{n} missing: {items} {}", list(&of(i))));
        }
        for &i in &self.incomplete_shards {
            let lacking = of(i);
            let shard = Shard { index: i, count: n };
            lines.push(format!(
                "shard {i}/{n} incomplete: {} of its {} {items} present, missing {}",
                shard.len(total) - lacking.len() as u64,
                shard.len(total),
                list(&lacking)
            ));
        }
        lines
    }
}

/// `a, b, c`, at most eight numbers, then how many more.
fn list(v: &[u64]) -> String {
    const SHOWN: usize = 8;
    let mut s = v
        .iter()
        .take(SHOWN)
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    if v.len() > SHOWN {
        s.push_str(&format!(" and {} more", v.len() - SHOWN));
    }
    s
}

/// 64-bit FNV-1a of `bytes`: a stable hash, the same on every machine and
/// in every release (unlike `std`'s `DefaultHasher`).
fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The fingerprint of a scenario as run: FNV-1a (64 bits, 16 hex digits)
/// of its canonical form, the scenario serialized as JSON (every field, in
/// declaration order, numbers in their shortest exact form), with
/// `experiments.count` left out since a campaign's size is recorded apart
/// (and `--experiments` overrides it). Two scenarios that simulate
/// differently have different fingerprints, whatever their name and seed;
/// the contents of files the scenario names are not included.
///
/// # Errors
///
/// [`SimError`] if the scenario does not serialize.
pub fn fingerprint(scenario: &crate::scenario::Scenario) -> Result<String, SimError> {
    let mut canonical = scenario.clone();
    canonical.experiments.count = 0;
    let text = serde_json::to_string(&canonical)
        .map_err(|e| SimError::invalid("scenario", format!("no canonical form: {e}")))?;
    Ok(format!("{:016x}", fnv1a64(text.as_bytes())))
}

impl CampaignResult {
    fn summarize(
        scenario: String,
        base_seed: u64,
        total: u64,
        shard: Shard,
        mut experiments: Vec<SimResult>,
    ) -> CampaignResult {
        experiments.sort_by_key(|r| r.index);
        let n = experiments.len() as f64;
        let mean = |f: fn(&SimResult) -> f64| experiments.iter().map(f).sum::<f64>() / n;
        let iso = mean(|r| r.isolation_percent);
        let rms = mean(|r| r.rms_percent);
        let std = if experiments.len() > 1 {
            (experiments
                .iter()
                .map(|r| (r.isolation_percent - iso).powi(2))
                .sum::<f64>()
                / (n - 1.0))
                .sqrt()
        } else {
            0.0
        };
        CampaignResult {
            scenario,
            base_seed,
            total_experiments: total,
            shard,
            isolation_percent: iso,
            isolation_std: std,
            rms_percent: rms,
            experiments,
            fingerprint: None,
            partial: None,
            recorded_every: None,
        }
    }

    /// The number of shards `parts` were run as, if they agree on one (a
    /// partial merge counts as the shards it was merged from).
    pub fn shard_count(parts: &[CampaignResult]) -> Option<u32> {
        let mut counts = parts.iter().map(|p| match &p.partial {
            Some(m) => m.shard_count,
            None => Some(p.shard.count),
        });
        let first = counts.next().flatten()?;
        counts.all(|c| c == Some(first)).then_some(first)
    }

    /// Joins the results of the shards of one campaign into the result a
    /// single run of the whole campaign gives.
    ///
    /// # Errors
    ///
    /// [`SimError`] if the parts are of different campaigns, hold an
    /// experiment twice, or do not hold every experiment (the message names
    /// the missing and incomplete shards).
    pub fn merge(parts: Vec<CampaignResult>) -> Result<CampaignResult, SimError> {
        let merged = CampaignResult::merge_partial(parts)?;
        match &merged.partial {
            None => Ok(merged),
            Some(missing) => Err(SimError::invalid(
                "merge",
                format!(
                    "{} of {} experiments present: {}",
                    merged.experiments.len(),
                    merged.total_experiments,
                    missing.summary(merged.total_experiments, "experiments")
                ),
            )),
        }
    }

    /// Joins what there is of the shards of one campaign: as
    /// [`CampaignResult::merge`] when every experiment is present, else the
    /// statistics of the experiments present, with
    /// [`partial`](CampaignResult::partial) saying what is missing.
    ///
    /// # Errors
    ///
    /// [`SimError`] if there are no parts, the parts are of different
    /// campaigns or hold an experiment twice.
    pub fn merge_partial(parts: Vec<CampaignResult>) -> Result<CampaignResult, SimError> {
        let first = parts
            .first()
            .ok_or_else(|| SimError::invalid("merge", "no results to merge"))?;
        let (scenario, seed, total) = (
            first.scenario.clone(),
            first.base_seed,
            first.total_experiments,
        );
        let fingerprint = first.fingerprint.clone();
        let recorded_every = first.recorded_every;
        let shard_count = CampaignResult::shard_count(&parts);
        let mut all = Vec::new();
        for p in parts {
            if p.scenario != scenario || p.base_seed != seed || p.total_experiments != total {
                return Err(SimError::invalid(
                    "merge",
                    format!(
                        "results of different campaigns: `{}` seed {} ({} experiments) vs `{}` seed {} ({})",
                        scenario, seed, total, p.scenario, p.base_seed, p.total_experiments
                    ),
                ));
            }
            p.check_part_of(fingerprint.as_deref())?;
            if p.recorded_every != recorded_every {
                return Err(SimError::invalid(
                    "merge",
                    format!(
                        "parts recorded differently: every {} period(s) vs every {}",
                        recorded_every.unwrap_or(1),
                        p.recorded_every.unwrap_or(1)
                    ),
                ));
            }
            all.extend(p.experiments);
        }
        all.sort_by_key(|r| r.index);
        for w in all.windows(2) {
            if let [a, b] = w
                && a.index == b.index
            {
                return Err(SimError::invalid(
                    "merge",
                    format!("experiment {} appears in two shards", a.index),
                ));
            }
        }
        let present: Vec<u64> = all.iter().map(|r| r.index).collect();
        let missing = Missing::find(total, shard_count, &present)?;
        if all.is_empty() {
            return Err(SimError::invalid("merge", "the parts hold no experiments"));
        }
        let mut merged = CampaignResult::summarize(scenario, seed, total, Shard::WHOLE, all);
        merged.fingerprint = fingerprint;
        merged.partial = missing;
        merged.recorded_every = recorded_every;
        Ok(merged)
    }

    /// Checks that this part belongs to the campaign whose scenario has
    /// `fingerprint`: the same fingerprint, a valid shard, and experiments
    /// that are this shard's (index below the total, of this shard, with the
    /// seed the base seed gives them).
    ///
    /// # Errors
    ///
    /// [`SimError`] saying what disagrees.
    pub fn check_part_of(&self, fingerprint: Option<&str>) -> Result<(), SimError> {
        let bad = |what: String| Err(SimError::invalid("merge", what));
        if self.fingerprint.as_deref() != fingerprint {
            let show = |f: Option<&str>| f.map_or_else(|| "none".to_owned(), str::to_owned);
            return bad(format!(
                "the scenario differs from the first part's (fingerprint {} vs {}): the parts are of different campaigns",
                show(self.fingerprint.as_deref()),
                show(fingerprint)
            ));
        }
        if self.shard.count == 0 || self.shard.index >= self.shard.count {
            return bad(format!(
                "shard {}/{} is no shard (expected i/n with 0 <= i < n)",
                self.shard.index, self.shard.count
            ));
        }
        for e in &self.experiments {
            if e.index >= self.total_experiments {
                return bad(format!(
                    "experiment index {} of a campaign of {} (indices are 0 to {})",
                    e.index,
                    self.total_experiments,
                    self.total_experiments.saturating_sub(1)
                ));
            }
            if e.index % u64::from(self.shard.count) != u64::from(self.shard.index) {
                return bad(format!(
                    "experiment {} is not of shard {}/{}",
                    e.index, self.shard.index, self.shard.count
                ));
            }
            if e.seed != crate::environment::experiment_seed(self.base_seed, e.index) {
                return bad(format!(
                    "experiment {} has seed {}, not the one base seed {} gives it",
                    e.index, e.seed, self.base_seed
                ));
            }
        }
        Ok(())
    }
}

/// Experiments advanced in lock-step by one pass of the simulator (one lane
/// each, [`Experiment::run_batch`]): enough lanes to fill the vector units
/// and hide the integrator's latency, few enough to stay in registers and
/// L1.
pub const BATCH_LANES: usize = 8;

/// A batch of experiment indices run in lock-step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Batch {
    /// [`BATCH_LANES`] experiments.
    Full([u64; BATCH_LANES]),
    /// Four experiments (part of a remainder).
    Four([u64; 4]),
    /// Two experiments.
    Two([u64; 2]),
    /// One experiment.
    One(u64),
}

impl Batch {
    /// The experiment indices of this batch.
    pub fn indices(&self) -> &[u64] {
        match self {
            Batch::Full(v) => v,
            Batch::Four(v) => v,
            Batch::Two(v) => v,
            Batch::One(v) => core::slice::from_ref(v),
        }
    }

    /// Runs the batch's experiments.
    pub fn run(&self, experiment: &Experiment, record: bool) -> Vec<SimResult> {
        fn jobs<const L: usize>(e: &Experiment, v: &[u64; L]) -> [(u64, u64); L] {
            v.map(|k| (k, e.seed_of(k)))
        }
        match self {
            Batch::Full(v) => experiment.run_batch(jobs(experiment, v), record).into(),
            Batch::Four(v) => experiment.run_batch(jobs(experiment, v), record).into(),
            Batch::Two(v) => experiment.run_batch(jobs(experiment, v), record).into(),
            Batch::One(k) => vec![experiment.run(*k, record)],
        }
    }

    /// Runs the batch's experiments, each period of experiment `k` handed
    /// to the recorder `open(k)` gives ([`Experiment::run_batch_recorded`]),
    /// and each recorder then handed with its experiment's result to
    /// `close`. The results are bitwise those of [`Batch::run`] without
    /// recording.
    ///
    /// # Errors
    ///
    /// The first error of `open` (nothing is run then) or of `close` (every
    /// recorder is closed all the same, so that each can clean up).
    pub fn run_recorded<R: Recorder, E>(
        &self,
        experiment: &Experiment,
        open: &dyn Fn(u64) -> Result<R, E>,
        close: &dyn Fn(R, &SimResult) -> Result<(), E>,
    ) -> Result<Vec<SimResult>, E> {
        fn lanes<const L: usize, R: Recorder, E>(
            e: &Experiment,
            v: &[u64; L],
            open: &dyn Fn(u64) -> Result<R, E>,
            close: &dyn Fn(R, &SimResult) -> Result<(), E>,
        ) -> Result<Vec<SimResult>, E> {
            let mut first_error = None;
            // A recorder opened before another failed to open is dropped
            // unclosed (a file recorder then removes its file).
            let mut recorders = v.map(|k| match open(k) {
                Ok(r) => Some(r),
                Err(err) => {
                    first_error.get_or_insert(err);
                    None
                }
            });
            if let Some(err) = first_error {
                return Err(err);
            }
            let results = e.run_batch_recorded(v.map(|k| (k, e.seed_of(k))), &mut recorders);
            for (r, result) in recorders.into_iter().zip(&results) {
                if let Some(r) = r
                    && let Err(err) = close(r, result)
                {
                    first_error.get_or_insert(err);
                }
            }
            match first_error {
                Some(err) => Err(err),
                None => Ok(results.into()),
            }
        }
        match self {
            Batch::Full(v) => lanes(experiment, v, open, close),
            Batch::Four(v) => lanes(experiment, v, open, close),
            Batch::Two(v) => lanes(experiment, v, open, close),
            Batch::One(k) => lanes(experiment, &[*k], open, close),
        }
    }
}

/// The fixed partition of `indices` into batches: consecutive runs of
/// [`BATCH_LANES`], the remainder in fours, twos and ones. It depends on the
/// indices alone, never on the number of threads (and a lane's result does
/// not depend on its batch either).
pub fn batches(indices: &[u64]) -> Vec<Batch> {
    let mut out = Vec::with_capacity(indices.len() / BATCH_LANES + 3);
    let (full, rest) = indices.as_chunks::<BATCH_LANES>();
    out.extend(full.iter().map(|b| Batch::Full(*b)));
    let (four, rest) = rest.as_chunks::<4>();
    out.extend(four.iter().map(|b| Batch::Four(*b)));
    let (two, rest) = rest.as_chunks::<2>();
    out.extend(two.iter().map(|b| Batch::Two(*b)));
    out.extend(rest.iter().map(|k| Batch::One(*k)));
    out
}

/// The number of [`batches`] of `len` indices.
pub fn batch_count(len: u64) -> u64 {
    let rest = len % BATCH_LANES as u64;
    len / BATCH_LANES as u64 + rest / 4 + (rest % 4) / 2 + rest % 2
}

/// Batch `b` (below [`batch_count`] of its length) of the fixed partition
/// [`batches`] of `shard`'s experiments in a campaign of `experiments`,
/// made from its number alone: the seeds of a campaign are never listed
/// up front, so a shard of ten experiments of a campaign of 10^9 costs ten.
pub fn shard_batch(shard: Shard, experiments: u64, b: u64) -> Batch {
    let len = shard.len(experiments);
    let lanes = BATCH_LANES as u64;
    let full = len / lanes;
    let at = |p: u64| shard.experiment(p);
    if b < full {
        let start = b * lanes;
        return Batch::Full(core::array::from_fn(|j| at(start + j as u64)));
    }
    // The remainder: a four, then a two, then a one, each if there is room.
    let (mut start, mut rest, mut left) = (full * lanes, len - full * lanes, b - full);
    if rest >= 4 {
        if left == 0 {
            return Batch::Four(core::array::from_fn(|j| at(start + j as u64)));
        }
        (start, rest, left) = (start + 4, rest - 4, left - 1);
    }
    if rest >= 2 {
        if left == 0 {
            return Batch::Two([at(start), at(start + 1)]);
        }
        start += 2;
    }
    Batch::One(at(start))
}

/// The most worker threads a campaign accepts: more than any machine's
/// cores, few enough that their stacks are sure to be made (100,000
/// threads ran out of memory for their signal stacks and panicked).
pub const MAX_THREADS: usize = 1024;
/// Runs experiments `0..experiments` of `experiment` restricted to `shard`
/// as [`run_campaign`] does, each experiment's periods streamed to the
/// recorder `open` gives for its index, which `close` then gets with the
/// experiment's result (to finish a file, say): no experiment's signals are
/// kept, so that the memory is that of the recorders in flight (one per
/// lane of the batches running, [`BATCH_LANES`] per thread) whatever the
/// run's length and the number of experiments. The result is bitwise that of
/// [`run_campaign`] without recording.
///
/// # Errors
///
/// The first error of `open` or `close` (once one fails no further batch
/// starts), or a [`SimError`] if the threads cannot be started.
pub fn run_campaign_recorded<R: Recorder, E: From<SimError> + Send>(
    experiment: &Experiment,
    experiments: u64,
    shard: Shard,
    threads: Option<usize>,
    open: &(dyn Fn(u64) -> Result<R, E> + Sync),
    close: &(dyn Fn(R, &SimResult) -> Result<(), E> + Sync),
    progress: &(dyn Fn(usize) + Sync),
) -> Result<CampaignResult, E> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let batch_count = checked_batch_count(experiments, shard)?;
    let done = AtomicUsize::new(0);
    let work = || -> Result<Vec<Vec<SimResult>>, E> {
        (0..batch_count)
            .into_par_iter()
            .with_max_len(1)
            .map(|b| {
                let r = shard_batch(shard, experiments, b as u64)
                    .run_recorded(experiment, open, close)?;
                progress(done.fetch_add(r.len(), Ordering::Relaxed) + r.len());
                Ok(r)
            })
            .collect()
    };
    let results = in_pool(threads, work)??;
    summarize_campaign(
        experiment,
        experiments,
        shard,
        results.into_iter().flatten().collect(),
    )
    .map_err(E::from)
}

/// The number of batches of `shard`'s experiments, as a `usize`.
fn checked_batch_count(experiments: u64, shard: Shard) -> Result<usize, SimError> {
    usize::try_from(batch_count(shard.len(experiments)))
        .map_err(|_| SimError::invalid("--experiments", "too many experiments to count"))
}

/// Runs `work` on `threads` threads (None: rayon's default pool; at most
/// [`MAX_THREADS`]).
fn in_pool<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> Result<T, SimError> {
    if let Some(t) = threads
        && t > MAX_THREADS
    {
        return Err(SimError::invalid(
            "--threads",
            format!("{t} threads: at most {MAX_THREADS} are accepted"),
        ));
    }
    Ok(match threads {
        None => work(),
        Some(t) => rayon::ThreadPoolBuilder::new()
            .num_threads(t.max(1))
            .build()
            .map_err(|e| SimError::invalid("--threads", e))?
            .install(work),
    })
}

/// The campaign result of `results`, with the scenario's fingerprint.
fn summarize_campaign(
    experiment: &Experiment,
    experiments: u64,
    shard: Shard,
    results: Vec<SimResult>,
) -> Result<CampaignResult, SimError> {
    let mut result = CampaignResult::summarize(
        experiment.scenario().name.clone(),
        experiment.scenario().experiments.seed,
        experiments,
        shard,
        results,
    );
    result.fingerprint = Some(fingerprint(experiment.scenario())?);
    Ok(result)
}

/// Runs experiments `0..experiments` of `experiment` restricted to `shard`,
/// on `threads` threads (None: rayon's default; at most [`MAX_THREADS`]), calling `progress` after
/// each batch with the number of experiments done so far. The experiments
/// are run in the fixed [`batches`] of the shard's indices.
pub fn run_campaign(
    experiment: &Experiment,
    experiments: u64,
    shard: Shard,
    threads: Option<usize>,
    record: bool,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<CampaignResult, SimError> {
    use rayon::prelude::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let batch_count = checked_batch_count(experiments, shard)?;
    let done = AtomicUsize::new(0);
    let work = || -> Vec<SimResult> {
        (0..batch_count)
            .into_par_iter()
            .with_max_len(1)
            .flat_map_iter(|b| {
                let r = shard_batch(shard, experiments, b as u64).run(experiment, record);
                progress(done.fetch_add(r.len(), Ordering::Relaxed) + r.len());
                r
            })
            .collect()
    };
    let results = in_pool(threads, work)?;
    summarize_campaign(experiment, experiments, shard, results)
}

#[cfg(test)]
mod tests;
