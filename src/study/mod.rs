//! Monte Carlo studies: many independent trials of a scenario, statistics streamed in
//! bounded memory, accuracy gates.
//!
//! Trial `i` draws everything from its own streams `TrialStreams::new(seed, i)` (one per
//! purpose, see [`crate::probing::streams`]), and every
//! statistic is order-independent ([`accumulator`]), so a study gives bit-identical
//! results on any number of threads, and shards merged give what one run gives. Trials
//! run in chunks in parallel (rayon, one set of [`trial::TrialWorlds`] per worker thread); the outcomes of a
//! chunk are folded in trial order, so `trials.csv` is in trial order too.
//!
//! An adaptive study (`trials = "adaptive"`, JCGM 101 §7.9, [`adaptive`]) runs batches of
//! 10⁴ trials; batch `b` is trials `b·M .. (b + 1)·M`. Without a shard it stops by the
//! rule; with `--shard K/N` it runs the fixed batches `K − 1, K − 1 + N, …` (`B` of them,
//! [`RunOptions::batches`]), so the shards of a run hold batches `0 .. N·B` once each
//! and `merge` applies the rule to all of them.

pub mod accumulator;
pub mod adaptive;
pub mod batches;
pub mod bin_counts;
pub mod gates;
pub mod identification_trial;
pub mod metric;
pub mod scenario_hash;
pub mod summary;
pub mod trial;

use crate::error::{Error, Result};
use crate::math::to_mm;
use crate::scenario::{Scenario, Trials};
use adaptive::batch_size;
pub use batches::{AdaptiveRun, BatchRecord, MAX_BATCHES, default_shard_batches};
use batches::{Batcher, check_batches, run_adaptive, run_shard_batches};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use summary::StudyStats;
use trial::{TrialContext, TrialOutcome, TrialWorlds};

/// How to run a study.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Override the scenario's trial count (default: the scenario's).
    pub trials: Option<u64>,
    /// Override the scenario's seed (default: the scenario's).
    pub seed: Option<u64>,
    /// Worker threads (default: all cores).
    pub threads: Option<usize>,
    /// Run only this shard of the trial indices (default: all trials).
    pub shard: Option<Shard>,
    /// Batches of a sharded adaptive run, per shard (default:
    /// [`default_shard_batches`]); only for an adaptive scenario with a shard.
    pub batches: Option<u64>,
    /// Show a progress bar on stderr, only when stderr is a terminal (default: false).
    pub progress: bool,
    /// Set (by a Ctrl-C handler, say) to stop the run between trials with
    /// [`Error::Cancelled`] (default: none, the run cannot be cancelled).
    pub cancel: Option<Arc<AtomicBool>>,
}

/// Shard `index` of `count` (1-based, `1 ≤ index ≤ count`) of a study's trial indices:
/// `--shard K/N`. With a fixed trial count the shards of a run are contiguous ranges that
/// together hold every trial once, and their statistics merged are exactly those of the
/// whole run. In an adaptive run shard K runs the batches `K − 1 + j·N` ([`Shard::batches`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 1.
    pub index: u64,
    /// N, the number of shards.
    pub count: u64,
}

impl Shard {
    /// Shard `index` of `count`.
    ///
    /// # Errors
    /// The message of [`Shard::from_str`](std::str::FromStr) unless `1 ≤ index ≤ count`.
    pub fn new(index: u64, count: u64) -> std::result::Result<Shard, String> {
        if index == 0 || count == 0 || index > count {
            return Err(format!("`{index}/{count}` is not K/N with 1 ≤ K ≤ N"));
        }
        Ok(Shard { index, count })
    }

    /// The trial indices of this shard among `total`: a contiguous range.
    pub fn range(self, total: u64) -> std::ops::Range<u64> {
        (total * (self.index - 1) / self.count)..(total * self.index / self.count)
    }

