//! Monte Carlo studies: many independent trials of a scenario, statistics streamed in
//! bounded memory, accuracy gates.
//!
//! Trial `i` draws everything from its own random stream `trial_rng(seed, i)`, and every
//! statistic is order-independent ([`accumulator`]), so a study gives bit-identical
//! results on any number of threads, and shards merged give what one run gives. Trials
//! run in chunks in parallel (rayon, one set of [`trial::TrialWorlds`] per worker thread); the outcomes of a
//! chunk are folded in trial order, so `trials.csv` is in trial order too.

pub mod accumulator;
pub mod adaptive;
pub mod gates;
pub mod summary;
pub mod sweep;
pub mod trial;

use crate::error::{Error, Result};
use crate::math::to_mm;
use crate::scenario::{Scenario, Trials};
use adaptive::{AdaptiveRule, BatchSummary, batch_size};
use rayon::prelude::*;
use std::io::Write;
use std::sync::Mutex;
use summary::StudyStats;
use trial::{TrialContext, TrialOutcome, TrialWorlds};

/// How to run a study.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the scenario's trial count (default: the scenario's).
    pub trials: Option<u64>,
    /// Override the scenario's seed.
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only shard `k` of `n` (1-based) of the trial indices.
    pub shard: Option<(u64, u64)>,
    /// Show a progress bar on stderr (only when stderr is a terminal).
    pub progress: bool,
}

/// A finished study.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// The statistics.
    pub stats: StudyStats,
    /// The seed used.
    pub seed: u64,
    /// Wall time, seconds.
    pub elapsed_s: f64,
    /// The batches of an adaptive run (0 otherwise).
    pub adaptive_batches: usize,
    /// The first [`SAMPLES`] TCP errors (mm) of the first stylus, per method, in trial
    /// order (for scatter plots).
    pub samples: Vec<Vec<[f64; 3]>>,
}

/// How many TCP errors per method a run keeps for its scatter plots.
pub const SAMPLES: usize = 2000;

fn keep_samples(samples: &mut [Vec<[f64; 3]>], o: &TrialOutcome) {
    for (mi, per_method) in o.results.iter().enumerate() {
        if let Some(first) = per_method.first() {
            for c in first.repeats.iter().flatten() {
                if samples[mi].len() < SAMPLES {
                    samples[mi].push([to_mm(c.error.x), to_mm(c.error.y), to_mm(c.error.z)]);
                }
            }
        }
    }
}

/// Trials per parallel chunk.
const CHUNK: u64 = 512;

/// The trial indices of shard `k` of `n` among `total`: a contiguous range.
pub fn shard_range(total: u64, shard: Option<(u64, u64)>) -> std::ops::Range<u64> {
    match shard {
        None => 0..total,
        Some((k, n)) => (total * (k - 1) / n)..(total * k / n),
    }
}

/// Runs trials `range`, folding them into `stats` in order and writing each calibration
/// to `csv` when given.
#[allow(clippy::too_many_arguments)]
fn run_range(
    ctx: &TrialContext<'_>,
    worlds: &[Mutex<TrialWorlds>],
    pool: &rayon::ThreadPool,
    range: std::ops::Range<u64>,
    stats: &mut StudyStats,
    samples: &mut [Vec<[f64; 3]>],
    csv: &mut Option<Box<dyn Write>>,
    progress: Option<&indicatif::ProgressBar>,
) -> Result<()> {
    let mut start = range.start;
    while start < range.end {
        let end = (start + CHUNK).min(range.end);
        let outcomes: Vec<TrialOutcome> = pool.install(|| {
            (start..end)
                .into_par_iter()
                .map(|i| {
                    let slot = rayon::current_thread_index().unwrap_or(0) % worlds.len();
                    let mut world = worlds[slot].lock().unwrap_or_else(|p| p.into_inner());
                    ctx.run(&mut world, i)
                })
                .collect()
        });
        for o in &outcomes {
            stats.add(o);
            keep_samples(samples, o);
            if let Some(w) = csv.as_mut() {
                write_trial_rows(w, stats, o).map_err(|source| Error::Io {
                    path: "trials.csv".into(),
                    action: "cannot write",
                    source,
                })?;
            }
        }
        if let Some(p) = progress {
            p.inc(end - start);
        }
        start = end;
    }
    Ok(())
}

/// The header of `trials.csv`.
pub const TRIALS_CSV_HEADER: &str = "trial,repeat,method,stylus,tcp_x_mm,tcp_y_mm,tcp_z_mm,error_x_mm,error_y_mm,error_z_mm,true_error_mm,covered_95\n";

