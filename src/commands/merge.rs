//! `tcpcal merge DIR... --out DIR`: the shards of a run combined into one result, and the
//! `partial.json` each shard writes for it.
//!
//! A fixed-count run's shards hold contiguous trial ranges; an adaptive run's shards hold
//! interleaved batches of 10⁴ trials, and the merge applies the JCGM 101 §7.9 rule to all
//! of them. The merge refuses shards of different runs (the resolved scenario's hash,
//! seed, trial count, shard count or mode differ), a shard given twice or missing, and
//! trials or batches held by two shards, naming the folder concerned.

use super::run::{RunReport, report, write_outputs};
use crate::error::{Error, Result};
use crate::io::{create_dir_all, read_to_string, write_atomic};
use crate::scenario::{Scenario, Trials};
use crate::study::scenario_hash::scenario_hash;
use crate::study::summary::StudyStats;
use crate::study::{AdaptiveRun, BatchRecord, SAMPLES, Sample, Shard, StudyRun};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The arguments of `merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The shards' output directories.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
}

/// The version of the `partial.json` format this tcpcal writes and reads.
pub const PARTIAL_FORMAT: u32 = 2;

/// A shard's mergeable result (`partial.json`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Partial {
    /// [`PARTIAL_FORMAT`].
    pub format: u32,
    /// The scenario's name.
    pub scenario: String,
    /// The scenario file (absolute when it could be resolved): relative paths in
    /// `scenario_toml` are anchored there.
    pub scenario_file: PathBuf,
    /// The resolved scenario the shard ran ([`Scenario::resolved_toml`]); `merge`
    /// reports with it.
    pub scenario_toml: String,
    /// [`scenario_hash`] of the resolved scenario and the seed: every shard of a run has
    /// the same.
    pub scenario_hash: String,
    /// The seed of the run (every shard of a run has the same).
    pub seed: u64,
    /// The total number of trials of the whole run (all shards): the trial count, or
    /// for an adaptive run shards × batches per shard × trials per batch.
    pub total_trials: u64,
    /// This shard, `(k, n)`.
    pub shard: (u64, u64),
    /// The trial indices this shard ran, as `[start, end)` ranges in order.
    pub trial_ranges: Vec<(u64, u64)>,
    /// The batches of an adaptive run (none for a fixed trial count).
    pub adaptive: Option<PartialBatches>,
    /// The shard's statistics, exact sums that merge order-independently.
    pub stats: StudyStats,
    /// The shard's first [`SAMPLES`] TCP errors per method, with their trials.
    pub samples: Vec<Vec<Sample>>,
    /// Wall time of this shard, seconds.
    pub elapsed_s: f64,
}

/// The batches of an adaptive shard, for `merge` to apply the rule to.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct PartialBatches {
    /// Trials per batch, M.
    pub batch_trials: u64,
    /// Batches per shard, B.
    pub batches_per_shard: u64,
    /// Every batch of this shard, with the summaries of the watched metric.
    pub batches: Vec<BatchRecord>,
}

/// Writes the shard's `partial.json` to `out`, what `merge` reads back.
///
/// # Errors
/// When the file cannot be written.
pub(super) fn write_partial(
    scenario: &Scenario,
    run: &StudyRun,
    trials: Option<u64>,
    shard: Shard,
    out: &Path,
) -> Result<()> {
    let (trial_ranges, total_trials, adaptive) = match &run.adaptive {
        Some(a) => {
            let m = a.batch_trials;
            let per_shard = a.batches.len() as u64;
            let ranges = a
                .batches
                .iter()
                .map(|b| (b.index * m, (b.index + 1) * m))
                .collect();
            let batches = PartialBatches {
                batch_trials: m,
                batches_per_shard: per_shard,
                batches: a.batches.clone(),
            };
            (ranges, shard.count * per_shard * m, Some(batches))
        }
        None => {
            // A fixed run (the scenario's count or `--trials`): the shard ran its range.
            let total = match (trials, scenario.study.trials) {
                (Some(t), _) | (None, Trials::Fixed(t)) => t,
                // Not reached: an adaptive run without `--trials` has batches.
                (None, Trials::Adaptive { .. }) => run.stats.trials,
            };
            let r = shard.range(total);
            (vec![(r.start, r.end)], total, None)
        }
    };
    let partial = Partial {
        format: PARTIAL_FORMAT,
        scenario: scenario.name.clone(),
        scenario_file: std::fs::canonicalize(&scenario.file).unwrap_or(scenario.file.clone()),
        scenario_toml: scenario.resolved_toml(),
        scenario_hash: scenario_hash(scenario, run.seed),
        seed: run.seed,
        total_trials,
        shard: (shard.index, shard.count),
        trial_ranges,
        adaptive,
        stats: run.stats.clone(),
        samples: run.samples.clone(),
        elapsed_s: run.elapsed_s,
    };
    let text = serde_json::to_string(&partial).unwrap_or_default();
    write_atomic(&out.join("partial.json"), text.as_bytes())
}

/// Runs `merge`: combines the `partial.json` of every shard directory into one result.
/// An adaptive run's batches are put in index order and the JCGM 101 §7.9 rule applied
/// to all of them; the report says whether the requested digits are reached and, if not,
/// about how many more batches are needed.
///
/// # Errors
/// A missing or unreadable `partial.json`; shards that disagree on the scenario (its
/// content, by hash), seed, trial count, shard count or mode, naming the folder that
/// disagrees; a shard given twice or missing; trials or batches in two shards.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<RunReport> {
    let mut shards = Vec::new();
    for d in dirs {
        shards.push((d.clone(), read_partial(d)?));
    }
    shards.sort_by_key(|(_, p)| p.shard.0);
    if shards.is_empty() {
        return Err(Error::Usage {
            flag: "merge".into(),
            message: "give at least one shard directory".into(),
        });
    }
    check_same_run(&shards)?;
    check_every_shard_once(&shards)?;
    check_trials_once(&shards)?;
    let (_, first) = &shards[0];
    let scenario = Scenario::from_toml_str(&first.scenario_toml, &first.scenario_file)?;
    let mut stats = first.stats.clone();
    for (_, p) in &shards[1..] {
        stats.merge(&p.stats);
    }
    let adaptive = match (&first.adaptive, scenario.study.trials) {
        (Some(a), Trials::Adaptive { digits }) => {
            Some(merged_batches(&shards, a.batch_trials, digits, &scenario)?)
        }
        _ => None,
    };
    let run = StudyRun {
        stats,
        seed: first.seed,
        elapsed_s: shards.iter().map(|(_, p)| p.elapsed_s).fold(0.0, f64::max),
        adaptive,
        samples: merged_samples(&shards),
    };
    create_dir_all(out)?;
    let gates = write_outputs(&scenario, &run, out)?;
    let mut report = report(&scenario, &run, &gates, out);
    if let Some(text) = run
        .adaptive
        .as_ref()
        .and_then(|a| more_batches_hint(a, first.shard.1))
    {
        report.text.push_str(&text);
    }
    Ok(report)
}

/// Reads `DIR/partial.json`.
fn read_partial(dir: &Path) -> Result<Partial> {
    let path = dir.join("partial.json");
    let text = read_to_string(&path, "cannot read shard")?;
    let p: Partial = serde_json::from_str(&text).map_err(|e| Error::Config {
        file: path.clone(),
        key: None,
        message: format!(
            "not a tcpcal shard, or one written by another version of tcpcal (run the shard again): {e}"
        ),
    })?;
    if p.format != PARTIAL_FORMAT {
        return Err(Error::Config {
            file: path,
            key: Some("format".into()),
            message: format!(
                "format {} but this tcpcal reads format {PARTIAL_FORMAT}: run the shard again",
                p.format
            ),
        });
    }
    Ok(p)
}

/// The error for `key` of the shard in `dir` that differs from the first shard's.
fn differs(dir: &Path, key: &str, here: String, first_dir: &Path, there: String) -> Error {
    Error::Config {
        file: dir.join("partial.json"),
        key: Some(key.into()),
        message: format!(
            "{here} here but {there} in {}: the shards come from different runs",
            first_dir.join("partial.json").display()
        ),
    }
}

/// Every shard ran the same scenario content with the same seed, trial count, shard
/// count and mode as the first.
fn check_same_run(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let (d0, p0) = &shards[0];
    for (d, p) in &shards[1..] {
        let mode = |p: &Partial| {
            p.adaptive
                .as_ref()
                .map_or("a fixed trial count".to_string(), |a| {
                    format!("adaptive, {} batches per shard", a.batches_per_shard)
                })
        };
        let checks = [
            ("seed", p.seed.to_string(), p0.seed.to_string()),
            (
                "total_trials",
                p.total_trials.to_string(),
                p0.total_trials.to_string(),
            ),
            (
                "shard",
                format!("{} shards", p.shard.1),
                format!("{} shards", p0.shard.1),
            ),
            ("adaptive", mode(p), mode(p0)),
        ];
        for (key, here, there) in checks {
            if here != there {
                return Err(differs(d, key, here, d0, there));
            }
        }
        // Last, so that a different seed or count is named as such (the hash has the seed).
        if p.scenario_hash != p0.scenario_hash {
            let same_name = if p.scenario == p0.scenario {
                ", the same name with different content"
            } else {
                ""
            };
            return Err(differs(
                d,
                "scenario_hash",
                format!("scenario `{}` ({})", p.scenario, p.scenario_hash),
                d0,
                format!(
                    "scenario `{}` ({}){same_name}",
                    p0.scenario, p0.scenario_hash
                ),
            ));
        }
    }
    Ok(())
}

/// Every shard `1..=N` is given exactly once.
fn check_every_shard_once(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let n = shards[0].1.shard.1;
    let mut seen: Vec<Option<&Path>> = vec![None; n as usize];
    for (d, p) in shards {
        let k = p.shard.0;
        let Some(slot) = seen.get_mut((k as usize).wrapping_sub(1)) else {
            return Err(Error::Config {
                file: d.join("partial.json"),
                key: Some("shard".into()),
                message: format!("shard {k}/{n} is not K/N with 1 ≤ K ≤ N"),
            });
        };
        if let Some(other) = slot.replace(d) {
            return Err(Error::Usage {
                flag: d.display().to_string(),
                message: format!("shard {k}/{n} is given twice (also {})", other.display()),
            });
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        let given: Vec<String> = shards
            .iter()
            .map(|(d, _)| d.display().to_string())
            .collect();
        return Err(Error::Usage {
            flag: "merge".into(),
            message: format!(
                "shard {}/{n} is missing (given: {})",
                k + 1,
                given.join(", ")
            ),
        });
    }
    Ok(())
}

/// The shards' trial ranges hold every trial `0 .. total` exactly once, and each shard's
/// statistics count the trials of its ranges.
fn check_trials_once(shards: &[(PathBuf, Partial)]) -> Result<()> {
    let mut ranges: Vec<(u64, u64, &Path)> = Vec::new();
    for (d, p) in shards {
        let ran: u64 = p
            .trial_ranges
            .iter()
            .map(|(a, b)| b.saturating_sub(*a))
            .sum();
        if ran != p.stats.trials {
            return Err(Error::Config {
                file: d.join("partial.json"),
                key: Some("trial_ranges".into()),
                message: format!(
                    "the ranges hold {ran} trials but the statistics {}",
                    p.stats.trials
                ),
            });
        }
        ranges.extend(p.trial_ranges.iter().map(|&(a, b)| (a, b, d.as_path())));
    }
    ranges.sort_by_key(|r| (r.0, r.1));
    let total = shards[0].1.total_trials;
    let mut next = 0;
    let mut previous: Option<&Path> = None;
    for (a, b, d) in ranges {
        if a < next {
            return Err(Error::Usage {
                flag: d.display().to_string(),
                message: format!(
                    "trials {a}..{} are also in {}: the shards overlap",
                    b.min(next),
                    previous.map_or(String::new(), |p| p.display().to_string())
                ),
            });
        }
        if a > next {
            return Err(Error::Usage {
                flag: "merge".into(),
                message: format!("trials {next}..{a} of 0..{total} are in no shard given"),
            });
        }
        next = b;
        previous = Some(d);
    }
    if next != total {
        return Err(Error::Usage {
            flag: "merge".into(),
            message: format!("trials {next}..{total} of 0..{total} are in no shard given"),
        });
    }
    Ok(())
}

/// The batches of every adaptive shard in index order (refusing one given twice) and the
/// rule's verdict on all of them.
fn merged_batches(
    shards: &[(PathBuf, Partial)],
    batch_trials: u64,
    digits: u32,
    scenario: &Scenario,
) -> Result<AdaptiveRun> {
    let mut batches: Vec<(&BatchRecord, &Path)> = shards
        .iter()
        .flat_map(|(d, p)| {
            p.adaptive
                .iter()
                .flat_map(|a| &a.batches)
                .map(move |b| (b, d.as_path()))
        })
        .collect();
    batches.sort_by_key(|(b, _)| b.index);
    for w in batches.windows(2) {
        if w[0].0.index == w[1].0.index {
            return Err(Error::Usage {
                flag: w[1].1.display().to_string(),
                message: format!(
                    "batch {} is also in {}: the shards overlap",
                    w[1].0.index,
                    w[0].1.display()
                ),
            });
        }
    }
    let batches: Vec<BatchRecord> = batches.into_iter().map(|(b, _)| b.clone()).collect();
    let verdict = AdaptiveRun::rule(digits, &batches).verdict();
    Ok(AdaptiveRun {
        digits,
        metric: scenario.study.adaptive_metric,
        batch_trials,
        batches,
        verdict: Some(verdict),
    })
}

/// The first [`SAMPLES`] TCP errors per method by trial index over all shards: exactly
/// those one run would keep (each shard keeps its first ones, in trial order).
fn merged_samples(shards: &[(PathBuf, Partial)]) -> Vec<Vec<Sample>> {
    let methods = shards[0].1.stats.methods.len();
    (0..methods)
        .map(|mi| {
            let mut all: Vec<Sample> = shards
                .iter()
                .flat_map(|(_, p)| p.samples.get(mi).into_iter().flatten().copied())
                .collect();
            // Stable: the repeats of a trial keep their order.
            all.sort_by_key(|s| s.trial);
            all.truncate(SAMPLES);
            all
        })
        .collect()
}

/// After a merge that did not reach the digits: how to run the batches still needed.
fn more_batches_hint(adaptive: &AdaptiveRun, shards: u64) -> Option<String> {
    let verdict = adaptive.verdict.as_ref()?;
    let more = verdict.more_batches.filter(|m| *m > 0)?;
    let per_shard = (verdict.batches as u64 + more).div_ceil(shards);
    Some(format!(
        "to reach them, run the {shards} shards again with --batches {per_shard} (batches 0..{} in all; the batches already run are recomputed identically)\n",
        per_shard * shards
    ))
}