    /// The batch indices of this shard in an adaptive run of `per_shard` batches per
    /// shard: `K − 1, K − 1 + N, …, K − 1 + (per_shard − 1)·N`. The shards of a run
    /// together hold batches `0 .. N·per_shard` once each, in any order of shards.
    pub fn batches(self, per_shard: u64) -> Vec<u64> {
        (0..per_shard)
            .map(|j| self.index - 1 + j * self.count)
            .collect()
    }
}

impl std::str::FromStr for Shard {
    type Err = String;

    /// Parses `K/N`.
    ///
    /// # Errors
    /// "`TEXT` is not K/N with 1 ≤ K ≤ N".
    fn from_str(text: &str) -> std::result::Result<Shard, String> {
        let bad = || format!("`{text}` is not K/N with 1 ≤ K ≤ N");
        let (k, n) = text.split_once('/').ok_or_else(bad)?;
        let (k, n): (u64, u64) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        Shard::new(k, n).map_err(|_| bad())
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// A finished study (or shard): its statistics and what is needed to report them.
#[derive(Debug, Clone)]
pub struct StudyRun {
    /// The statistics of every method and stylus, mergeable with other shards'.
    pub stats: StudyStats,
    /// The seed the trials' streams were keyed by (the scenario's or the override).
    pub seed: u64,
    /// Wall time, seconds.
    pub elapsed_s: f64,
    /// The batches of an adaptive run and what the rule says (none for a fixed count).
    pub adaptive: Option<AdaptiveRun>,
    /// The first [`SAMPLES`] TCP errors of the first stylus, per method, in trial order
    /// (for scatter plots).
    pub samples: Vec<Vec<Sample>>,
}

/// One TCP error kept for the scatter plots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Sample {
    /// The trial it came from.
    pub trial: u64,
    /// Estimate − truth, x, y, z (mm).
    pub error_mm: [f64; 3],
}

/// How many TCP errors per method a run keeps for its scatter plots.
pub const SAMPLES: usize = 2000;

/// Trials per parallel chunk.
const CHUNK: u64 = 512;

/// The trial indices of `shard` among `total` (all of them without a shard).
pub fn shard_range(total: u64, shard: Option<Shard>) -> std::ops::Range<u64> {
    shard.map_or(0..total, |s| s.range(total))
}

/// What runs the trials: the shared context, one set of worlds per worker, the pool, and
/// what is checked or shown between trials.
struct Engine<'a> {
    ctx: TrialContext<'a>,
    worlds: Vec<Mutex<TrialWorlds>>,
    pool: rayon::ThreadPool,
    cancel: Option<&'a AtomicBool>,
}

/// Where finished trials go besides the statistics: the scatter samples and the
/// `trials.csv` rows.
struct Sink<'w> {
    samples: Vec<Vec<Sample>>,
    csv: Option<&'w mut dyn Write>,
}

fn csv_error(source: std::io::Error) -> Error {
    Error::Io {
        path: "trials.csv".into(),
        action: "cannot write",
        source,
    }
}

impl Sink<'_> {
    /// Keeps the trial's samples and writes its rows.
    fn add(&mut self, stats: &StudyStats, o: &TrialOutcome) -> Result<()> {
        for (mi, per_method) in o.results.iter().enumerate() {
            if let Some(first) = per_method.first() {
                for c in first.repeats.iter().flatten() {
                    if self.samples[mi].len() < SAMPLES {
                        self.samples[mi].push(Sample {
                            trial: o.index,
                            error_mm: [to_mm(c.error.x), to_mm(c.error.y), to_mm(c.error.z)],
                        });
                    }
                }
            }
        }
        if let Some(w) = self.csv.as_mut() {
            write_trial_rows(&mut **w, stats, o).map_err(csv_error)?;
        }
        Ok(())
    }
}

