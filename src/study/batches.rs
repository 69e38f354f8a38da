//! The batches of an adaptive study (JCGM 101 §7.9, [`super::adaptive`]): batch `b` is
//! trials `b·M .. (b + 1)·M`. Without a shard they run `0, 1, …` until the rule stops
//! them; a shard runs its fixed batches ([`super::Shard::batches`]) and records each
//! one's summaries for `merge`, which applies the rule to the batches of every shard.

use super::adaptive::{AdaptiveRule, BatchSummary, Verdict};
use super::metric::Metric;
use super::summary::StudyStats;
use super::{Engine, RunOptions, Sink, progress_bar};
use crate::error::{Error, Result};
use crate::scenario::{Scenario, Trials};
use serde::{Deserialize, Serialize};

/// The batches of an adaptive run (or shard of one) and the rule's verdict on them.
#[derive(Debug, Clone, PartialEq)]
pub struct AdaptiveRun {
    /// Significant digits wanted.
    pub digits: u32,
    /// The metric watched, of every method and stylus.
    pub metric: Metric,
    /// Trials per batch, M.
    pub batch_trials: u64,
    /// Every batch, in index order.
    pub batches: Vec<BatchRecord>,
    /// The rule over all the batches; `None` for a shard, which cannot decide alone.
    pub verdict: Option<Verdict>,
}

impl AdaptiveRun {
    /// The rule over `batches` (in the order given).
    pub fn rule(digits: u32, batches: &[BatchRecord]) -> AdaptiveRule {
        let mut rule = AdaptiveRule::new(digits);
        for b in batches {
            rule.add(b.pairs());
        }
        rule
    }
}

/// One batch of an adaptive run: its index and what it says about the watched metric.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatchRecord {
    /// The batch index `b`: trials `b·M .. (b + 1)·M`.
    pub index: u64,
    /// `summaries[method][stylus]` of the watched metric (`None` without values).
    pub summaries: Vec<Vec<Option<BatchSummary>>>,
}

impl BatchRecord {
    /// The summaries flattened method by method, stylus by stylus: the pairs of the rule.
    pub fn pairs(&self) -> Vec<Option<BatchSummary>> {
        self.summaries.iter().flatten().copied().collect()
    }
}

/// The most batches an adaptive run without a shard runs before it gives up.
pub const MAX_BATCHES: usize = 1000;

/// The batches per shard of a sharded adaptive run without `--batches`: the fewest that
/// let the rule see two batches (2 for a single shard, 1 otherwise).
pub fn default_shard_batches(shards: u64) -> u64 {
    if shards >= 2 { 1 } else { 2 }
}

/// Checks `options.batches`: at least 1, and only for a sharded adaptive run.
pub(super) fn check_batches(trials: Trials, options: &RunOptions) -> Result<()> {
    let Some(b) = options.batches else {
        return Ok(());
    };
    let usage = |message: &str| {
        Err(Error::Usage {
            flag: "--batches".into(),
            message: message.into(),
        })
    };
    if b == 0 {
        return usage("must be at least 1");
    }
    match (trials, options.shard) {
        (Trials::Adaptive { .. }, Some(_)) => Ok(()),
        (Trials::Fixed(_), _) => {
            usage("only for an adaptive study (study.trials = \"adaptive\", without --trials)")
        }
        (Trials::Adaptive { .. }, None) => usage(
            "only with --shard: without one the adaptive rule decides how many batches to run",
        ),
    }
}

/// Runs the batches of an adaptive study.
pub(super) struct Batcher<'e, 'a> {
    pub(super) engine: &'e Engine<'a>,
    pub(super) watched: Metric,
    pub(super) batch_trials: u64,
}

impl Batcher<'_, '_> {
    /// Runs batch `index` (trials `index·M .. (index + 1)·M`), merges it into `stats`
    /// and returns what it says about the watched metric.
    fn run(
        &self,
        index: u64,
        stats: &mut StudyStats,
        sink: &mut Sink<'_>,
        bar: Option<&indicatif::ProgressBar>,
    ) -> Result<BatchRecord> {
        let m = self.batch_trials;
        let mut batch_stats = StudyStats::new(stats.methods.clone(), stats.styli.clone());
        self.engine
            .run_range(index * m..(index + 1) * m, &mut batch_stats, sink, bar)?;
        stats.merge(&batch_stats);
        let summaries = batch_stats
            .sets
            .iter()
            .map(|per_method| {
                per_method
                    .iter()
                    .map(|set| BatchSummary::of(set.statistic(self.watched)))
                    .collect()
            })
            .collect();
        Ok(BatchRecord { index, summaries })
    }
}

/// JCGM 101 §7.9: batches `0, 1, …` until the watched metric of every method and stylus
/// is stable (at most [`MAX_BATCHES`]); every batch is merged into `stats`.
///
/// # Errors
/// As [`Engine::run_range`]; [`Error::Config`] (key `study.adaptive_metric`) when the
/// first batch gives no method and stylus two values of the watched metric.
pub(super) fn run_adaptive(
    batcher: &Batcher<'_, '_>,
    scenario: &Scenario,
    digits: u32,
    progress: bool,
    stats: &mut StudyStats,
    sink: &mut Sink<'_>,
) -> Result<AdaptiveRun> {
    let m = batcher.batch_trials;
    let mut rule = AdaptiveRule::new(digits);
    let mut batches = Vec::new();
    let bar = progress_bar(progress, m * 2);
    loop {
        let record = batcher.run(rule.batches() as u64, stats, sink, bar.as_ref())?;
        let stop = rule.add(record.pairs());
        batches.push(record);
        if rule.batches() == 1 && rule.verdict().pairs.is_empty() {
            return Err(Error::Config {
                file: scenario.file.clone(),
                key: Some("study.adaptive_metric".into()),
                message: format!(
                    "`{}` had no values for any method and stylus in the first {m} trials, so the adaptive rule cannot watch it",
                    batcher.watched
                ),
            });
        }
        if let Some(b) = &bar {
            b.set_length((rule.batches() as u64 + 1) * m);
        }
        if stop || rule.batches() >= MAX_BATCHES {
            break;
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(AdaptiveRun {
        digits,
        metric: batcher.watched,
        batch_trials: m,
        verdict: Some(rule.verdict()),
        batches,
    })
}

/// The fixed batches `indices` of a shard of an adaptive study (no verdict: the rule is
/// global and `merge` applies it).
///
/// # Errors
/// As [`Engine::run_range`].
pub(super) fn run_shard_batches(
    batcher: &Batcher<'_, '_>,
    digits: u32,
    indices: &[u64],
    progress: bool,
    stats: &mut StudyStats,
    sink: &mut Sink<'_>,
) -> Result<AdaptiveRun> {
    let m = batcher.batch_trials;
    let bar = progress_bar(progress, m * indices.len() as u64);
    let batches = indices
        .iter()
        .map(|&b| batcher.run(b, stats, sink, bar.as_ref()))
        .collect::<Result<Vec<_>>>()?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    Ok(AdaptiveRun {
        digits,
        metric: batcher.watched,
        batch_trials: m,
        batches,
        verdict: None,
    })
}