fn write_trial_rows(
    w: &mut dyn Write,
    stats: &StudyStats,
    o: &TrialOutcome,
) -> std::io::Result<()> {
    for (mi, per_method) in o.results.iter().enumerate() {
        for (si, r) in per_method.iter().enumerate() {
            for (rep, c) in r.repeats.iter().enumerate() {
                if let Some(c) = c {
                    writeln!(
                        w,
                        "{},{},{},{},{},{},{},{},{},{},{},{}",
                        o.index,
                        rep + 1,
                        stats.methods[mi],
                        stats.styli[si],
                        to_mm(c.tcp.x),
                        to_mm(c.tcp.y),
                        to_mm(c.tcp.z),
                        to_mm(c.error.x),
                        to_mm(c.error.y),
                        to_mm(c.error.z),
                        to_mm(c.error.norm()),
                        u8::from(c.covered)
                    )?;
                }
            }
        }
    }
    Ok(())
}

/// Runs a scenario's study. `csv` receives `trials.csv` rows (after its header) when
/// given.
///
/// # Errors
/// When the world cannot be built, the thread pool cannot start, or `csv` fails.
pub fn run(
    scenario: &Scenario,
    options: &RunOptions,
    mut csv: Option<Box<dyn Write>>,
) -> Result<StudyRun> {
    let seed = options.seed.unwrap_or(scenario.seed);
    let ctx = TrialContext::new(scenario, seed);
    if ctx.kinds.pin && !scenario.pin_enabled {
        return Err(Error::Config {
            file: scenario.file.clone(),
            key: Some("pin.enabled".into()),
            message:
                "study.methods includes four-point, which needs the pin: set pin.enabled = true"
                    .into(),
        });
    }
    let threads = options
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Usage {
            flag: "--threads".into(),
            message: e.to_string(),
        })?;
    let worlds = (0..threads)
        .map(|_| TrialWorlds::new(scenario).map(Mutex::new))
        .collect::<Result<Vec<_>>>()?;
    let names =
        |v: &[crate::scenario::MethodSpec]| v.iter().map(|m| m.name.clone()).collect::<Vec<_>>();
    let styli: Vec<String> = scenario
        .styli
        .iter()
        .map(|&k| scenario.tool.styli[k].name.clone())
        .collect();
    let mut stats = StudyStats::new(names(&scenario.study.methods), styli);
    if let Some(w) = csv.as_mut() {
        w.write_all(TRIALS_CSV_HEADER.as_bytes())
            .map_err(|source| Error::Io {
                path: "trials.csv".into(),
                action: "cannot write",
                source,
            })?;
    }
    let started = std::time::Instant::now();
    let mut adaptive_batches = 0;
    let mut samples = vec![Vec::new(); stats.methods.len()];
    let fixed = options
        .trials
        .map(Trials::Fixed)
        .unwrap_or(scenario.study.trials);
    match fixed {
        Trials::Fixed(total) => {
            let range = shard_range(total, options.shard);
            let bar = progress_bar(options.progress, range.end - range.start);
            run_range(
                &ctx,
                &worlds,
                &pool,
                range,
                &mut stats,
                &mut samples,
                &mut csv,
                bar.as_ref(),
            )?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
        }
        Trials::Adaptive { digits } => {
            let batch = batch_size(0.95);
            let mut rule = AdaptiveRule::new(digits);
            let watched = scenario.study.adaptive_metric.clone();
            let bar = progress_bar(options.progress, batch * 2);
            loop {
                let h = rule.batches() as u64;
                let mut batch_stats = StudyStats::new(stats.methods.clone(), stats.styli.clone());
                run_range(
                    &ctx,
                    &worlds,
                    &pool,
                    h * batch..(h + 1) * batch,
                    &mut batch_stats,
                    &mut samples,
                    &mut csv,
                    bar.as_ref(),
                )?;
                stats.merge(&batch_stats);
                let s = batch_stats.sets[0][0]
                    .statistic(&watched)
                    .cloned()
                    .unwrap_or_default();
                let stop = rule.add(BatchSummary {
                    estimate: s.mean(),
                    uncertainty: s.std(),
                    low: s.quantile(0.025),
                    high: s.quantile(0.975),
                });
                if let Some(b) = &bar {
                    b.set_length((rule.batches() as u64 + 1) * batch);
                }
                if stop || rule.batches() >= 1000 {
                    break;
                }
            }
            adaptive_batches = rule.batches();
            if let Some(b) = bar {
                b.finish_and_clear();
            }
        }
    }
    if stats.trials > 0 && stats.failed_trials == stats.trials {
        return Err(Error::degenerate(
            "*",
            format!(
                "{}: no trial could run; {}",
                scenario.file.display(),
                stats.first_failure.clone().unwrap_or_default()
            ),
        ));
    }
    if let Some(mut w) = csv {
        w.flush().map_err(|source| Error::Io {
            path: "trials.csv".into(),
            action: "cannot write",
            source,
        })?;
    }
    Ok(StudyRun {
        stats,
        seed,
        elapsed_s: started.elapsed().as_secs_f64(),
        adaptive_batches,
        samples,
    })
}

fn progress_bar(wanted: bool, length: u64) -> Option<indicatif::ProgressBar> {
    use std::io::IsTerminal;
    if !wanted || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = indicatif::ProgressBar::new(length);
    if let Ok(style) =
        indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} trials, {per_sec}, eta {eta}")
    {
        bar.set_style(style);
    }
    Some(bar)
}