impl Engine<'_> {
    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Runs trials `range`, folding them into `stats` in order and into `sink`: in
    /// chunks of [`CHUNK`] on the pool, each chunk folded on this thread while the pool
    /// runs the next one.
    ///
    /// # Errors
    /// [`Error::Cancelled`] when the cancel flag is set (checked before every trial; the
    /// trials of the chunk that saw it are dropped), or when `csv` fails.
    fn run_range(
        &self,
        range: std::ops::Range<u64>,
        stats: &mut StudyStats,
        sink: &mut Sink<'_>,
        progress: Option<&indicatif::ProgressBar>,
    ) -> Result<()> {
        let fold = |outcomes: &[Option<TrialOutcome>],
                    stats: &mut StudyStats,
                    sink: &mut Sink<'_>|
         -> Result<()> {
            for o in outcomes.iter().flatten() {
                stats.add(o);
                sink.add(stats, o)?;
            }
            if let Some(p) = progress {
                p.inc(outcomes.len() as u64);
            }
            Ok(())
        };
        let mut finished: Vec<Option<TrialOutcome>> = Vec::new();
        let mut start = range.start;
        while start < range.end {
            let end = (start + CHUNK).min(range.end);
            let outcomes = std::thread::scope(|scope| {
                let chunk = scope.spawn(|| self.run_chunk(start..end));
                fold(&finished, stats, sink)?;
                chunk
                    .join()
                    .map_err(|panic| std::panic::resume_unwind(panic))
            })?;
            if self.cancelled() {
                return Err(Error::Cancelled);
            }
            finished = outcomes;
            start = end;
        }
        fold(&finished, stats, sink)
    }

    /// Trials `range` on the pool, in order (`None` for those the cancel flag stopped).
    fn run_chunk(&self, range: std::ops::Range<u64>) -> Vec<Option<TrialOutcome>> {
        self.pool.install(|| {
            range
                .into_par_iter()
                .map(|i| {
                    if self.cancelled() {
                        return None;
                    }
                    let slot = rayon::current_thread_index().unwrap_or(0) % self.worlds.len();
                    let mut world = self.worlds[slot].lock().unwrap_or_else(|p| p.into_inner());
                    Some(self.ctx.run(&mut world, i))
                })
                .collect()
        })
    }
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
/// ```
/// use tcpcal::scenario::Scenario;
/// use tcpcal::study::{RunOptions, run};
/// use tcpcal::study::metric::{Figure, Metric, Stat};
///
/// // The paper's cell with every error source off: each method recovers the true TCP.
/// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/exact.toml");
/// let scenario = Scenario::load(path.as_ref())?;
/// let options = RunOptions { trials: Some(2), threads: Some(1), ..RunOptions::default() };
/// let study = run(&scenario, &options, None)?;
/// let joint = study.stats.set("joint", "main").expect("joint is among the methods");
/// assert_eq!(joint.calibrations, 2 * scenario.study.repeats as u64);
/// let worst_mm = joint.figure(Figure::Stat(Metric::TrueError, Stat::Max));
/// assert!(worst_mm < 1e-6, "{worst_mm} mm");
/// # Ok::<(), tcpcal::Error>(())
/// ```
///
/// # Errors
/// When the world cannot be built, the thread pool cannot start, or `csv` fails;
/// [`Error::Usage`] for `options.batches` outside a sharded adaptive run or 0;
/// [`Error::Config`] when no method and stylus has values of the adaptive metric in
/// the first batch;
/// [`Error::Cancelled`] when `options.cancel` is set before the last trial.
pub fn run(
    scenario: &Scenario,
    options: &RunOptions,
    mut csv: Option<&mut dyn Write>,
) -> Result<StudyRun> {
    let seed = options.seed.unwrap_or(scenario.seed);
    // What the scenario drew from its seed at load time is drawn again from the run's.
    let reseeded;
    let scenario = if seed == scenario.seed {
        scenario
    } else {
        reseeded = scenario.with_seed(seed)?;
        &reseeded
    };
    let trials = options
        .trials
        .map(Trials::Fixed)
        .unwrap_or(scenario.study.trials);
    check_batches(trials, options)?;
    let engine = engine(scenario, options, seed)?;
    let styli: Vec<String> = scenario
        .styli
        .iter()
        .map(|&k| scenario.tool.styli[k].name.clone())
        .collect();
    let methods = scenario.result_names();
    let mut stats = StudyStats::new(methods, styli);
    if let Some(w) = csv.as_mut() {
        w.write_all(TRIALS_CSV_HEADER.as_bytes())
            .map_err(csv_error)?;
    }
    let started = std::time::Instant::now();
    let mut sink = Sink {
        samples: vec![Vec::new(); stats.methods.len()],
        csv,
    };
    let adaptive = match trials {
        Trials::Fixed(total) => {
            let range = shard_range(total, options.shard);
            let bar = progress_bar(options.progress, range.end - range.start);
            engine.run_range(range, &mut stats, &mut sink, bar.as_ref())?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            None
        }
        Trials::Adaptive { digits } => {
            let batcher = Batcher {
                engine: &engine,
                watched: scenario.study.adaptive_metric,
                batch_trials: batch_size(0.95),
            };
            Some(match options.shard {
                None => run_adaptive(
                    &batcher,
                    scenario,
                    digits,
                    options.progress,
                    &mut stats,
                    &mut sink,
                )?,
                Some(shard) => {
                    let per_shard = options
                        .batches
                        .unwrap_or_else(|| default_shard_batches(shard.count));
                    run_shard_batches(
                        &batcher,
                        digits,
                        &shard.batches(per_shard),
                        options.progress,
                        &mut stats,
                        &mut sink,
                    )?
                }
            })
        }
    };
    if stats.trials > 0 && stats.failed_trials == stats.trials {
        return Err(Error::degenerate_data(format!(
            "{}: no trial could run; {}",
            scenario.file.display(),
            stats.first_failure.clone().unwrap_or_default()
        )));
    }
    if let Some(message) = no_calibration_succeeded(&stats) {
        return Err(Error::degenerate_data(format!(
            "{}: {message}",
            scenario.file.display()
        )));
    }
    if let Some(w) = sink.csv {
        w.flush().map_err(csv_error)?;
    }
    Ok(StudyRun {
        stats,
        seed,
        elapsed_s: started.elapsed().as_secs_f64(),
        adaptive,
        samples: sink.samples,
    })
}

/// What is wrong when some method gave no result for some stylus in any trial (its
/// figures would all be NaN): which ones, how many failed, the faults, and the first
/// reason. `None` when every method calibrated every stylus at least once.
pub fn no_calibration_succeeded(stats: &StudyStats) -> Option<String> {
    let mut empty = Vec::new();
    let mut failures = 0;
    let mut first = None;
    for (method, per_stylus) in stats.methods.iter().zip(&stats.sets) {
        for (stylus, set) in stats.styli.iter().zip(per_stylus) {
            if set.calibrations == 0 {
                empty.push(format!("`{method}` of stylus `{stylus}`"));
                failures += set.failures;
                if first.is_none() {
                    first = set
                        .first_failure
                        .as_ref()
                        .map(|f| format!("`{method}`, stylus `{stylus}`, {f}"));
                }
            }
        }
    }
    if empty.is_empty() {
        return None;
    }
    let could_not_run = match stats.failed_trials {
        0 => String::new(),
        n => format!("; {n} trials could not run"),
    };
    let mut message = format!(
        "no calibration by {} succeeded in {} trials ({failures} calibrations failed{could_not_run}; {} touches were collision faults or misses)",
        empty.join(", "),
        stats.trials,
        stats.faults
    );
    if let Some(f) = first.or_else(|| stats.first_failure.clone()) {
        message.push_str(&format!("; first reason: {f}"));
    }
    Some(message)
}

/// The trial context, worlds and pool of a run with `seed`.
fn engine<'a>(scenario: &'a Scenario, options: &'a RunOptions, seed: u64) -> Result<Engine<'a>> {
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
    Ok(Engine {
        ctx,
        worlds,
        pool,
        cancel: options.cancel.as_deref(),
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
